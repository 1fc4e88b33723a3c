// Test helpers: the humanoid behind MujocoRobot, standing still in the crouch.
#pragma once

#include <string>

#include "mcpc/mujoco/mujoco_robot.hpp"
#include "robot/humanoid.hpp"

namespace mcpc::test {

inline std::string model_dir() { return std::string(MCPC_SOURCE_DIR) + "/examples/models"; }
inline std::string motion_path(const std::string& name) {
  return std::string(MCPC_SOURCE_DIR) + "/examples/motions/" + name + ".yaml";
}

/// Pose of each F/T frame in its limb-end frame, from the RobotModel (both frames are lumped
/// into the same body, so the placement is constant).
inline std::array<SensorPlacement, kMaxLimbs> humanoid_ft_placement() {
  const robot::RobotModel& m = humanoid();
  const char* ends[] = {"l_sole", "r_sole", "l_palm", "r_palm"};
  const char* sensors[] = {"l_ankle_ft", "r_ankle_ft", "l_wrist_ft", "r_wrist_ft"};
  std::array<SensorPlacement, kMaxLimbs> out{};
  for (int l = 0; l < 4; ++l) {
    const robot::Frame& end = m.frame(m.frame_index(ends[l]));
    const robot::Frame& ft = m.frame(m.frame_index(sensors[l]));
    const robot::Pose p = end.placement.inverse() * ft.placement;
    out[static_cast<std::size_t>(l)].position = p.position;
    out[static_cast<std::size_t>(l)].rotation = p.rotation;
  }
  return out;
}

/// The humanoid on its floor (examples/models/mcpc_humanoid.xml), 1 kHz physics, 500 Hz control.
inline sim::MujocoRobotParams humanoid_params() {
  sim::MujocoRobotParams p;
  p.scene_path = model_dir() + "/mcpc_humanoid.xml";
  for (int j = 0; j < humanoid().num_joints(); ++j)
    p.joint_names.push_back(humanoid().joint(j).name);
  p.ft_placement = humanoid_ft_placement();
  return p;
}

/// Commands `cmd` for `seconds` [s].
inline void hold(sim::MujocoRobot& robot, const JointCommands& cmd, double seconds) {
  const int cycles = static_cast<int>(std::lround(seconds / robot.params().control_dt));
  for (int i = 0; i < cycles; ++i) {
    robot.write(cmd);
    robot.advance();
  }
}

/// reset() to the MJCF keyframe "crouch", then hold its ctrl for `seconds`.
inline void stand_in_crouch(sim::MujocoRobot& robot, double seconds = 1.5) {
  robot.reset(robot.keyframe_configuration("crouch"));
  hold(robot, robot.keyframe_command("crouch"), seconds);
}

}  // namespace mcpc::test
