// Rotations: skew matrices, the exponential and logarithm maps of SO(3), ZYX Euler angles and
// their rates.
//
// The paper uses log(R) in the orientation feedback (eq. 11b) and in damping control (eq. 15,
// 16b), exp(a x) in eq. (16b), and ZYX Euler angles alpha for the orientation axes of the preview
// planner (eq. 7, Sec. V-F). All functions here are noexcept, allocation-free and header-only.
#pragma once

#include "mcpc/config/abi.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "mcpc/math/types.hpp"

namespace mcpc::so3 {

/// Skew-symmetric matrix [v x] such that hat(v) * w == v.cross(w).
inline Matrix3d hat(const Vector3d& v) noexcept {
  Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

/// Inverse of hat() for a skew-symmetric matrix (the skew part of a general matrix otherwise).
inline Vector3d vee(const Matrix3d& m) noexcept {
  return 0.5 * Vector3d(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1));
}

/// exp(a x): rotation matrix of the axis-angle vector a [rad] (Rodrigues' formula), eq. (16b).
inline Matrix3d exp(const Vector3d& a) noexcept {
  const double t2 = a.squaredNorm();
  double s;  // sin(t) / t
  double c;  // (1 - cos(t)) / t^2
  if (t2 < 0.0625) {
    // |a| < 0.25 rad (the increments of the damping control and the IK): Taylor series to t^10
    // in Horner form instead of sin and cos. The first omitted terms, t^12 / 13! and t^12 / 14!,
    // are below 1e-17 of s and c here, inside their rounding.
    s = 1.0 -
        t2 / 6.0 * (1.0 - t2 / 20.0 * (1.0 - t2 / 42.0 * (1.0 - t2 / 72.0 * (1.0 - t2 / 110.0))));
    c = 0.5 *
        (1.0 - t2 / 12.0 *
                   (1.0 - t2 / 30.0 * (1.0 - t2 / 56.0 * (1.0 - t2 / 90.0 * (1.0 - t2 / 132.0)))));
  } else {
    const double t = std::sqrt(t2);
    s = std::sin(t) / t;
    c = (1.0 - std::cos(t)) / t2;
  }
  // I + s K + c K^2 (K = hat(a)) on the coefficients, in the order of the Eigen expression
  // Matrix3d::Identity() + s * k + c * k * k: (I + s K) + (c K) K.
  const Matrix3d k = hat(a);
  Matrix3d r;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i) {
      const double k2 = (c * k(i, 0)) * k(0, j) + (c * k(i, 1)) * k(1, j) + (c * k(i, 2)) * k(2, j);
      r(i, j) = ((i == j ? 1.0 : 0.0) + s * k(i, j)) + k2;
    }
  }
  return r;
}

/// Below this sin(angle) (and an angle under pi / 2), log() sums a series instead of atan2.
inline constexpr double kLogSeriesSin = 1e-2;

/// log(R): axis-angle vector [rad] of a rotation matrix, angle in [0, pi]; eq. (11b), (15), (16b).
/// Accurate near identity (series) and near pi (axis from the symmetric part).
inline Vector3d log(const Matrix3d& r) noexcept {
  const Vector3d w = vee(r);  // sin(t) * axis
  const double sin_t = w.norm();
  const double cos_t = std::max(-1.0, std::min(1.0, 0.5 * (r.trace() - 1.0)));
  if (sin_t < kLogSeriesSin && cos_t > 0.0) {
    // t < 0.01 rad (the IK's and the stabilizer's errors): t / sin(t) = asin(s) / s = 1 + s^2/6
    // + 3 s^4/40 + 5 s^6/112 + ..., without atan2; the first omitted term, 35 s^8/1152, is below
    // 4e-18 here.
    const double s2 = sin_t * sin_t;
    return (1.0 + s2 * (1.0 / 6.0 + s2 * (3.0 / 40.0 + s2 * (5.0 / 112.0)))) * w;
  }
  const double t = std::atan2(sin_t, cos_t);
  if (cos_t > -0.9) return (t / sin_t) * w;
  // Near pi, sin(t) carries no precision: use B = (R + R^T)/2 - cos(t) I = (1 - cos(t)) n n^T.
  const Matrix3d b = 0.5 * (r + r.transpose()) - cos_t * Matrix3d::Identity();
  Eigen::Index i = 0;
  b.diagonal().maxCoeff(&i);
  Vector3d n = b.col(i) / std::sqrt(std::max(b(i, i), 1e-300));
  n.normalize();
  if (n.dot(w) < 0.0) n = -n;
  return t * n;
}

/// True for a rotation matrix: ||R^T R - I||_F <= tol and det R > 0 (false for any non-finite
/// entry, which makes the error NaN or inf). A finite matrix that is not a rotation (1e300 I, 0)
/// makes log(), the compliance poses and the wrench frames meaningless (NaN or overflowing), so
/// inputs are checked with this. 1e-6 accepts any rotation an estimator or an integrator keeps
/// renormalized. About 50 flops: the six distinct entries of R^T R and the triple product.
inline bool is_rotation(const Matrix3d& r, double tol = 1e-6) noexcept {
  const auto c0 = r.col(0), c1 = r.col(1), c2 = r.col(2);
  const double e00 = c0.squaredNorm() - 1.0, e11 = c1.squaredNorm() - 1.0;
  const double e22 = c2.squaredNorm() - 1.0;
  const double e01 = c0.dot(c1), e02 = c0.dot(c2), e12 = c1.dot(c2);
  const double err2 = e00 * e00 + e11 * e11 + e22 * e22 + 2.0 * (e01 * e01 + e02 * e02 + e12 * e12);
  return err2 <= tol * tol && c0.dot(c1.cross(c2)) > 0.0;
}

/// Rotation matrix of ZYX Euler angles alpha = [roll (about x), pitch (about y), yaw (about z)]
/// [rad]: R = Rz(yaw) * Ry(pitch) * Rx(roll). This is the convention of the paper's Sec. V-F.
inline Matrix3d from_euler_zyx(const Vector3d& alpha) noexcept {
  const double cr = std::cos(alpha.x()), sr = std::sin(alpha.x());
  const double cp = std::cos(alpha.y()), sp = std::sin(alpha.y());
  const double cy = std::cos(alpha.z()), sy = std::sin(alpha.z());
  Matrix3d m;
  m << cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr,  //
      sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,   //
      -sp, cp * sr, cp * cr;
  return m;
}

/// ZYX Euler angles [roll, pitch, yaw] [rad] of a rotation matrix; pitch in [-pi/2, pi/2].
/// At the singularity (|pitch| = pi/2) roll is set to 0 and yaw absorbs the rotation.
inline Vector3d to_euler_zyx(const Matrix3d& r) noexcept {
  const double sp = std::max(-1.0, std::min(1.0, -r(2, 0)));
  const double pitch = std::asin(sp);
  if (std::abs(sp) > 1.0 - 1e-12) {
    return Vector3d(0.0, pitch, std::atan2(-r(0, 1), r(1, 1)));
  }
  return Vector3d(std::atan2(r(2, 1), r(2, 2)), pitch, std::atan2(r(1, 0), r(0, 0)));
}

}  // namespace mcpc::so3

namespace mcpc {

/// Matrix E(alpha) with omega_world = E(alpha) * alpha_dot for ZYX Euler angles
/// alpha = [roll, pitch, yaw] and R = Rz(yaw) Ry(pitch) Rx(roll) (so3::from_euler_zyx).
/// This is the paper's K_Euler (Sec. III-A-4), which the planner neglects. det E = cos(pitch).
inline Matrix3d euler_zyx_rate_matrix(const Vector3d& alpha) noexcept {
  const double cp = std::cos(alpha.y()), sp = std::sin(alpha.y());
  const double cy = std::cos(alpha.z()), sy = std::sin(alpha.z());
  Matrix3d e;
  e << cy * cp, -sy, 0.0,  //
      sy * cp, cy, 0.0,    //
      -sp, 0.0, 1.0;
  return e;
}

/// World-frame angular velocity [rad/s] from ZYX Euler angles [rad] and their rates [rad/s].
inline Vector3d euler_zyx_rates_to_angular_velocity(const Vector3d& alpha,
                                                    const Vector3d& alpha_dot) noexcept {
  return detail::mat3_vec(euler_zyx_rate_matrix(alpha), alpha_dot.data());
}

/// ZYX Euler rates [rad/s] from the world-frame angular velocity [rad/s]: alpha_dot = E^-1 omega.
/// Singular at |pitch| = pi/2: there cos(pitch) is clamped to +-1e-9 (result finite but large).
inline Vector3d angular_velocity_to_euler_zyx_rates(const Vector3d& alpha,
                                                    const Vector3d& omega) noexcept {
  double cp = std::cos(alpha.y());
  const double sp = std::sin(alpha.y());
  const double cy = std::cos(alpha.z()), sy = std::sin(alpha.z());
  if (std::abs(cp) < 1e-9) cp = cp < 0.0 ? -1e-9 : 1e-9;
  const double roll_rate = (cy * omega.x() + sy * omega.y()) / cp;
  const double pitch_rate = -sy * omega.x() + cy * omega.y();
  const double yaw_rate = omega.z() + sp * roll_rate;
  return Vector3d(roll_rate, pitch_rate, yaw_rate);
}

}  // namespace mcpc
