// Independent evaluation of the optimality (KKT) conditions of
//
//     min_x ||A x - b||^2 + eps ||x||^2,  x >= 0,
//
// in long double (64-bit mantissa, exponent range 1e+-4932), for the NNLS tests. Same definition
// as NnlsSolver::solve (include/mcpc/contact/nnls.hpp):
//
//     G = A^T (A x - b) + eps x,  n_j = sqrt(|a_j|^2 + eps),  s = |b| + sum_j n_j x_j,
//     kkt(x) = max( max_j max(0, -G_j) / (n_j s),  max_{x_j > 0} |G_j| / (n_j s) ).
//
// Bounds used by the tests (f = the objective, convex quadratic, grad f = 2 G): for any two
// feasible points x, z with scaled KKT errors k_x, k_z and scales s_x, s_z,
//     f(z) >= f(x) + <grad f(x), z - x> + |A (z - x)|^2 + eps |z - x|^2, and
//     <G(x), z - x> >= -k_x s_x sum_j n_j (x_j + z_j) >= -k_x s_x (s_x + s_z),
// so
//     f(x) - f(z) <= 2 k_x s_x (s_x + s_z),
//     |A (x - z)|^2 + eps |x - z|^2 <= 2 (k_x s_x + k_z s_z) (s_x + s_z).
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "../common/keep_max.hpp"  // also from tests/fuzz, whose include path lacks tests/

namespace mcpc::test {

struct KktReport {
  long double kkt = 0.0L;    ///< Scaled KKT error (inf if x has a negative or non-finite entry).
  long double scale = 0.0L;  ///< s = |b| + sum_j n_j x_j.
  long double objective = 0.0L;  ///< ||A x - b||^2 + eps ||x||^2.
};

inline KktReport evaluate_kkt(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, double eps,
                              const Eigen::VectorXd& x) {
  using ld = long double;
  const Eigen::Index m = a.rows();
  const Eigen::Index n = a.cols();
  KktReport rep;
  for (Eigen::Index j = 0; j < n; ++j) {
    if (!(x(j) >= 0.0) || !std::isfinite(x(j))) {
      rep.kkt = std::numeric_limits<ld>::infinity();
      return rep;
    }
  }
  Eigen::Matrix<ld, Eigen::Dynamic, 1> r(m);
  for (Eigen::Index i = 0; i < m; ++i) {
    ld acc = -static_cast<ld>(b(i));
    for (Eigen::Index j = 0; j < n; ++j)
      acc += static_cast<ld>(a(i, j)) * static_cast<ld>(x(j));
    r(i) = acc;
  }
  ld b2 = 0.0L, r2 = 0.0L, x2 = 0.0L;
  for (Eigen::Index i = 0; i < m; ++i) {
    b2 += static_cast<ld>(b(i)) * static_cast<ld>(b(i));
    r2 += r(i) * r(i);
  }
  Eigen::Matrix<ld, Eigen::Dynamic, 1> norm(n);
  ld s = std::sqrt(b2);
  for (Eigen::Index j = 0; j < n; ++j) {
    ld c2 = static_cast<ld>(eps);
    for (Eigen::Index i = 0; i < m; ++i)
      c2 += static_cast<ld>(a(i, j)) * static_cast<ld>(a(i, j));
    norm(j) = std::sqrt(c2);
    s += norm(j) * static_cast<ld>(x(j));
    x2 += static_cast<ld>(x(j)) * static_cast<ld>(x(j));
  }
  rep.scale = s;
  rep.objective = r2 + static_cast<ld>(eps) * x2;
  if (s == 0.0L) return rep;
  ld worst = 0.0L;
  for (Eigen::Index j = 0; j < n; ++j) {
    if (norm(j) == 0.0L) continue;  // zero column, eps = 0: G_j = 0 exactly
    ld g = static_cast<ld>(eps) * static_cast<ld>(x(j));
    for (Eigen::Index i = 0; i < m; ++i)
      g += static_cast<ld>(a(i, j)) * r(i);
    const ld v = x(j) > 0.0 ? std::abs(g) : std::max(0.0L, -g);
    mcpc::test::keep_max(worst, v / (norm(j) * s));
  }
  rep.kkt = worst;
  return rep;
}

/// How far the objective NnlsSolver reports may be from rep.objective = f(x): the solver
/// evaluates r = b - A x in double, |dr| <= gamma s with gamma = (rows + cols + 2) u, so
/// |f_reported - f| <= 2 |r| gamma s + (gamma s)^2 (+ the same relative rounding of the sums and
/// the subnormal spacing); the factors 4 leave room for the eps |x|^2 term and the scaling.
/// Beyond DBL_MAX this is also what decides: an f more than this above DBL_MAX must be reported
/// as inf (kOutOfRange); one within it of a finite value may be reported finite, since the
/// evaluation cannot tell (|b| = 1e301 leaves a rounding of ~(1e-15 |b|)^2 = 1e572 in f).
inline long double objective_tolerance(const KktReport& rep, Eigen::Index rows, Eigen::Index cols) {
  const long double gamma = static_cast<long double>(rows + cols + 2) * 0x1p-53L;
  const long double f = rep.objective;
  return 4.0L * gamma * rep.scale * (std::sqrt(f) + gamma * rep.scale) + 4.0L * gamma * f +
         0x1p-1070L;
}

/// True when the reported objective is f(x) to objective_tolerance(), inf included: inf exactly
/// when f may exceed DBL_MAX, and required when f surely does.
inline bool objective_matches(double reported, const KktReport& rep, Eigen::Index rows,
                              Eigen::Index cols) {
  const long double f = rep.objective;
  const long double tol = objective_tolerance(rep, rows, cols);
  const long double max = std::numeric_limits<double>::max();
  if (reported == std::numeric_limits<double>::infinity()) return f + tol > max;
  if (f - tol > max) return false;
  return std::abs(static_cast<long double>(reported) - f) <= tol;
}

}  // namespace mcpc::test
