// NnlsSolver (nnls.hpp), certificate: the KKT check of a solution, in working units and in the
// caller's units.
// A part of nnls_impl.hpp, compiled in its translation unit: include that header, not this one.
#pragma once

#ifndef MCPC_CONTACT_NNLS_IMPL_PARTS
#error "a part of mcpc/contact/detail/nnls_impl.hpp: include that header"
#endif

namespace mcpc::contact {

// ---- KKT check -------------------------------------------------------------------------------
//
// r = b - A x, G_j = eps x_j - a_j^T r, n_j^2 = |a_j|^2 + eps, s = |b| + sum_j n_j x_j;
// kkt = max_j violation_j / (n_j s) with violation |G_j| where x_j > 0 and max(0, -G_j) where
// x_j = 0. One pass A x (support only) and one A^T r.

MCPC_INLINE NnlsSolver::Check NnlsSolver::check(const MatRef& a, const VecRef& b,
                                                double eps) noexcept {
  if (rows_ == 6) return check_impl<6>(a, b, eps);
  return check_impl<0>(a, b, eps);
}

template <int N>
NnlsSolver::Check NnlsSolver::check_impl(const MatRef& a, const VecRef& b, double eps) noexcept {
  // Columns as Eigen vectors of the compile-time row count (6: packed SSE2 kernels) or dynamic.
  constexpr int kRows = N > 0 ? N : Eigen::Dynamic;
  using Col = Eigen::Map<const Eigen::Matrix<double, kRows, 1>>;
  const int m = N > 0 ? N : rows_;
  const int n = cols_;
  const double* const A = a.data();
  const Eigen::Index lda = a.outerStride();
  const double* const x = x_.data();
  const double* const cs = col_sq_.data();
  constexpr int kMaxRows = N > 0 ? N : kNnlsMaxRowsLimit;
  Eigen::Matrix<double, kRows, 1, 0, kMaxRows, 1> r = b.head(m);
  double xd2 = 0.0;  // sum_j n_j^2 x_j^2
  double x2 = 0.0;
  for (int j = 0; j < n; ++j) {  // branch-free: the support pattern is not predictable
    const double xj = x[j];
    r.noalias() -= xj * Col(A + j * lda, m);
    xd2 += (cs[j] + eps) * xj * xj;
    x2 += xj * xj;
  }
  const double r2 = r.squaredNorm();
  // The largest violation_j^2 / n_j^2 (a division only when the maximum grows, which is rare).
  double worst2 = 0.0;
  double zero = 0.0;  // NaN if any x_j is not finite
  for (int j = 0; j < n; ++j) {
    const double acc = Col(A + j * lda, m).dot(r);
    const double xj = x[j];
    zero += xj * 0.0;
    const double g = eps * xj - acc;
    const double v = xj > 0.0 ? g : std::min(0.0, g);
    const double d = cs[j] + eps;
    if (v * v > worst2 * d) worst2 = v * v / d;  // d = 0 only for a zero column with eps = 0: v = 0
  }
  const double worst = std::sqrt(worst2);
  // s = |b| + sum_j n_j x_j; its lower bound |b| + sqrt(sum n_j^2 x_j^2) (Cauchy-Schwarz) gives a
  // stricter test without a square root per column; the exact s only if that test fails.
  const double bn = std::sqrt(b2_);
  double s = bn + std::sqrt(xd2);
  Check out;
  out.objective = r2 + eps * x2;
  out.kkt = s > 0.0 ? worst / s : 0.0;
  if (!(out.kkt <= kAcceptTol) && zero == 0.0) {
    s = bn;
    for (int j = 0; j < n; ++j) {
      if (x[j] > 0.0) s += std::sqrt(cs[j] + eps) * x[j];
    }
    out.kkt = s > 0.0 ? worst / s : 0.0;
  }
  // Rounding of r: gamma s with gamma = (rows + cols + 2) u; s at most |b| + sqrt(cols) times
  // sqrt(sum n_j^2 x_j^2) (Cauchy-Schwarz), or the exact s when that bound is too loose.
  const double gamma = static_cast<double>(m + n + 2) * kUnitRoundoff;
  bool fits = not_worse_than_zero(out.objective, gamma * (bn + std::sqrt(n * xd2)), b2_);
  if (!fits && zero == 0.0) {
    double s_exact = bn;
    for (int j = 0; j < n; ++j) {
      if (x[j] > 0.0) s_exact += std::sqrt(cs[j] + eps) * x[j];
    }
    fits = not_worse_than_zero(out.objective, gamma * s_exact, b2_);
  }
  out.ok = zero == 0.0 && std::isfinite(out.objective) && std::isfinite(s) &&
           out.kkt <= kAcceptTol && fits;
  return out;
}

// ---- KKT check in the caller's units --------------------------------------------------------
//
// For the problems the working units cannot resolve (kTinyColumnSq; entries of x rounded on the
// way back). Each column of the stacked matrix [A; sqrt(eps) I] is scaled by its own power of two
// g_j = 2^e_j (its largest entry, sqrt(eps) included, then lies in [1/2, 1)) and b by
// beta = 2^e_b (largest entry in [1/2, 1)): a_j = g_j a'_j, eps = g_j^2 eps'_j, b = beta b',
// x_j = (beta / g_j) y_j. Then
//     r = beta r',  r' = b' - sum_j a'_j y_j,       G_j = g_j beta (eps'_j y_j - a'_j^T r'),
//     n_j = g_j n'_j,  n'_j^2 = |a'_j|^2 + eps'_j,  s = beta s',  s' = |b'| + sum_j n'_j y_j,
//     f = beta^2 (|r'|^2 + sum_j eps'_j y_j^2),
// so violation_j / (n_j s) is the same expression in the primed quantities, with n'_j in
// [1/2, sqrt(rows + 1)] and |b'| in [1/2, sqrt(rows)]: nothing squared leaves the double range
// unless s' or f does (then the check fails and finish() reports kOutOfRange). Rounding: a'_j and
// b' are exact but for entries below 2^-1074 of their column's (or b's) largest (an absolute
// 2^-1075 against n'_j >= 1/2), y_j is exact but when subnormal (a term below 2^-1074 |b'|), and
// the sums are those of check_impl: the same (rows + cols + 2) u bound, so the same kAcceptTol.
// Workspace: e_j in grad_, y_j in z_, n'_j in s_step_ (free once the stages are done). O(rows
// cols) ldexp calls: only for these rare problems.

MCPC_INLINE NnlsSolver::Check NnlsSolver::check_caller(const MatRef& a, const VecRef& b, double eps,
                                                       int eb) noexcept {
  const int m = rows_;
  const int n = cols_;
  double bmax = 0.0;
  for (int i = 0; i < m; ++i)
    bmax = std::max(bmax, std::abs(b(i)));
  Check out;
  if (bmax == 0.0) return out;  // not reached: b = 0 returns before any check
  const int e_b = std::ilogb(bmax) + 1;
  const double root_eps = std::sqrt(eps);
  double* const e = grad_.data();
  double* const y = z_.data();
  double* const nn = s_step_.data();
  Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kNnlsMaxRowsLimit, 1> r(m);
  for (int i = 0; i < m; ++i)
    r(i) = std::ldexp(b(i), -e_b);
  const double b2 = r.squaredNorm();
  double reg = 0.0;  // sum_j eps'_j y_j^2
  double sx = 0.0;   // sum_j n'_j y_j
  bool finite = true;
  for (int j = 0; j < n; ++j) {
    double cmax = root_eps;
    for (int i = 0; i < m; ++i)
      cmax = std::max(cmax, std::abs(a(i, j)));
    if (cmax == 0.0) {  // zero column with eps = 0: G_j = 0 whatever x_j
      e[j] = 0.0;
      y[j] = 0.0;
      nn[j] = 0.0;
      continue;
    }
    const int ej = std::ilogb(cmax) + 1;
    const double eps_j = std::ldexp(eps, -2 * ej);
    double sq = eps_j;
    for (int i = 0; i < m; ++i) {
      const double v = std::ldexp(a(i, j), -ej);
      sq += v * v;
    }
    e[j] = ej;
    nn[j] = std::sqrt(sq);
    const double yj = std::ldexp(x_(j), ej - e_b);
    y[j] = yj;
    finite &= std::isfinite(yj);
    if (yj > 0.0) {
      for (int i = 0; i < m; ++i)
        r(i) -= std::ldexp(a(i, j), -ej) * yj;
      sx += nn[j] * yj;
      reg += eps_j * yj * yj;
    }
  }
  const double r2 = r.squaredNorm();
  const double sn = std::sqrt(b2) + sx;
  double worst = 0.0;
  for (int j = 0; j < n; ++j) {
    if (nn[j] == 0.0) continue;
    const int ej = static_cast<int>(e[j]);
    double acc = 0.0;
    for (int i = 0; i < m; ++i)
      acc += std::ldexp(a(i, j), -ej) * r(i);
    const double g = std::ldexp(eps, -2 * ej) * y[j] - acc;
    const double v = x_(j) > 0.0 ? std::abs(g) : std::max(0.0, -g);
    worst = std::max(worst, v / nn[j]);
  }
  const double f = r2 + reg;
  out.kkt = worst / sn;  // sn >= |b'| >= 1/2
  out.objective = std::ldexp(f, 2 * (e_b - eb));
  const double gamma = static_cast<double>(m + n + 2) * kUnitRoundoff;
  out.ok = finite && std::isfinite(f) && std::isfinite(sn) && out.kkt <= kAcceptTol &&
           not_worse_than_zero(f, gamma * sn, b2);
  if (!(out.kkt >= 0.0)) out.kkt = std::numeric_limits<double>::infinity();  // NaN: not finite
  return out;
}

}  // namespace mcpc::contact
