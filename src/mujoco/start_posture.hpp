// The start of a full-body run: the configuration a robot stands in before the controller's
// first cycle (HumanoidLoop). Internal to mcpc::mujoco.
#pragma once

#include <array>
#include <string>

#include "mcpc/control/whole_body_controller.hpp"
#include "mcpc/robot/robot_model.hpp"

namespace mcpc::sim::detail {

struct StartPostureProblem {
  const robot::RobotModel* model = nullptr;
  /// The limb targets at the motion's start (contacts, hands ready for their first contact).
  const WholeBodyInput* input = nullptr;
  const std::array<WholeBodyLimbFrames, kNumStandardLimbs>* limbs = nullptr;
  Eigen::VectorXd posture;  ///< the description's posture (joints)
  /// The posture placed at the first reference (its CoM there, the base upright at its yaw).
  robot::Configuration crouch;
  /// The posture's limb end and grasp frames, base at the origin with identity rotation.
  std::array<robot::Pose, kNumStandardLimbs> crouch_end{}, crouch_grasp{};
  Vector3d com = Vector3d::Zero();                ///< the first reference's CoM [m]
  Matrix3d base_rotation = Matrix3d::Identity();  ///< and its base orientation
  std::string motion_name;                        ///< for the error message
};

/// CoM and base orientation of the first reference, every limb with a target on it (offline IK,
/// no velocity limits), within 0.1 mm and 0.1 mrad. Solved as a homotopy from the crouch: the
/// targets move there in stages, so large hand reorientations do not end in a local minimum; a
/// hand left in one (joint limits on the way) starts again from seeded random positions of its
/// own joints, 128 times at most; a free rotation (a palm on a wall, a hand round a bar) is then
/// settled toward the posture. Throws std::invalid_argument naming the motion, the worst task and
/// the joints on a limit when no start is found.
robot::Configuration solve_start_posture(const StartPostureProblem& p);

}  // namespace mcpc::sim::detail
