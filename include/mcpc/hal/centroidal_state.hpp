// The centroidal state r = [c; alpha] and its rates, as exchanged between the state estimator (or
// the simulated plant), the preview planner output r^d and the centroidal feedback (eq. 11).
//
// Orientation is carried three ways because the paper uses all three: the rotation matrix R (for
// log(R^d R^a^T) in eq. 11b), the ZYX Euler angles alpha (the planner's state, eq. 7) and their
// rates alpha-dot (the D term of eq. 11b). The angular velocity omega is the physical rate of
// R; the paper approximates omega ~ alpha-dot (Sec. V-F), the exact map is in math/so3.hpp.
#pragma once

#include "mcpc/config/abi.hpp"

#include <cmath>

#include "mcpc/math/so3.hpp"
#include "mcpc/math/types.hpp"

namespace mcpc {

/// Centroidal state of the robot, all in the world frame (z up).
/// The fields are redundant (rotation / euler, euler_rate / angular_velocity); use the factories
/// to keep them consistent.
struct CentroidalState {
  Vector3d com = Vector3d::Zero();           ///< CoM position c [m]
  Vector3d com_velocity = Vector3d::Zero();  ///< CoM velocity c-dot [m/s]
  Matrix3d rotation = Matrix3d::Identity();  ///< base-link orientation R (base to world)
  Vector3d euler = Vector3d::Zero();         ///< ZYX Euler angles alpha [roll, pitch, yaw] [rad]
  Vector3d euler_rate = Vector3d::Zero();    ///< alpha-dot [rad/s]
  Vector3d angular_velocity =
      Vector3d::Zero();  ///< base-link angular velocity omega, world [rad/s]

  /// From the planner's coordinates (c, c-dot, alpha, alpha-dot); R and omega are computed.
  static CentroidalState from_euler(const Vector3d& c, const Vector3d& c_dot, const Vector3d& alpha,
                                    const Vector3d& alpha_dot) noexcept {
    CentroidalState s;
    s.com = c;
    s.com_velocity = c_dot;
    s.euler = alpha;
    s.euler_rate = alpha_dot;
    s.rotation = so3::from_euler_zyx(alpha);
    s.angular_velocity = euler_zyx_rates_to_angular_velocity(alpha, alpha_dot);
    return s;
  }

  /// From an estimator's coordinates (c, c-dot, R, omega in world); alpha and alpha-dot computed.
  static CentroidalState from_rotation(const Vector3d& c, const Vector3d& c_dot,
                                       const Matrix3d& rotation,
                                       const Vector3d& omega_world) noexcept {
    CentroidalState s;
    s.com = c;
    s.com_velocity = c_dot;
    s.rotation = rotation;
    s.angular_velocity = omega_world;
    s.euler = so3::to_euler_zyx(rotation);
    s.euler_rate = angular_velocity_to_euler_zyx_rates(s.euler, omega_world);
    return s;
  }

  /// True when every field is finite.
  bool all_finite() const noexcept {
    return com.allFinite() && com_velocity.allFinite() && rotation.allFinite() &&
           euler.allFinite() && euler_rate.allFinite() && angular_velocity.allFinite();
  }
};

}  // namespace mcpc
