// Common fixed-size types and physical constants.
#pragma once

#include "mcpc/config/abi.hpp"

#include <Eigen/Dense>

namespace mcpc {

using Vector3d = Eigen::Vector3d;
using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix3d = Eigen::Matrix3d;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

namespace detail {
// 3 x 3 products on the coefficients, without an instantiation of Eigen's product machinery for
// each expression type in every unit that includes the core (docs/performance.md, "Compile
// time"). Each sum is formed in the order Eigen's fixed-size (lazy) product forms it (SSE2, no
// FMA), so the results are the same to the bit (tests/math/test_small3.cpp): rows 0 and 1 of a
// column of a * b or a * v as one packet of two, (p0 + p1) + p2; row 2 by Eigen's unrolled scalar
// reduction, which halves the range, p0 + (p1 + p2); a row of a^T (contiguous) by its vectorized
// reduction, (p0 + p1) + p2.

/// m v, v three contiguous doubles (as Eigen's Matrix3d * Vector3d).
inline Vector3d mat3_vec(const Matrix3d& m, const double* v) noexcept {
  return Vector3d(m(0, 0) * v[0] + m(0, 1) * v[1] + m(0, 2) * v[2],
                  m(1, 0) * v[0] + m(1, 1) * v[1] + m(1, 2) * v[2],
                  m(2, 0) * v[0] + (m(2, 1) * v[1] + m(2, 2) * v[2]));
}
/// m^T v, v three contiguous doubles (as m.transpose() * v).
inline Vector3d mat3t_vec(const Matrix3d& m, const double* v) noexcept {
  return Vector3d(m(0, 0) * v[0] + m(1, 0) * v[1] + m(2, 0) * v[2],
                  m(0, 1) * v[0] + m(1, 1) * v[1] + m(2, 1) * v[2],
                  m(0, 2) * v[0] + m(1, 2) * v[1] + m(2, 2) * v[2]);
}
/// a b (as a * b).
inline Matrix3d mat3_mat3(const Matrix3d& a, const Matrix3d& b) noexcept {
  Matrix3d c;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i)
      c(i, j) = i < 2 ? a(i, 0) * b(0, j) + a(i, 1) * b(1, j) + a(i, 2) * b(2, j)
                      : a(i, 0) * b(0, j) + (a(i, 1) * b(1, j) + a(i, 2) * b(2, j));
  }
  return c;
}
/// a^T b (as a.transpose() * b).
inline Matrix3d mat3t_mat3(const Matrix3d& a, const Matrix3d& b) noexcept {
  Matrix3d c;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i)
      c(i, j) = a(0, i) * b(0, j) + a(1, i) * b(1, j) + a(2, i) * b(2, j);
  }
  return c;
}
/// a b^T (as a * b.transpose()).
inline Matrix3d mat3_mat3t(const Matrix3d& a, const Matrix3d& b) noexcept {
  Matrix3d c;
  for (int j = 0; j < 3; ++j) {
    for (int i = 0; i < 3; ++i)
      c(i, j) = i < 2 ? a(i, 0) * b(j, 0) + a(i, 1) * b(j, 1) + a(i, 2) * b(j, 2)
                      : a(i, 0) * b(j, 0) + (a(i, 1) * b(j, 1) + a(i, 2) * b(j, 2));
  }
  return c;
}
/// [a; b].
inline Vector6d join6(const Vector3d& a, const Vector3d& b) noexcept {
  Vector6d w;
  w(0) = a(0);
  w(1) = a(1);
  w(2) = a(2);
  w(3) = b(0);
  w(4) = b(1);
  w(5) = b(2);
  return w;
}
}  // namespace detail

/// Standard gravity [m/s^2]; the world frame is z up, so gravity is (0, 0, -kGravity).
inline constexpr double kGravity = 9.80665;

/// Gravitational acceleration vector pointing *up*, the paper's g = [0 0 g]^T (eq. 1a) [m/s^2].
inline Vector3d gravity_up() { return Vector3d(0.0, 0.0, kGravity); }

}  // namespace mcpc
