// Contact phases for the closed-loop tests, built from the paper's contact geometry
// (tests/contact/paper_contact_sets.hpp).
#pragma once

#include <vector>

#include "contact/paper_contact_sets.hpp"
#include "controller/centroidal_bench.hpp"

namespace mcpc::test {

inline contact::Contact posed(contact::Contact c, const Matrix3d& r, const Vector3d& p) {
  c.set_pose(r, p);
  return c;
}

inline contact::Contact left_sole() {
  return posed(contact::scenes::sole(contact::limb::kLeftFoot), Matrix3d::Identity(),
               Vector3d(0.0, 0.1, 0.0));
}
inline contact::Contact right_sole() {
  return posed(contact::scenes::sole(contact::limb::kRightFoot), Matrix3d::Identity(),
               Vector3d(0.0, -0.1, 0.0));
}
/// Left palm on a vertical wall at y = 0.45 m, 1.0 m high, normal -y (towards the robot).
inline contact::Contact left_palm_on_wall() {
  return posed(contact::scenes::palm(contact::limb::kLeftHand),
               so3::from_euler_zyx(Vector3d(M_PI / 2.0, 0.0, 0.0)), Vector3d(0.02, 0.45, 1.0));
}

/// Double support only, CoM reference centred between the feet (push-recovery scenario).
inline std::vector<BenchPhase> standing_phases() {
  std::vector<BenchPhase> phases(1);
  phases[0].contacts.add(left_sole());
  phases[0].contacts.add(right_sole());
  phases[0].com_ref = Vector3d(0.02, 0.0, 0.95);
  return phases;
}

/// Three contact phases: both feet; both feet + left hand on the wall; left foot + left hand
/// (the right foot lifted), with the CoM reference following the support centre (Sec. V-B).
inline std::vector<BenchPhase> three_phases() {
  std::vector<BenchPhase> phases(3);
  phases[0].start = 0.0;
  phases[0].contacts.add(left_sole());
  phases[0].contacts.add(right_sole());
  phases[0].com_ref = Vector3d(0.02, 0.0, 0.95);
  phases[1].start = 2.0;
  phases[1].contacts.add(left_sole());
  phases[1].contacts.add(right_sole());
  phases[1].contacts.add(left_palm_on_wall());
  phases[1].com_ref = Vector3d(0.02, 0.03, 0.95);
  phases[2].start = 4.0;
  phases[2].contacts.add(left_sole());
  phases[2].contacts.add(left_palm_on_wall());
  phases[2].com_ref = Vector3d(0.02, 0.11, 0.95);
  return phases;
}

}  // namespace mcpc::test
