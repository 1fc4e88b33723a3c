// Forward kinematics, frame Jacobians, CoM, CoM Jacobian, centroidal momentum matrix and the
// composite inertia about the CoM of a RobotModel. All workspaces are allocated at construction;
// every runtime call is noexcept and allocation-free.
//
// Conventions (see configuration.hpp): world frame z up; generalized velocity
// v = [pdot_b (world); omega_b (world); qdot_j]. Jacobians map v to
// [linear velocity of the frame origin; angular velocity], both in world coordinates
// (pinocchio's LOCAL_WORLD_ALIGNED). Six-vectors are [linear; angular] as w = [force; moment].
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include <Eigen/Dense>
#include <vector>

#include "mcpc/math/pose.hpp"
#include "mcpc/math/types.hpp"
#include "mcpc/robot/configuration.hpp"
#include "mcpc/robot/robot_model.hpp"

namespace mcpc::robot {

using Matrix6Xd = Eigen::Matrix<double, 6, Eigen::Dynamic>;
using Matrix3Xd = Eigen::Matrix<double, 3, Eigen::Dynamic>;

class Kinematics {
 public:
  /// Keeps a reference to `model`, which must outlive this object.
  /// `simd`: use the AVX2 + FMA forms of update() when the CPU has them (detected here; about
  /// 15 % faster); false keeps the portable forms, whose rounding is the same on every x86-64
  /// CPU (see mcpc/config/simd.hpp).
  explicit Kinematics(const RobotModel& model, bool simd = true);

  const RobotModel& model() const noexcept { return *model_; }

  /// Forward kinematics of all bodies at q, and the CoM. q.joints must have num_joints() entries.
  /// Everything below refers to the configuration of the last update().
  void update(const Configuration& q) noexcept;

  /// World pose of body b.
  const Pose& body_pose(int b) const noexcept { return pose_[static_cast<std::size_t>(b)]; }
  /// World axis (unit) of the joint of body b >= 1.
  const Vector3d& joint_axis(int b) const noexcept {
    return axis_world_[static_cast<std::size_t>(b)];
  }
  /// World pose of frame f.
  Pose frame_pose(int f) const noexcept;

  /// 6 x nv Jacobian of frame f: [v_origin; omega] (world) = J v. J must be 6 x num_velocities().
  void frame_jacobian(int f, Eigen::Ref<Matrix6Xd> jac) const noexcept;
  /// 6 x nv Jacobian of a point rigidly attached to body b, given by its world position [m].
  void point_jacobian(int b, const Vector3d& point_world, Eigen::Ref<Matrix6Xd> jac) const noexcept;

  /// Total mass [kg] and CoM c [m] (world).
  double total_mass() const noexcept { return model_->total_mass(); }
  const Vector3d& com() const noexcept { return com_; }
  /// 3 x nv CoM Jacobian: cdot = J_com v.
  void com_jacobian(Eigen::Ref<Matrix3Xd> jac) const noexcept;

  /// 6 x nv centroidal momentum matrix A_G: [m cdot; L_G] = A_G v, with L_G the angular momentum
  /// about the CoM in world coordinates [kg m^2/s]. Rows 3..5 are I_all of the paper's eq. (6);
  /// its columns 3..5 are I_base (= composite_inertia_com()). Uses internal workspaces.
  void centroidal_momentum_matrix(Eigen::Ref<Matrix6Xd> cmm) noexcept;
  /// Centroidal momentum [m cdot; L_G] at velocity v (computed as A_G v without forming A_G).
  Vector6d centroidal_momentum(const Eigen::Ref<const Eigen::VectorXd>& v) noexcept;

  /// Composite rigid-body inertia of the whole robot about its CoM in world coordinates
  /// [kg m^2]: I_base of eq. (6), the angular momentum per unit base angular velocity with all
  /// joints locked. Rotate with R_b^T ... R_b for the base frame, where the paper's constant
  /// diagonal I approximates it.
  Matrix3d composite_inertia_com() const noexcept;

 private:
  void subtree_composites() noexcept;
  // The body of update(), inlined into its portable and its AVX2 + FMA form (update_avx2).
  void forward_pass(const Configuration& q) noexcept;
  void update_avx2(const Configuration& q) noexcept;

  const RobotModel* model_;
  int nb_;
  std::vector<Pose> pose_;              // world pose per body
  std::vector<Vector3d> axis_world_;    // joint axis in world per body
  std::vector<Vector3d> com_world_;     // body CoM in world
  std::vector<double> subtree_mass_;    // constant
  std::vector<Vector3d> subtree_mc_;    // sum of m c over the subtree (world)
  std::vector<Matrix3d> subtree_irot_;  // sum of I^w - m hat(c)^2 over the subtree (workspace)
  // Per body: the axis index 0..2 of a revolute joint about a coordinate axis of an unrotated
  // placement (update() then rotates two columns of the parent's rotation in place of two
  // 3 x 3 products), kIdentityPlacement for another joint with an unrotated placement, else
  // kGeneralJoint.
  static constexpr signed char kIdentityPlacement = -1, kGeneralJoint = -2;
  std::vector<signed char> joint_kind_;
  std::vector<double> sin_, cos_;  // per joint: sin and cos of its angle (update() workspace)
  bool simd_ = false;              // update() through update_avx2 (AVX2 sin, cos and FMA)
  Vector3d com_ = Vector3d::Zero();
  Vector3d base_position_ = Vector3d::Zero();
};

}  // namespace mcpc::robot

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/robot/detail/kinematics_impl.hpp"
#endif
