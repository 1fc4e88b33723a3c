// Floating-base configuration and velocity conventions of mcpc's robot layer.
//
// Configuration q = (base position p_b [m] in world, base rotation R_b (base -> world), joint
// positions q_j [rad or m] in RobotModel joint order).
// Generalized velocity v (size 6 + n_joints) = [ pdot_b (linear velocity of the base origin in
// world) [m/s]; omega_b (angular velocity of the base in WORLD coordinates) [rad/s]; qdot_j ].
// Jacobians (Kinematics) and the IK step are expressed in this velocity. MuJoCo's free joint uses
// the same linear part but the angular velocity in the BASE frame: omega_mujoco = R_b^T omega_b.
#pragma once

#include "mcpc/config/abi.hpp"

#include <Eigen/Dense>

#include "mcpc/math/so3.hpp"
#include "mcpc/math/types.hpp"

namespace mcpc::robot {

/// Number of velocity coordinates of the floating base (linear + angular).
inline constexpr int kBaseDof = 6;

struct Configuration {
  Vector3d base_position = Vector3d::Zero();      ///< [m], world frame
  Matrix3d base_rotation = Matrix3d::Identity();  ///< base -> world
  Eigen::VectorXd joints;                         ///< [rad] (revolute) / [m] (prismatic)

  Configuration() = default;
  explicit Configuration(int num_joints) : joints(Eigen::VectorXd::Zero(num_joints)) {}
};

/// q <- q (+) v dt: base position += pdot dt, base rotation <- exp(omega dt) R (omega in world),
/// joints += qdot dt. v has size 6 + q.joints.size(). Allocation-free.
inline void integrate(Configuration& q, const Eigen::Ref<const Eigen::VectorXd>& v,
                      double dt) noexcept {
  q.base_position += dt * v.head<3>();
  const Matrix3d r = so3::exp(dt * v.segment<3>(3)) * q.base_rotation;
  q.base_rotation = r;
  q.joints += dt * v.tail(q.joints.size());
}

}  // namespace mcpc::robot
