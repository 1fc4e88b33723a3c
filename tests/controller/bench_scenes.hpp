// Motions for the closed-loop tests of the pipeline, built in C++ (the same kind of input as the
// YAML files), and their contact sets for the unit tests.
#pragma once

#include <cmath>

#include "mcpc/control/controller.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/motion/motion_file.hpp"
#include "mcpc/sim/scenario_simulation.hpp"

namespace mcpc::test {

inline robot::Pose pose(const Vector3d& rpy, const Vector3d& p) {
  robot::Pose out;
  out.rotation = so3::from_euler_zyx(rpy);
  out.position = p;
  return out;
}

/// 0.24 x 0.14 m sole at (0.02, y, 0), mu = 0.6.
inline motion::ContactSpec sole(double y) {
  return motion::make_rectangle_contact(pose(Vector3d::Zero(), Vector3d(0.02, y, 0.0)), 0.24, 0.14);
}
/// Left palm (8 x 6 cm) on a vertical wall at y = 0.45 m, 1.0 m high, normal -y.
inline motion::ContactSpec palm_on_wall() {
  return motion::make_rectangle_contact(
      pose(Vector3d(M_PI / 2.0, 0.0, 0.0), Vector3d(0.02, 0.45, 1.0)), 0.08, 0.06);
}

inline motion::Motion make_motion(const char* name, motion::ContactSequence seq) {
  seq.finalize();
  motion::Motion m;
  m.name = name;
  m.description = name;
  m.sequence = seq;
  return m;
}

/// Both feet for `duration` [s]; the support-centre rule puts the CoM reference at (0.02, 0, 0.95).
inline motion::Motion standing(double duration) {
  motion::ContactSequence seq;
  seq.add_contact_phase(Limb::kLeftFoot, 0.0, duration, sole(0.1));
  seq.add_contact_phase(Limb::kRightFoot, 0.0, duration, sole(-0.1));
  return make_motion("standing", seq);
}

/// Three contact phases: both feet (0-2 s); both feet + left hand on the wall (2-4 s); left foot
/// + left hand, the right foot lifted (4-7 s). The CoM reference follows the feet's centre.
inline motion::Motion three_phases() {
  motion::ContactSequence seq;
  seq.add_contact_phase(Limb::kLeftFoot, 0.0, 7.0, sole(0.1));
  seq.add_contact_phase(Limb::kRightFoot, 0.0, 4.0, sole(-0.1));
  seq.add_contact_phase(Limb::kLeftHand, 2.0, 7.0, palm_on_wall());
  return make_motion("three_phases", seq);
}

/// C^d of a motion at time t as the controller's contact set.
inline void contacts_at(const motion::Motion& m, double t, contact::ContactSet& out) {
  out.clear();
  const motion::ContactSet active = m.sequence.contacts_at(t);
  for (int i = 0; i < active.count; ++i) {
    const auto& ac = active.contacts[static_cast<std::size_t>(i)];
    out.add(sim::to_contact(*ac.spec, ac.limb));
  }
}

/// Controller parameters of the closed-loop tests: the paper's, with orientation feedback for the
/// rigid-body plant (see sim::paper_scenario_options) and optionally the CoM integral term.
inline ControllerParams bench_params(bool with_integral) {
  ControllerParams p = sim::paper_scenario_options(motion::Motion{}).controller;
  if (with_integral) p.com_integral_gain = Vector3d::Constant(2000.0);
  return p;
}

}  // namespace mcpc::test
