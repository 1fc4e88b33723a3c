// Common fixed-size types and physical constants.
#pragma once

#include "mcpc/config/abi.hpp"

#include <Eigen/Dense>

namespace mcpc {

using Vector3d = Eigen::Vector3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix3d = Eigen::Matrix3d;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

/// Standard gravity [m/s^2]; the world frame is z up, so gravity is (0, 0, -kGravity).
inline constexpr double kGravity = 9.80665;

/// Gravitational acceleration vector pointing *up*, the paper's g = [0 0 g]^T (eq. 1a) [m/s^2].
inline Vector3d gravity_up() { return Vector3d(0.0, 0.0, kGravity); }

}  // namespace mcpc
