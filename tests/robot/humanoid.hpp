// Test helpers: the mcpc humanoid model and random configurations.
#pragma once

#include <random>
#include <string>

#include "mcpc/math/so3.hpp"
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

}  // namespace mcpc::test
