// Swing trajectory of a limb end between two contacts (paper Sec. V: the limb ends follow the
// contact sequence C^d; the paper does not specify the swing curve, this is ours).
//
// Position: a cubic Bezier curve with control points
//   b0 = p_start, b1 = p_start + d n_start + mid_offset, b2 = p_target + d n_target + mid_offset,
//   b3 = p_target,
// so the limb end leaves along the start contact's normal n_start and arrives along the target's
// normal n_target (both tangents are the normals). d = height / 0.75, so that between two
// coplanar contacts with equal normals the apex is exactly `height` above the surface
// (the Bezier's mid point lies at 3/4 of the control offset).
// Orientation: R(s) = R_start exp(s log(R_start^T R_target)) (geodesic on SO(3)).
// Timing: both share the minimum-jerk scaling s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5,
// tau = (t - t_start) / duration, so velocity and acceleration are zero at both ends: the
// velocity is continuous with the (static) contacts before and after the swing.
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include "mcpc/math/pose.hpp"
#include "mcpc/math/types.hpp"

namespace mcpc::motion {

/// Shape parameters of one swing.
struct SwingParams {
  double height = 0.1;  ///< apex clearance along the normals for coplanar contacts [m]
  /// Added to both middle control points [m], world frame (e.g. pull a toe back from a ladder
  /// rung before lifting it); the curve moves by 0.75 x this at its middle.
  Vector3d mid_offset = Vector3d::Zero();

  /// Throws std::invalid_argument when height < 0 or a value is not finite.
  void validate() const;
};

/// Pose and velocity of the swinging limb end at one time.
struct SwingSample {
  robot::Pose pose;                                 ///< world pose of the limb end's contact frame
  Vector3d linear_velocity = Vector3d::Zero();      ///< [m/s], world
  Vector3d angular_velocity = Vector3d::Zero();     ///< [rad/s], world
  Vector3d linear_acceleration = Vector3d::Zero();  ///< [m/s^2], world
};

class SwingTrajectory {
 public:
  SwingTrajectory() = default;
  /// Swing from `start` (at t_start [s]) to `target` (at t_end [s]). The normals are the z
  /// columns of the two rotations. Throws std::invalid_argument when t_end <= t_start or the
  /// params are invalid.
  SwingTrajectory(const robot::Pose& start, const robot::Pose& target, double t_start, double t_end,
                  const SwingParams& params = {});

  /// Sample at time t [s]; t is clamped to [t_start, t_end]. noexcept, no allocation.
  SwingSample evaluate(double t) const noexcept;
  /// Pose only (cheaper).
  robot::Pose pose_at(double t) const noexcept;

  double start_time() const noexcept { return t_start_; }
  double end_time() const noexcept { return t_end_; }
  const robot::Pose& start() const noexcept { return start_; }
  const robot::Pose& target() const noexcept { return target_; }

 private:
  robot::Pose start_;
  robot::Pose target_;
  Vector3d b1_ = Vector3d::Zero();
  Vector3d b2_ = Vector3d::Zero();
  Vector3d rot_log_ = Vector3d::Zero();  // log(R_start^T R_target), body frame of start
  double t_start_ = 0.0;
  double t_end_ = 1.0;
};

}  // namespace mcpc::motion

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/motion/detail/swing_trajectory_impl.hpp"
#endif
