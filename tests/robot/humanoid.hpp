// Test helpers: the mcpc humanoid model and random configurations.
#pragma once

#include <random>
#include <string>

#include "mcpc/math/so3.hpp"
#include "mcpc/robot/kinematics.hpp"
#include "mcpc/robot/robot_model.hpp"

namespace mcpc::test {

inline std::string humanoid_urdf_path() {
  return std::string(MCPC_SOURCE_DIR) + "/examples/models/mcpc_humanoid.urdf";
}
inline std::string humanoid_mjcf_path() {
  return std::string(MCPC_SOURCE_DIR) + "/examples/models/mcpc_humanoid.xml";
}
inline std::string robot_fixture(const std::string& name) {
  return std::string(MCPC_SOURCE_DIR) + "/tests/fixtures/robot/" + name;
}

inline robot::LoadOptions humanoid_options() {
  robot::LoadOptions o;
  o.expected_total_mass = 105.0;
  o.total_mass_tolerance = 0.01;
  o.force_torque_frames = {"l_ankle_ft", "r_ankle_ft", "l_wrist_ft", "r_wrist_ft"};
  o.imu_frames = {"imu"};
  return o;
}

inline const robot::RobotModel& humanoid() {
  static const robot::RobotModel model =
      robot::RobotModel::from_urdf_file(humanoid_urdf_path(), humanoid_options());
  return model;
}

/// Random configuration: base anywhere in a 2 m cube with any orientation, joints uniform within
/// their limits (shrunk by `margin` [rad]).
inline robot::Configuration random_configuration(const robot::RobotModel& m, std::mt19937& rng,
                                                 double margin = 0.0) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  robot::Configuration q(m.num_joints());
  q.base_position = Vector3d(u(rng), u(rng), 1.0 + u(rng));
  q.base_rotation = so3::exp(3.0 * Vector3d(u(rng), u(rng), u(rng)));
  for (int j = 0; j < m.num_joints(); ++j) {
    const double lo = m.joint(j).lower + margin, hi = m.joint(j).upper - margin;
    q.joints(j) = lo + 0.5 * (u(rng) + 1.0) * (hi - lo);
  }
  return q;
}

/// The nominal crouch (as in the MJCF keyframe) with the soles on the floor (z = 0).
inline robot::Configuration crouch(const robot::RobotModel& m) {
  robot::Configuration q = m.neutral_configuration();
  const char* names[] = {"l_hip_p",   "l_knee_p",     "l_ankle_p",    "r_hip_p",
                         "r_knee_p",  "r_ankle_p",    "l_shoulder_p", "l_shoulder_r",
                         "l_elbow_p", "r_shoulder_p", "r_shoulder_r", "r_elbow_p"};
  const double values[] = {-0.42, 0.84, -0.42, -0.42, 0.84, -0.42,
                           0.15,  0.2,  -0.6,  0.15,  -0.2, -0.6};
  for (int i = 0; i < 12; ++i)
    q.joints(m.joint_index(names[i])) = values[i];
  robot::Kinematics kin(m);
  kin.update(q);
  q.base_position.z() -= kin.frame_pose(m.frame_index("l_sole")).position.z();
  return q;
}

}  // namespace mcpc::test
