// Rigid transform (rotation + position) used for link, frame and task poses.
#pragma once

#include "mcpc/config/abi.hpp"

#include <Eigen/Dense>

#include "mcpc/math/types.hpp"

namespace mcpc::robot {

/// Pose of a frame B in a frame A: p_A = rotation * p_B + position.
/// Stored as a 3x3 rotation and a 3-vector (no 4x4 homogeneous matrix) for speed.
struct Pose {
  Matrix3d rotation = Matrix3d::Identity();
  Vector3d position = Vector3d::Zero();

  /// Composition: (this * other) maps frame C coordinates to A when this = A<-B, other = B<-C.
  Pose operator*(const Pose& other) const noexcept {
    Pose out;
    out.rotation.noalias() = rotation * other.rotation;
    out.position.noalias() = rotation * other.position;
    out.position += position;
    return out;
  }

  /// Transforms a point given in B into A.
  Vector3d act(const Vector3d& p) const noexcept { return rotation * p + position; }

  /// Inverse transform (B<-A).
  Pose inverse() const noexcept {
    Pose out;
    out.rotation = rotation.transpose();
    out.position.noalias() = -(out.rotation * position);
    return out;
  }
};

}  // namespace mcpc::robot
