#pragma once
#include "mcpc/contact/detail/nnls_kernels.hpp"
#include "mcpc/contact/detail/nnls_row_kernels.hpp"
#include "mcpc/contact/nnls.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <stdexcept>
#include <string>

namespace mcpc::contact {

namespace detail {

// A column enters the Lawson-Hanson passive set only if its gradient exceeds this fraction of
// |a_j| |b| (rounding in the residual is ~1e-16 |b|, so 1e-12 leaves a wide margin).
constexpr double kGradTol = 1e-12;
// A column whose component orthogonal to the passive columns is below this fraction of its norm
// is numerically dependent and not admitted (its gradient is then below 1e-11 |a_j| |r|, inside
// the KKT tolerance).
constexpr double kDependenceTol = 1e-11;
// Regularized mode: a_j^T y within this fraction of |a_j| |y| of zero counts as either sign.
constexpr double kSignTol = 1e-13;
constexpr double kArmijo = 1e-4;
// Below this eps / max_j |a_j|^2 the dual Newton method is not used (its 6x6 system has a
// condition number ~ max |a_j|^2 / eps); Lawson-Hanson and, if needed, the stable fallback are.
constexpr double kMinRelativeEps = 1e-10;
// Above this eps / max_j |a_j|^2 the closed form x = max(0, A^T b) / eps is exact to rounding.
constexpr double kDominantRelativeEps = 0x1p60;
constexpr int kMaxLineSearch = 60;
// The check accepts half the guaranteed tolerance: its own rounding, at most
// (rows + cols + 2) u <= 9.4e-13 within the capacity limits, then cannot carry the true error of
// an accepted x past kNnlsKktTolerance.
constexpr double kAcceptTol = 0.5 * kNnlsKktTolerance;
// Squared norms of the columns of A and of b outside [2^-200, 2^200] make the solver work on
// copies scaled by powers of two (exact), so no intermediate quantity overflows or underflows.
constexpr double kWindowLow = 0x1p-200;
constexpr double kWindowHigh = 0x1p200;
constexpr double kUnitRoundoff = 0x1p-53;
// A non-zero column with |a_j|^2 + eps below this (working units) is out of range for the
// working-unit check: its violation, of order |a_j| s at most, is compared at tol |a_j| s, and
// squared that is below 2^-1000 for |a_j| < 2^-200 when s >= 2^-100 (the window of b), so it
// underflows. Such problems are certified in the caller's units (check_caller).
constexpr double kTinyColumnSq = 0x1p-400;

// Squared column norms of A (rows x cols, leading dimension lda) into sq, their maximum into
// a_max2 and their minimum into a_min2; returns whether every entry is finite. A squared norm that
// is not finite (NaN, or inf from a non-finite entry or from finite entries beyond ~1.3e154) sends
// that column to an exact test of its entries, so the common case costs one flag per column. N =
// rows at compile time (6: two-lane arithmetic) or 0.
// simd: column_norms6_avx2 for the norms (6 rows only).
template <int N>
bool column_pass(const double* a, Eigen::Index lda, int rows, int cols, double* sq, double& a_max2,
                 double& a_min2, [[maybe_unused]] bool simd) noexcept {
  const int m = N > 0 ? N : rows;
#if MCPC_AVX2
  if constexpr (N == 6) {
    if (simd) {
      if (column_norms6_avx2(a, lda, cols, sq, a_max2, a_min2)) return true;
      a_max2 = std::numeric_limits<double>::infinity();  // as below
      for (int j = 0; j < cols; ++j) {
        if (sq[j] <= std::numeric_limits<double>::max()) continue;
        for (int i = 0; i < 6; ++i) {
          if (!std::isfinite(a[j * lda + i])) return false;
        }
      }
      return true;
    }
  }
#endif
  auto one = [&](const double* c) {
    if constexpr (N == 6) {
      using In = Eigen::Map<const Eigen::Matrix<double, 2, 1>>;
      const Eigen::Matrix<double, 2, 1> v =
          In(c).cwiseAbs2() + In(c + 2).cwiseAbs2() + In(c + 4).cwiseAbs2();
      return v(0) + v(1);
    } else {
      double s = 0.0;
      for (int i = 0; i < m; ++i)
        s += c[i] * c[i];
      return s;
    }
  };
  double max0 = 0.0, max1 = 0.0;  // two chains of maxima and minima
  double min0 = std::numeric_limits<double>::infinity(), min1 = min0;
  bool bad = false;
  int j = 0;
  for (; j + 1 < cols; j += 2) {
    const double s0 = one(a + j * lda);
    const double s1 = one(a + (j + 1) * lda);
    sq[j] = s0;
    sq[j + 1] = s1;
    bad |= !(s0 <= std::numeric_limits<double>::max());
    bad |= !(s1 <= std::numeric_limits<double>::max());
    max0 = std::max(max0, s0);
    max1 = std::max(max1, s1);
    min0 = std::min(min0, s0);
    min1 = std::min(min1, s1);
  }
  if (j < cols) {
    sq[j] = one(a + j * lda);
    bad |= !(sq[j] <= std::numeric_limits<double>::max());
    max0 = std::max(max0, sq[j]);
    min0 = std::min(min0, sq[j]);
  }
  a_max2 = std::max(max0, max1);
  a_min2 = std::min(min0, min1);
  if (!bad) return true;
  a_max2 = std::numeric_limits<double>::infinity();  // NaN norms are not in the maximum
  for (j = 0; j < cols; ++j) {
    if (sq[j] <= std::numeric_limits<double>::max()) continue;
    const double* c = a + j * lda;
    for (int i = 0; i < m; ++i) {
      if (!std::isfinite(c[i])) return false;
    }
  }
  return true;
}

// The condition f(x) <= (1 + tol) |b|^2 (never worse than x = 0) for the true f, from the
// computed objective and a bound gamma_s of the rounding of the computed residual: the true |r|
// is within gamma_s of the computed one, so the true f is at most (sqrt(f) + gamma_s)^2 (to a
// relative 4u). Without the margin a solve whose x are huge and cancel (s >> |b| / u) passed with
// a computed residual of rounding noise while the true f was 1e209 |b|^2 (fuzz_nnls).
MCPC_INLINE bool not_worse_than_zero(double objective, double gamma_s, double b2) {
  const double bound = std::sqrt(objective) + gamma_s;
  return bound * bound * (1.0 + 4.0 * kUnitRoundoff) <= b2 * (1.0 + kNnlsKktTolerance);
}

MCPC_INLINE void require(bool ok, const char* field, long long value, const char* range) {
  if (!ok) {
    throw std::invalid_argument(std::string("NnlsParams.") + field +
                                " is invalid: " + std::to_string(value) + " (" + range + ")");
  }
}

}  // namespace detail
using namespace detail;

MCPC_INLINE const char* to_string(NnlsStatus status) noexcept {
  switch (status) {
    case NnlsStatus::kConverged:
      return "converged";
    case NnlsStatus::kInaccurate:
      return "inaccurate";
    case NnlsStatus::kIterationLimit:
      return "iteration limit";
    case NnlsStatus::kInvalidInput:
      return "invalid input";
    case NnlsStatus::kOutOfRange:
      return "out of the double range";
  }
  return "unknown";
}

MCPC_INLINE NnlsSolver::NnlsSolver(const NnlsParams& params) : params_(params) {
  require(params.max_rows >= 1 && params.max_rows <= kNnlsMaxRowsLimit, "max_rows", params.max_rows,
          "must be in [1, 256]");
  require(params.max_cols >= 1 && params.max_cols <= kNnlsMaxColsLimit, "max_cols", params.max_cols,
          "must be in [1, 8192]");
  require(params.max_iterations >= 0, "max_iterations", params.max_iterations, "must be >= 0");
  const int m = params.max_rows;
  const int n = params.max_cols;
  x_ = Eigen::VectorXd::Zero(n);
  z_ = Eigen::VectorXd::Zero(n);
  grad_ = Eigen::VectorXd::Zero(n);
  s_step_ = Eigen::VectorXd::Zero(n);
  best_x_ = Eigen::VectorXd::Zero(n);
  col_sq_ = Eigen::VectorXd::Zero(n);
  col_norm_ = Eigen::VectorXd::Zero(n);
  passive_.assign(static_cast<std::size_t>(n), 0);
  runs_.assign(4 * static_cast<std::size_t>(n), 0);
  rejected_.assign(static_cast<std::size_t>(n), 0);
  order_.assign(static_cast<std::size_t>(m), 0);
  q_ = Eigen::MatrixXd::Zero(m, m);
  r_ = Eigen::MatrixXd::Zero(m, m);
  qtb_ = Eigen::VectorXd::Zero(m);
  resid_ = Eigen::VectorXd::Zero(m);
  m_ = Eigen::MatrixXd::Zero(m, m);
  l_ = Eigen::MatrixXd::Zero(m, m);
  y_ = Eigen::VectorXd::Zero(m);
  y_full_ = Eigen::VectorXd::Zero(m);
  dir_ = Eigen::VectorXd::Zero(m);
  tmp_ = Eigen::VectorXd::Zero(m);
  as_ = Eigen::MatrixXd::Zero(m, n);
  ac_ = Eigen::MatrixXd::Zero(m, n);
  bs_ = Eigen::VectorXd::Zero(m);
  cq_ = Eigen::MatrixXd::Zero(n + m, m);
  hbeta_ = Eigen::VectorXd::Zero(m);
  wv_ = Eigen::VectorXd::Zero(n + m);
  rperm_.assign(static_cast<std::size_t>(n + m), 0);
  cperm_.assign(static_cast<std::size_t>(m), 0);
  plist_.assign(static_cast<std::size_t>(n), 0);
  simd_ = params.simd && cpu_has_avx2_fma();
}

MCPC_INLINE void NnlsSolver::set_warm_start(const Eigen::Ref<const Eigen::VectorXd>& x) noexcept {
  const int n = static_cast<int>(std::min<Eigen::Index>(x.size(), params_.max_cols));
  for (int j = 0; j < n; ++j)
    passive_[static_cast<std::size_t>(j)] = x(j) > 0.0 ? 1 : 0;
  warm_cols_ = n;
}

MCPC_INLINE int NnlsSolver::max_iterations(int cols) const noexcept {
  return params_.max_iterations > 0 ? params_.max_iterations : 3 * cols + 20;
}

MCPC_INLINE NnlsResult NnlsSolver::solve(const MatRef& a, const VecRef& b, double eps,
                                         bool warm_start) noexcept {
  NnlsResult result;
  const Eigen::Index m = a.rows();
  const Eigen::Index n = a.cols();
  if (m < 1 || m > params_.max_rows || n > params_.max_cols || b.size() != m) {
    rows_ = 0;
    cols_ = 0;
    warm_cols_ = -1;
    return result;  // kInvalidInput
  }
  rows_ = static_cast<int>(m);
  cols_ = static_cast<int>(n);
  cert_kkt_ = -1.0;
  // One pass over A: finiteness (x * 0 is NaN exactly for non-finite x; branch-free, unlike
  // Eigen's allFinite, which dominated the warm solve) and the squared column norms.
  double a_max2 = 0.0;
  double a_min2 = 0.0;  // smallest squared column norm (the scan for tiny columns below)
  bool finite = m == 6 ? column_pass<6>(a.data(), a.outerStride(), 6, static_cast<int>(n),
                                        col_sq_.data(), a_max2, a_min2, simd_)
                       : column_pass<0>(a.data(), a.outerStride(), static_cast<int>(m),
                                        static_cast<int>(n), col_sq_.data(), a_max2, a_min2, false);
  double b2 = 0.0;
  for (Eigen::Index i = 0; i < m; ++i) {
    finite &= std::isfinite(b(i));
    b2 += b(i) * b(i);
  }
  if (!std::isfinite(eps) || eps < 0.0 || !finite) {
    x_.head(n).setZero();
    warm_cols_ = -1;
    return result;
  }
  const bool warm = warm_start && warm_cols_ == cols_;
  if (!warm) {
    for (Eigen::Index j = 0; j < n; ++j)
      passive_[static_cast<std::size_t>(j)] = 0;
  }
  result.warm_started = warm;

  // Working data: the caller's, or copies scaled by 2^-ea (A) and 2^-eb (b) when a squared norm
  // is outside the window. The problem in working units has eps_w = eps 2^(-2 ea) and solution
  // x_w = x 2^(ea - eb); f = f_w 2^(2 eb); the scaled KKT error is the same (scale-invariant).
  int ea = 0;
  int eb = 0;
  const bool scale =
      !(a_max2 >= kWindowLow && a_max2 <= kWindowHigh) || !(b2 >= kWindowLow && b2 <= kWindowHigh);
  if (scale) {
    double amax = 0.0;
    double bmax = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) {
      for (Eigen::Index i = 0; i < m; ++i)
        amax = std::max(amax, std::abs(a(i, j)));
    }
    for (Eigen::Index i = 0; i < m; ++i)
      bmax = std::max(bmax, std::abs(b(i)));
    if (bmax == 0.0 || amax == 0.0 || n == 0) {
      // b = 0: x = 0 is a minimizer (the minimizer if eps > 0), f = 0. A = 0 (or no column):
      // x = 0 is a minimizer, f = |b|^2, G = 0.
      int e = 0;
      if (bmax > 0.0) e = std::ilogb(bmax) + 1;
      double w2 = 0.0;
      for (Eigen::Index i = 0; i < m; ++i) {
        const double v = std::ldexp(b(i), -e);
        w2 += v * v;
      }
      result.objective = std::ldexp(w2, 2 * e);
      // x = 0 is exact, but its objective |b|^2 may be beyond DBL_MAX (|b| > 1.3e154).
      result.status =
          std::isfinite(result.objective) ? NnlsStatus::kConverged : NnlsStatus::kOutOfRange;
      x_.head(n).setZero();
      for (Eigen::Index j = 0; j < n; ++j)
        passive_[static_cast<std::size_t>(j)] = 0;
      warm_cols_ = cols_;
      return result;
    }
    ea = std::ilogb(amax) + 1;  // max |a_ij| 2^-ea in [1/2, 1)
    eb = std::ilogb(bmax) + 1;
    a_max2 = 0.0;
    a_min2 = std::numeric_limits<double>::infinity();
    for (Eigen::Index j = 0; j < n; ++j) {
      double sq = 0.0;
      for (Eigen::Index i = 0; i < m; ++i) {
        const double v = std::ldexp(a(i, j), -ea);
        as_(i, j) = v;
        sq += v * v;
      }
      col_sq_(j) = sq;
      a_max2 = std::max(a_max2, sq);
      a_min2 = std::min(a_min2, sq);
    }
    b2 = 0.0;
    for (Eigen::Index i = 0; i < m; ++i) {
      bs_(i) = std::ldexp(b(i), -eb);
      b2 += bs_(i) * bs_(i);
    }
  }
  if (n == 0) {
    result.status = NnlsStatus::kConverged;
    result.objective = b2;
    warm_cols_ = cols_;
    return result;
  }
  const MatRef aw = scale ? MatRef(as_.topLeftCorner(m, n)) : a;
  const VecRef bw = scale ? VecRef(bs_.head(m)) : b;
  const double eps_w = scale ? std::ldexp(eps, -2 * ea) : eps;  // may be 0 or inf
  a_max2_ = a_max2;
  b2_ = b2;

  auto finish = [&](NnlsStatus status, double objective_w, double kkt) {
    return this->finish(result, status, objective_w, kkt, eb);
  };

  if (eps_w >= kDominantRelativeEps * a_max2) {
    x_.head(n).setZero();
    // Regularization dominates: x = max(0, A^T b) / eps to a relative 2^-60, computed through the
    // exponents (x_w may underflow in working units while x itself is representable).
    int ee = 0;
    const double em = std::frexp(eps, &ee);  // eps = em 2^ee
    double t = 0.0;
    bool overflow = false;
    bool underflow = false;
    for (Eigen::Index j = 0; j < n; ++j) {
      const double c = aw.col(j).dot(bw);
      if (c > 0.0) {
        x_(j) = std::ldexp(c / em, eb + ea - ee);
        overflow |= !std::isfinite(x_(j));
        underflow |= x_(j) < std::numeric_limits<double>::min();
        t += c * c / em;
      }
    }
    // f = |b|^2 - |max(0, A^T b)|^2 / eps + |A x|^2, the last term below 2^-60 of the second.
    const double drop = std::ldexp(t, 2 * ea - ee);
    if (overflow) {  // x is not representable
      x_.head(n).setZero();
      return finish(NnlsStatus::kOutOfRange, b2, std::numeric_limits<double>::infinity());
    }
    if (underflow) {
      // An entry below the normal range (0 at worst) has lost the relative precision the bound
      // below assumes: its violation is up to |a_j| / sqrt(eps) <= 2^-30, above the tolerance
      // (fuzz_nnls: x_j = 2.6e-467 rounded to 0). Certify what is returned, in the caller's
      // units (see Range in nnls.hpp); without a representable minimizer that is kInaccurate.
      const Check cc = check_caller(a, b, eps, eb);
      return finish(cc.ok ? NnlsStatus::kConverged : NnlsStatus::kInaccurate, cc.objective, cc.kkt);
    }
    // KKT error <= cols max_j |a_j|^2 / eps + rounding (file comment).
    const double bound = std::ldexp(static_cast<double>(n) * a_max2 / em, 2 * ea - ee);
    return finish(NnlsStatus::kConverged, b2 - drop, bound + 4.0 * kUnitRoundoff);
  }

  // Columns the working units cannot resolve (see kTinyColumnSq): a zero column is exactly
  // handled (G_j = 0 with eps = 0, x_j = 0), a non-zero one sends the final check to the caller's
  // units. Rare (a comparison per column); the caller's column, since scaling may have zeroed it.
  bool recheck = false;
  for (Eigen::Index j = 0; j < n && !recheck && a_min2 + eps_w < kTinyColumnSq; ++j) {
    if (col_sq_(j) + eps_w < kTinyColumnSq) {
      for (Eigen::Index i = 0; i < m; ++i)
        recheck |= a(i, j) != 0.0;
    }
  }

  const int cap = max_iterations(static_cast<int>(n));
  NnlsResult stage;
  bool need_fallback = false;
  if (eps_w == 0.0 || eps_w < kMinRelativeEps * a_max2) {
    stage = solve_lawson_hanson(aw, bw, warm, cap);
    need_fallback = eps_w > 0.0;
    if (need_fallback) {
      // Keep the eps = 0 solution only if eps x is negligible at the scale of b (where the KKT
      // check relative to s could not see the difference) on its support.
      need_fallback = false;
      const double bn = std::sqrt(b2);
      for (Eigen::Index j = 0; j < n; ++j) {
        if (x_(j) > 0.0 &&
            eps_w * x_(j) > 0.25 * kNnlsKktTolerance * std::sqrt(col_sq_(j) + eps_w) * bn) {
          need_fallback = true;
          break;
        }
      }
    }
  } else {
    stage = solve_regularized(aw, bw, eps_w, warm, cap);
  }
  return conclude(a, b, eps, aw, bw, eps_w, ea, eb, scale, recheck, need_fallback, cap, stage,
                  result);
}

MCPC_INLINE NnlsResult NnlsSolver::finish(NnlsResult result, NnlsStatus status, double objective_w,
                                          double kkt, int eb) noexcept {
  const int n = cols_;
  result.objective = std::ldexp(objective_w, 2 * eb);
  // Whatever the stage certified in working units, an objective the caller cannot represent
  // is reported as such (never kConverged with f = inf).
  result.status = std::isfinite(result.objective) ? status : NnlsStatus::kOutOfRange;
  result.kkt_error = kkt;
#if MCPC_AVX2
  result.passive = simd_ ? positive_flags_avx2(x_.data(), n, passive_.data())
                         : positive_flags(x_.data(), n, passive_.data());
#else
  result.passive = positive_flags(x_.data(), n, passive_.data());
#endif
  warm_cols_ = cols_;
  return result;
}

MCPC_INLINE NnlsResult NnlsSolver::conclude(const MatRef& a, const VecRef& b, double eps,
                                            const MatRef& aw, const VecRef& bw, double eps_w,
                                            int ea, int eb, bool scale, bool recheck,
                                            bool need_fallback, int cap, const NnlsResult& stage,
                                            NnlsResult result) noexcept {
  const Eigen::Index n = cols_;
  auto finish = [&](NnlsStatus status, double objective_w, double kkt) {
    return this->finish(result, status, objective_w, kkt, eb);
  };
  int iterations = stage.iterations;
  bool capped = stage.status == NnlsStatus::kIterationLimit;
  Check c;
  if (stage.status == NnlsStatus::kConverged && cert_kkt_ >= 0.0 && !need_fallback) {
    // The Newton method's certificate (an upper bound of the KKT error, see there).
    c.kkt = cert_kkt_;
    c.objective = cert_objective_;
    c.ok = std::isfinite(c.objective) && c.kkt <= kAcceptTol &&
           not_worse_than_zero(c.objective, cert_rounding_, b2_);
  }
  if (!c.ok) c = check(aw, bw, eps_w);
  if ((!c.ok || need_fallback) && eps_w > 0.0) {
    // Stable fallback from the support found so far; the better of the two points is returned if
    // neither can be certified.
    best_x_.head(n) = x_.head(n);
    const Check first = c;
    const bool first_valid = !need_fallback && first.ok;
    // The support of an eps = 0 solution is no guide (its x is what eps penalizes): start cold.
    if (need_fallback) x_.head(n).setZero();
    const NnlsResult st = solve_stacked(aw, bw, eps_w, cap);
    iterations += st.iterations;
    capped = st.status == NnlsStatus::kIterationLimit;
    c = check(aw, bw, eps_w);
    result.fallback = true;
    if (!c.ok && (first_valid || first.objective < c.objective)) {
      x_.head(n) = best_x_.head(n);
      c = first;
    }
  }
  result.iterations = iterations;
  if (scale) {
    bool overflow = false;
    bool underflow = false;
    for (Eigen::Index j = 0; j < n; ++j) {
      const double v = std::ldexp(x_(j), eb - ea);
      overflow |= !std::isfinite(v);
      underflow |= x_(j) > 0.0 && v < std::numeric_limits<double>::min();
      x_(j) = v;
    }
    if (overflow) {  // the minimizer is not representable in double
      x_.head(n).setZero();
      return finish(NnlsStatus::kOutOfRange, b2_, std::numeric_limits<double>::infinity());
    }
    // Entries rounded to subnormals or 0: certify what is returned, not what was computed.
    recheck |= underflow;
  }
  if (recheck) c = check_caller(a, b, eps, eb);
  const NnlsStatus status = c.ok     ? NnlsStatus::kConverged
                            : capped ? NnlsStatus::kIterationLimit
                                     : NnlsStatus::kInaccurate;
  return finish(status, c.objective, c.kkt);
}

MCPC_INLINE void NnlsSolver::columns_from_rows(const double* rows, Eigen::Index ldr, int m,
                                               int n) noexcept {
  for (int i = 0; i < m; ++i) {
    const double* row = rows + i * ldr;
    for (int j = 0; j < n; ++j)
      ac_(i, j) = row[j];
  }
  ac_ready_ = true;
}

MCPC_INLINE NnlsResult NnlsSolver::solve_transposed(const MatRef& at, const VecRef& b, double eps,
                                                    bool warm_start) noexcept {
  const Eigen::Index m = at.cols();
  const Eigen::Index n = at.rows();
  if (m < 1 || m > params_.max_rows || n > params_.max_cols || b.size() != m) {
    rows_ = 0;
    cols_ = 0;
    warm_cols_ = -1;
    return NnlsResult{};  // kInvalidInput, as solve()
  }
  const int mi = static_cast<int>(m);
  const int ni = static_cast<int>(n);
  auto by_columns = [&]() {
    columns_from_rows(at.data(), at.outerStride(), mi, ni);
    return solve(ac_.topLeftCorner(m, n), b, eps, warm_start);
  };
  if (m != 6 || n == 0) return by_columns();
  // The column norms from the rows. The Newton method on the rows takes the problems that
  // solve() would give it directly: finite, inside the working window (no scaling), eps in its
  // range and no column too small for the working-unit check. Everything else is rare and takes
  // the columns (which repeats this pass).
  double a_max2 = 0.0;
  double a_min2 = 0.0;
#if MCPC_AVX2
  const bool norms_ok =
      simd_ ? row_norms6_avx2(at.data(), at.outerStride(), ni, col_sq_.data(), a_max2, a_min2)
            : row_norms6(at.data(), at.outerStride(), ni, col_sq_.data(), a_max2, a_min2);
#else
  const bool norms_ok = row_norms6(at.data(), at.outerStride(), ni, col_sq_.data(), a_max2, a_min2);
#endif
  double b2 = 0.0;
  bool finite = true;
  for (int i = 0; i < 6; ++i) {
    finite &= std::isfinite(b(i));
    b2 += b(i) * b(i);
  }
  // (The last condition is implied by the others, eps >= 1e-10 a_max2 >= 1e-10 2^-200; kept so
  // that the row path never depends on that arithmetic.)
  const bool newton = norms_ok && finite && std::isfinite(eps) && eps > 0.0 &&
                      a_max2 >= kWindowLow && a_max2 <= kWindowHigh && b2 >= kWindowLow &&
                      b2 <= kWindowHigh && eps < kDominantRelativeEps * a_max2 &&
                      !(eps < kMinRelativeEps * a_max2) && !(a_min2 + eps < kTinyColumnSq);
  if (!newton) return by_columns();

  rows_ = 6;
  cols_ = ni;
  cert_kkt_ = -1.0;
  ac_ready_ = false;
  const bool warm = warm_start && warm_cols_ == cols_;
  if (!warm) {
    for (int j = 0; j < ni; ++j)
      passive_[static_cast<std::size_t>(j)] = 0;
  }
  NnlsResult result;
  result.warm_started = warm;
  a_max2_ = a_max2;
  b2_ = b2;
  const int cap = max_iterations(ni);
  const MatRef ac = ac_.topLeftCorner(6, n);  // filled from the rows where needed
  const NnlsResult stage =
      solve_regularized_impl<6>(ac, b, eps, warm, cap, at.data(), at.outerStride());
  if (stage.status == NnlsStatus::kConverged && cert_kkt_ >= 0.0 &&
      std::isfinite(cert_objective_) && cert_kkt_ <= kAcceptTol &&
      not_worse_than_zero(cert_objective_, cert_rounding_, b2_)) {
    result.iterations = stage.iterations;
    result.by_rows = true;
    return finish(result, NnlsStatus::kConverged, cert_objective_, cert_kkt_, 0);
  }
  // Not certified by the Newton method: the exact check and the fallback, on the columns.
  if (!ac_ready_) columns_from_rows(at.data(), at.outerStride(), 6, ni);
  return conclude(ac, b, eps, ac, b, eps, 0, 0, false, false, false, cap, stage, result);
}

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

// ---- Stable fallback: Lawson-Hanson on [A; sqrt(eps) I] ---------------------------------------

// Minimum-norm solution of [A_P, sqrt(eps) I] [x_P; t] = b (so x_P minimizes
// |A_P x - b|^2 + eps |x|^2): Householder QR with column pivoting of C = [A_P^T; sqrt(eps) I]
// (K = k + rows rows, rows columns) after sorting its rows by decreasing norm, then
// R^T u = Pi_c^T b and [x_P; t] = Pi_r^T Q [u; 0].
MCPC_INLINE void NnlsSolver::stacked_solve(const MatRef& a, const VecRef& b, double eps,
                                           int k) noexcept {
  const int m = rows_;
  const int rows = k + m;
  int* const perm = rperm_.data();
  int* const cp = cperm_.data();
  for (int i = 0; i < rows; ++i)
    perm[i] = i;
  const double* const cs = col_sq_.data();
  const int* const pl = plist_.data();
  auto key = [&](int i) { return i < k ? cs[pl[i]] : eps; };
  std::sort(perm, perm + rows, [&](int p, int q) { return key(p) > key(q); });
  double* const C = cq_.data();
  const Eigen::Index ldc = cq_.rows();
  const double se = std::sqrt(eps);
  for (int pos = 0; pos < rows; ++pos) {
    const int i = perm[pos];
    if (i < k) {
      const double* col = a.data() + pl[i] * a.outerStride();
      for (int c = 0; c < m; ++c)
        C[c * ldc + pos] = col[c];
    } else {
      for (int c = 0; c < m; ++c)
        C[c * ldc + pos] = c == i - k ? se : 0.0;
    }
  }
  for (int c = 0; c < m; ++c)
    cp[c] = c;
  for (int c = 0; c < m; ++c) {
    int p = c;
    double best = -1.0;
    for (int cc = c; cc < m; ++cc) {
      const double* v = C + cc * ldc;
      double s2 = 0.0;
      for (int r = c; r < rows; ++r)
        s2 += v[r] * v[r];
      if (s2 > best) {
        best = s2;
        p = cc;
      }
    }
    if (p != c) {
      for (int r = 0; r < rows; ++r)
        std::swap(C[c * ldc + r], C[p * ldc + r]);
      std::swap(cp[c], cp[p]);
    }
    double* const v = C + c * ldc;
    const double alpha = v[c];
    double tail2 = 0.0;
    for (int r = c + 1; r < rows; ++r)
      tail2 += v[r] * v[r];
    if (tail2 == 0.0) {
      hbeta_(c) = 0.0;
      continue;
    }
    const double norm = std::sqrt(alpha * alpha + tail2);
    const double beta = alpha >= 0.0 ? -norm : norm;
    const double tau = (beta - alpha) / beta;
    const double inv = 1.0 / (alpha - beta);
    for (int r = c + 1; r < rows; ++r)
      v[r] *= inv;
    v[c] = beta;
    hbeta_(c) = tau;
    for (int cc = c + 1; cc < m; ++cc) {
      double* w = C + cc * ldc;
      double dot = w[c];
      for (int r = c + 1; r < rows; ++r)
        dot += v[r] * w[r];
      dot *= tau;
      w[c] -= dot;
      for (int r = c + 1; r < rows; ++r)
        w[r] -= dot * v[r];
    }
  }
  double* const w = wv_.data();
  for (int i = 0; i < m; ++i) {  // R^T u = Pi_c^T b (R upper triangular in the first m rows)
    double sum = b(cp[i]);
    for (int l = 0; l < i; ++l)
      sum -= C[i * ldc + l] * w[l];
    const double rii = C[i * ldc + i];
    w[i] = rii != 0.0 ? sum / rii : 0.0;
  }
  for (int r = m; r < rows; ++r)
    w[r] = 0.0;
  for (int c = m - 1; c >= 0; --c) {  // w = Q [u; 0] = H_0 ... H_(m-1) [u; 0]
    const double tau = hbeta_(c);
    if (tau == 0.0) continue;
    const double* v = C + c * ldc;
    double dot = w[c];
    for (int r = c + 1; r < rows; ++r)
      dot += v[r] * w[r];
    dot *= tau;
    w[c] -= dot;
    for (int r = c + 1; r < rows; ++r)
      w[r] -= dot * v[r];
  }
  for (int pos = 0; pos < rows; ++pos) {
    const int i = perm[pos];
    if (i < k) z_(i) = w[pos];
  }
}

MCPC_INLINE NnlsResult NnlsSolver::solve_stacked(const MatRef& a, const VecRef& b, double eps,
                                                 int cap) noexcept {
  NnlsResult result;
  result.status = NnlsStatus::kIterationLimit;
  const int m = rows_;
  const int n = cols_;
  unsigned char* const passive = passive_.data();
  unsigned char* const rejected = rejected_.data();
  int* const pl = plist_.data();
  for (int j = 0; j < n; ++j) {
    col_norm_(j) = std::sqrt(col_sq_(j) + eps);
    rejected[j] = 0;
  }
  // Start from the support of the current x, made feasible: the least-squares solution on it,
  // dropping non-positive coefficients until none is left (a valid Lawson-Hanson iterate).
  int k = 0;
  for (int j = 0; j < n; ++j) {
    passive[j] = 0;
    if (x_(j) > 0.0) pl[k++] = j;
  }
  for (int guard = 0; guard <= n && k > 0; ++guard) {
    stacked_solve(a, b, eps, k);
    int kept = 0;
    for (int i = 0; i < k; ++i) {
      if (z_(i) > 0.0) {
        pl[kept] = pl[i];
        z_(kept) = z_(i);
        ++kept;
      }
    }
    if (kept == k) break;
    k = kept;
  }
  x_.head(n).setZero();
  for (int i = 0; i < k; ++i) {
    x_(pl[i]) = z_(i);
    passive[pl[i]] = 1;
  }
  // Lawson-Hanson inner loop: from a feasible x (positive on P except the entering column at 0),
  // move towards the least-squares solution on P, dropping the coefficients that reach zero. The
  // entering column is rejected (until P changes) if rounding gives it a non-positive coefficient.
  auto inner = [&](int entering, bool clear_rejected) {
    for (int guard = 0; guard <= k + 1 && k > 0; ++guard) {
      stacked_solve(a, b, eps, k);
      if (guard == 0 && !(z_(k - 1) > 0.0)) {
        passive[entering] = 0;
        rejected[entering] = 1;
        --k;
        return;
      }
      double alpha = 2.0;
      int blocking = -1;
      for (int i = 0; i < k; ++i) {
        if (!(z_(i) > 0.0)) {
          const double xi = x_(pl[i]);
          const double t = xi / (xi - z_(i));
          if (t < alpha) {
            alpha = t;
            blocking = i;
          }
        }
      }
      if (clear_rejected) {
        for (int j = 0; j < n; ++j)
          rejected[j] = 0;
      }
      if (blocking < 0) {
        for (int i = 0; i < k; ++i)
          x_(pl[i]) = z_(i);
        return;
      }
      int kept = 0;
      for (int i = 0; i < k; ++i) {
        const int j = pl[i];
        x_(j) += alpha * (z_(i) - x_(j));
        if (i == blocking || !(x_(j) > 0.0)) {
          x_(j) = 0.0;
          passive[j] = 0;
        } else {
          pl[kept++] = j;
        }
      }
      k = kept;
    }
  };
  const double b_norm = b.norm();
  auto r = resid_.head(m);
  int* const saved = runs_.data();  // scratch: the support before a trial step
  auto saved_x = s_step_.head(n);
  auto objective = [&]() {
    r = b;
    double x2 = 0.0;
    for (int i = 0; i < k; ++i) {
      r -= a.col(pl[i]) * x_(pl[i]);
      x2 += x_(pl[i]) * x_(pl[i]);
    }
    return r.squaredNorm() + eps * x2;
  };
  int iter = 0;
  while (true) {
    const double f = objective();
    double s = b_norm;
    for (int i = 0; i < k; ++i)
      s += col_norm_(pl[i]) * x_(pl[i]);
    auto g = grad_.head(n);
    g.noalias() = a.transpose() * r;  // -G_j where x_j = 0
    // Entry: the largest scaled gradient above kGradTol |b|. When none is left, columns whose
    // gradient is within the rounding floor ~u n_j s of entering may still belong to the optimal
    // support (huge cancelling x make s >> |b|): each is tried once, largest first, and kept only
    // if f decreases (a trial step).
    const double floor = 4.0 * (m + k + 2) * kUnitRoundoff * s;
    int best = -1;
    bool trial = false;
    double best_ratio = kGradTol * b_norm;
    for (int pass = 0; pass < 2 && best < 0; ++pass) {
      if (pass == 1) {
        trial = true;
        best_ratio = -floor;
      }
      for (int j = 0; j < n; ++j) {
        if (passive[j] || rejected[j]) continue;
        if (g(j) > best_ratio * col_norm_(j)) {
          best_ratio = g(j) / col_norm_(j);
          best = j;
        }
      }
    }
    if (best < 0) {
      result.status = NnlsStatus::kConverged;  // the caller's check decides
      break;
    }
    if (iter >= cap || k >= n) break;
    ++iter;
    const int k0 = k;
    if (trial) {
      for (int i = 0; i < k; ++i)
        saved[i] = pl[i];
      saved_x = x_.head(n);
    }
    pl[k++] = best;
    passive[best] = 1;
    inner(best, !trial);
    if (!trial) continue;
    if (!rejected[best] && objective() < f) {
      for (int j = 0; j < n; ++j)
        rejected[j] = 0;
      continue;
    }
    for (int i = 0; i < k; ++i)
      passive[pl[i]] = 0;
    k = k0;
    for (int i = 0; i < k; ++i) {
      pl[i] = saved[i];
      passive[pl[i]] = 1;
    }
    x_.head(n) = saved_x;
    rejected[best] = 1;
  }
  result.iterations = iter;
  return result;
}

// ---- Lawson-Hanson ---------------------------------------------------------------------------

MCPC_INLINE bool NnlsSolver::qr_append(const MatRef& a, int col) noexcept {
  const int m = rows_;
  const int k = k_;
  const double norm0 = col_norm_(col);
  if (k >= m || !(norm0 > 0.0)) return false;
  auto v = tmp_.head(m);
  v = a.col(col);
  auto rc = r_.col(k).head(k);
  rc.setZero();
  // Classical Gram-Schmidt, twice ("twice is enough"), keeps Q orthonormal to rounding.
  for (int pass = 0; pass < 2 && k > 0; ++pass) {
    auto c = qtb_.head(k);
    c.noalias() = q_.topLeftCorner(m, k).transpose() * v;
    v.noalias() -= q_.topLeftCorner(m, k) * c;
    rc += c;
  }
  const double rho = v.norm();
  if (!(rho > kDependenceTol * norm0)) return false;
  q_.col(k).head(m) = v / rho;
  r_(k, k) = rho;
  order_[k] = col;
  ++k_;
  return true;
}

MCPC_INLINE void NnlsSolver::qr_remove(int position) noexcept {
  const int m = rows_;
  const int k = k_;
  for (int c = position; c < k - 1; ++c) {
    order_[c] = order_[c + 1];
    r_.col(c).head(c + 2) = r_.col(c + 1).head(c + 2);
  }
  // R is now upper Hessenberg from `position`; Givens rotations restore the triangle.
  for (int c = position; c < k - 1; ++c) {
    const double p = r_(c, c);
    const double q = r_(c + 1, c);
    const double h = std::hypot(p, q);
    if (h == 0.0) continue;
    const double cs = p / h;
    const double sn = q / h;
    for (int cc = c; cc < k - 1; ++cc) {
      const double t1 = r_(c, cc);
      const double t2 = r_(c + 1, cc);
      r_(c, cc) = cs * t1 + sn * t2;
      r_(c + 1, cc) = -sn * t1 + cs * t2;
    }
    r_(c + 1, c) = 0.0;
    for (int i = 0; i < m; ++i) {
      const double q1 = q_(i, c);
      const double q2 = q_(i, c + 1);
      q_(i, c) = cs * q1 + sn * q2;
      q_(i, c + 1) = -sn * q1 + cs * q2;
    }
  }
  --k_;
}

MCPC_INLINE void NnlsSolver::qr_solve(const VecRef& b) noexcept {
  const int m = rows_;
  const int k = k_;
  auto c = qtb_.head(k);
  c.noalias() = q_.topLeftCorner(m, k).transpose() * b;
  for (int i = k - 1; i >= 0; --i) {
    double sum = c(i);
    for (int jj = i + 1; jj < k; ++jj)
      sum -= r_(i, jj) * z_(jj);
    z_(i) = sum / r_(i, i);
  }
}

MCPC_INLINE NnlsResult NnlsSolver::solve_lawson_hanson(const MatRef& a, const VecRef& b, bool warm,
                                                       int cap) noexcept {
  NnlsResult result;
  const int m = rows_;
  const int n = cols_;
  x_.head(n).setZero();
  for (int jj = 0; jj < n; ++jj)
    rejected_[static_cast<std::size_t>(jj)] = 0;
  for (int j = 0; j < n; ++j)
    col_norm_(j) = std::sqrt(col_sq_(j));
  k_ = 0;
  const double b_norm = b.norm();
  if (b_norm == 0.0) {
    result.status = NnlsStatus::kConverged;
    return result;
  }

  if (warm) {
    // Rebuild the QR of the previous support and drop columns until the LS solution on it is
    // positive: any feasible start with x_P = LS solution is a valid Lawson-Hanson iterate.
    for (int j = 0; j < n; ++j) {
      if (passive_[j]) passive_[j] = qr_append(a, j) ? 1 : 0;
    }
    for (int guard = 0; guard <= m && k_ > 0; ++guard) {
      qr_solve(b);
      bool dropped = false;
      for (int i = k_ - 1; i >= 0; --i) {
        if (!(z_(i) > 0.0)) {
          passive_[order_[i]] = 0;
          qr_remove(i);
          dropped = true;
        }
      }
      if (!dropped) break;
    }
    if (k_ > 0) qr_solve(b);
    for (int i = 0; i < k_; ++i)
      x_(order_[i]) = std::max(z_(i), 0.0);
  }

  auto resid = resid_.head(m);
  auto update_residual = [&]() {
    resid = b;
    for (int i = 0; i < k_; ++i)
      resid -= a.col(order_[i]) * x_(order_[i]);
  };
  update_residual();

  int iter = 0;
  result.status = NnlsStatus::kIterationLimit;
  while (true) {
    auto g = grad_.head(n);
    g.noalias() = a.transpose() * resid;
    // Candidate: the largest gradient among admissible columns; dependent ones are skipped.
    int entered = -1;
    while (true) {
      int best = -1;
      double best_g = 0.0;
      for (int j = 0; j < n; ++j) {
        if (passive_[j] || rejected_[j]) continue;
        if (g(j) > kGradTol * col_norm_(j) * b_norm && g(j) > best_g) {
          best_g = g(j);
          best = j;
        }
      }
      if (best < 0) break;
      if (qr_append(a, best)) {
        entered = best;
        break;
      }
      rejected_[best] = 1;
    }
    if (entered < 0) {
      result.status = NnlsStatus::kConverged;
      break;
    }
    if (iter >= cap) {
      qr_remove(k_ - 1);  // undo the tentative append; x stays the best (monotone) iterate
      break;
    }
    ++iter;
    passive_[entered] = 1;

    // Inner loop: move toward the unconstrained LS solution on P, dropping columns that hit 0.
    bool first = true;
    for (int guard = 0; guard <= m + 1; ++guard) {
      qr_solve(b);
      if (first && !(z_(k_ - 1) > 0.0)) {
        // Rounding made the entering column useless: reject it until P changes.
        passive_[entered] = 0;
        rejected_[entered] = 1;
        qr_remove(k_ - 1);
        break;
      }
      first = false;
      double alpha = 2.0;
      int blocking = -1;
      for (int i = 0; i < k_; ++i) {
        if (!(z_(i) > 0.0)) {
          const double xi = x_(order_[i]);
          const double t = xi / (xi - z_(i));
          if (t < alpha) {
            alpha = t;
            blocking = i;
          }
        }
      }
      if (blocking < 0) {
        for (int i = 0; i < k_; ++i)
          x_(order_[i]) = z_(i);
        for (int jj = 0; jj < n; ++jj)
          rejected_[static_cast<std::size_t>(jj)] = 0;
        break;
      }
      for (int i = 0; i < k_; ++i) {
        const int j = order_[i];
        x_(j) += alpha * (z_(i) - x_(j));
      }
      // Remove the blocking column and every other one that reached zero (to rounding).
      for (int i = k_ - 1; i >= 0; --i) {
        const int j = order_[i];
        if (i == blocking || x_(j) <= 0.0) {
          x_(j) = 0.0;
          passive_[j] = 0;
          qr_remove(i);
        }
      }
      for (int jj = 0; jj < n; ++jj)
        rejected_[static_cast<std::size_t>(jj)] = 0;
      if (k_ == 0) break;
    }
    update_residual();
  }
  result.iterations = iter;
  result.objective = resid.squaredNorm();
  return result;
}

// ---- Regularized: semismooth Newton on the rows-dimensional dual (Woodbury) -----------------
//
// Templated on the row count so the 6-row case (a plain wrench) runs fully unrolled kernels;
// N = 0 handles any other row count (wrench plus penalty rows).

template <int N>
NnlsResult NnlsSolver::solve_regularized_impl(const MatRef& a, const VecRef& b, double eps,
                                              bool warm, int cap, const double* rows,
                                              Eigen::Index ldr) noexcept {
  NnlsResult result;
  // A by rows (solve_transposed): the kernels over rows; `a` (ac_) is filled from them only for
  // the refinement.
  const double* const R = N == 6 ? rows : nullptr;
  cert_kkt_ = -1.0;
  const int m = N > 0 ? N : rows_;
  const int n = cols_;
  const double* const A = a.data();
  const Eigen::Index lda = a.outerStride();
  const double* const B = b.data();
  double* const M = m_.data();
  double* const L = l_.data();
  const Eigen::Index ldm = m_.rows();
  double* const y = y_.data();
  double* const yf = y_full_.data();
  double* const d = dir_.data();
  double* const r = resid_.data();
  double* const s = grad_.data();
  double* const sf = s_step_.data();
  double* const st = z_.data();
  double* const x = x_.data();
  unsigned char* const P = passive_.data();

  auto col = [&](int j) { return A + j * lda; };
  // Without a compile-time row count (penalty rows), columns are sparse: a column of contact i
  // touches the 6 wrench rows and its own penalty rows only. Two dense row runs per column let the
  // Gram updates and A^T y skip the zeros, and an envelope (profile) Cholesky skips the zero blocks
  // of M, which
  // has no fill-in when the dense rows come last (the wrench layer orders them so).
  const bool sparse = N == 0 && m <= 64;
  int start[64] = {0};
  auto first = [&](int k) { return sparse ? start[k] : 0; };  // envelope start of row k
  // Each column's non-zeros lie in two row runs [r0, r1) and [r2, r3) (exact: rows outside are 0).
  int* const runs = runs_.data();
  if (sparse) {
    for (int j = 0; j < n; ++j) {
      const double* c = col(j);
      int i = 0;
      while (i < m && c[i] == 0.0)
        ++i;
      const int r0 = i;
      while (i < m && c[i] != 0.0)
        ++i;
      const int r1 = i;
      while (i < m && c[i] == 0.0)
        ++i;
      const int r2 = i;
      int r3 = m;
      while (r3 > r2 && c[r3 - 1] == 0.0)
        --r3;
      int* rj = runs + 4 * j;
      rj[0] = r0;
      rj[1] = r1;
      rj[2] = r2;
      rj[3] = r3;
    }
  }
  auto gram = [&](int j, double sign) {  // M += sign a_j a_j^T (lower triangle)
    double gathered[N == 6 ? 6 : 1];
    const double* c = col(j);
    if (N == 6 && R != nullptr) {
      for (int i = 0; i < 6; ++i)
        gathered[i] = R[i * ldr + j];
      c = gathered;
    }
    if (sparse) {
      const int* rj = runs + 4 * j;
      for (int k = rj[0]; k < rj[1]; ++k) {  // columns of run 1: rows of run 1 (>= k), run 2
        const double ck = sign * c[k];
        double* mk = M + k * ldm;
        for (int i = k; i < rj[1]; ++i)
          mk[i] += ck * c[i];
        for (int i = rj[2]; i < rj[3]; ++i)
          mk[i] += ck * c[i];
      }
      for (int k = rj[2]; k < rj[3]; ++k) {
        const double ck = sign * c[k];
        double* mk = M + k * ldm;
        for (int i = k; i < rj[3]; ++i)
          mk[i] += ck * c[i];
      }
      return;
    }
    for (int k = 0; k < m; ++k) {
      const double ck = sign * c[k];
      double* mk = M + k * ldm;
      for (int i = k; i < m; ++i)
        mk[i] += ck * c[i];
    }
  };
  auto rebuild_gram = [&]() {
    if constexpr (N == 6) {
      if (R != nullptr) {
#if MCPC_AVX2
        if (simd_) {
          gram6_rows_avx2(R, ldr, P, n, eps, M, ldm);
          return;
        }
#endif
        gram6_rows(R, ldr, P, n, eps, M, ldm);
        return;
      }
#if MCPC_AVX2
      if (simd_) {
        gram6_avx2(A, lda, P, n, eps, M, ldm);
        return;
      }
#endif
      gram6(A, lda, P, n, eps, M, ldm);
      return;
    }
    for (int k = 0; k < m; ++k) {
      for (int i = k; i < m; ++i)
        M[k * ldm + i] = i == k ? eps : 0.0;
    }
    for (int j = 0; j < n; ++j) {
      if (P[j]) gram(j, 1.0);
    }
  };
  // Reciprocals of D (below): the solves multiply (a division per row was on the critical path
  // of the triangular solves).
  double inv_diag[kNnlsMaxRowsLimit];
  // L D L^T = M (M >= eps I is positive definite): L unit lower triangular, stored below the
  // diagonal of l_, D on it. Without square roots: the pivots' chain of a square root and a
  // division each was a third of a warm solve's Newton step; a division is left.
  double tk[kNnlsMaxRowsLimit];  // D_p L_kp of the current row k
  auto factor = [&]() {
    if (sparse) {  // envelope: first non-zero of each row of M (fill-in stays inside)
      for (int k = 0; k < m; ++k) {
        int p = 0;
        while (p < k && M[p * ldm + k] == 0.0)
          ++p;
        start[k] = p;
      }
    }
    for (int k = 0; k < m; ++k) {
      const int sk = first(k);
      double dk = M[k * ldm + k];
      for (int p = sk; p < k; ++p) {
        tk[p] = L[p * ldm + p] * L[p * ldm + k];
        dk -= tk[p] * L[p * ldm + k];
      }
      const double floor = 1e-14 * M[k * ldm + k] + std::numeric_limits<double>::min();
      const double dd = std::max(dk, floor);
      L[k * ldm + k] = dd;
      const double inv = 1.0 / dd;
      inv_diag[k] = inv;
      for (int i = k + 1; i < m; ++i) {
        if (first(i) > k) {  // outside the envelope of row i
          L[k * ldm + i] = 0.0;
          continue;
        }
        double sum = M[k * ldm + i];
        for (int p = std::max(sk, first(i)); p < k; ++p)
          sum -= L[p * ldm + i] * tk[p];
        L[k * ldm + i] = sum * inv;
      }
    }
  };
  auto chol_solve = [&](double* w) {  // w = M^-1 w = L^-T D^-1 L^-1 w
    for (int i = 0; i < m; ++i) {
      double sum = w[i];
      for (int p = first(i); p < i; ++p)
        sum -= L[p * ldm + i] * w[p];
      w[i] = sum;
    }
    for (int i = 0; i < m; ++i)
      w[i] *= inv_diag[i];
    // Back substitution with the entries taken from the last row down, so that w[i + 1], the
    // value finished last, enters the sum last: one multiply-add per row on the critical path
    // instead of a chain of m - 1 - i.
    for (int i = m - 1; i >= 0; --i) {
      double sum = w[i];
      for (int p = m - 1; p > i; --p) {
        if (first(p) <= i) sum -= L[i * ldm + p] * w[p];
      }
      w[i] = sum;
    }
  };
  auto at_times = [&](const double* w, double* out) {  // out = A^T w
    if constexpr (N == 6) {
      if (R != nullptr) {
#if MCPC_AVX2
        if (simd_) {
          at_times6_rows_avx2(R, ldr, n, w, out);
          return;
        }
#endif
        at_times6_rows(R, ldr, n, w, out);
        return;
      }
#if MCPC_AVX2
      if (simd_) {
        at_times6_avx2(A, lda, n, w, out);
        return;
      }
#endif
      at_times6(A, lda, n, w, out);
      return;
    }
    if (sparse) {
      for (int j = 0; j < n; ++j) {
        const double* c = col(j);
        const int* rj = runs + 4 * j;
        double acc = 0.0;
        for (int i = rj[0]; i < rj[1]; ++i)
          acc += c[i] * w[i];
        for (int i = rj[2]; i < rj[3]; ++i)
          acc += c[i] * w[i];
        out[j] = acc;
      }
      return;
    }
    for (int j = 0; j < n; ++j) {
      const double* c = col(j);
      double acc = 0.0;
      for (int i = 0; i < m; ++i)
        acc += c[i] * w[i];
      out[j] = acc;
    }
  };
  auto dual = [&](const double* yy, const double* ss) {  // phi(y)
    double q = 0.0;
    for (int j = 0; j < n; ++j) {
      if (ss[j] > 0.0) q += ss[j] * ss[j];
    }
    double yy2 = 0.0, by = 0.0;
    for (int i = 0; i < m; ++i) {
      yy2 += yy[i] * yy[i];
      by += B[i] * yy[i];
    }
    return 0.5 * eps * yy2 + 0.5 * q - by;
  };
  auto primal = [&](const double* xx) {  // ||A x - b||^2 + eps ||x||^2 over x > 0
    for (int i = 0; i < m; ++i)
      r[i] = B[i];
    double x2 = 0.0;
    if (N == 6 && R != nullptr) {
      for (int j = 0; j < n; ++j) {
        if (!(xx[j] > 0.0)) continue;
        for (int i = 0; i < 6; ++i)
          r[i] -= R[i * ldr + j] * xx[j];
        x2 += xx[j] * xx[j];
      }
      double r2 = 0.0;
      for (int i = 0; i < 6; ++i)
        r2 += r[i] * r[i];
      return r2 + eps * x2;
    }
    for (int j = 0; j < n; ++j) {
      if (!(xx[j] > 0.0)) continue;
      const double* c = col(j);
      for (int i = 0; i < m; ++i)
        r[i] -= c[i] * xx[j];
      x2 += xx[j] * xx[j];
    }
    double r2 = 0.0;
    for (int i = 0; i < m; ++i)
      r2 += r[i] * r[i];
    return r2 + eps * x2;
  };

  // Starting passive set: the previous one (warm) or that of y ~ b (cold).
  if (!warm) {
    at_times(B, sf);
    for (int j = 0; j < n; ++j)
      P[j] = sf[j] > 0.0 ? 1 : 0;
  }
  rebuild_gram();

  bool have_y = false;
  double best_obj = std::numeric_limits<double>::infinity();
  result.status = NnlsStatus::kIterationLimit;
  int iter = 0;
  for (;; ++iter) {
    // Newton point of the current passive set: y_full = M_P^-1 b, s_full = A^T y_full.
    factor();
    for (int i = 0; i < m; ++i)
      yf[i] = B[i];
    chol_solve(yf);
    at_times(yf, sf);
    double y2 = 0.0;
    for (int i = 0; i < m; ++i)
      y2 += yf[i] * yf[i];
    const double tol2 = kSignTol * kSignTol * y2;
#if MCPC_AVX2
    const bool consistent = simd_ ? signs_consistent_avx2(sf, P, col_sq_.data(), tol2, n)
                                  : signs_consistent(sf, P, col_sq_.data(), tol2, n);
#else
    const bool consistent = signs_consistent(sf, P, col_sq_.data(), tol2, n);
#endif
    if (consistent) {
      int* const support = plist_.data();  // the support, compacted (for the certificate)
      double x_max = 0.0, x2 = 0.0;
      // By rows the support is not listed (the residual runs over all columns).
#if MCPC_AVX2
      const int k = R != nullptr ? (simd_ ? positive_part_avx2(sf, P, n, x, x_max, x2)
                                          : positive_part(sf, P, n, x, x_max, x2))
                    : simd_      ? compact_support_avx2(sf, P, n, x, support, x_max, x2)
                                 : compact_support(sf, P, n, x, support, x_max, x2);
#else
      const int k = R != nullptr ? positive_part(sf, P, n, x, x_max, x2)
                                 : compact_support(sf, P, n, x, support, x_max, x2);
#endif
      // x = A^T y carries an absolute error ~ 1e-16 |a| |y| (|y| = |residual| / eps, large
      // when eps is small and the residual is not, e.g. with penalty rows): refine when that
      // could exceed 1e-12 of the solution.
      if (y2 * a_max2_ > 1e8 * x_max * x_max) {
        // Iterative refinement converges linearly (rate ~ cond * 1e-16); a few steps at most.
        if (R != nullptr && !ac_ready_) columns_from_rows(R, ldr, 6, n);
        double last = std::numeric_limits<double>::infinity();
        for (int step = 0; step < 4; ++step) {
          const double ratio = refine_impl<N>(a, b, eps, last);
          if (!(ratio < last) || ratio <= 1e-15) break;
          last = ratio;
        }
        result.objective = primal(x);
      } else {
        // Certificate of the KKT conditions without A^T r (check() is the exact test). For any y,
        // a_j^T r = a_j^T (r - eps y) + eps a_j^T y, and x_j = fl(a_j^T y) on the support while
        // fl(a_j^T y) <= kSignTol |a_j| |y| off it (the sign test above), so every violation is
        // at most |a_j| (|r - eps y| + eps (gamma_m + kSignTol) |y|); with the rounding of r
        // (<= gamma_(n+1) s) and the Cauchy-Schwarz lower bound of s this bounds kkt.
        constexpr int kRows = N > 0 ? N : Eigen::Dynamic;
        constexpr int kMaxRows = N > 0 ? N : kNnlsMaxRowsLimit;
        using Col = Eigen::Map<const Eigen::Matrix<double, kRows, 1>>;
        // Two partial residuals and sums (independent chains), joined at the end.
        using RowVec = Eigen::Matrix<double, kRows, 1, 0, kMaxRows, 1>;
        RowVec rr = b.head(m);
        double xd2 = 0.0;
        const double* const cs = col_sq_.data();
        if constexpr (N == 6) {
          // By rows: over all columns, x being 0 off the support (an exact 0 adds no rounding,
          // so the bound gamma_(k+1) below holds for this order of the sums too).
#if MCPC_AVX2
          if (R != nullptr && simd_) {
            residual6_rows_avx2(R, ldr, n, x, cs, eps, B, rr.data(), xd2);
          } else if (R != nullptr) {
            residual6_rows(R, ldr, n, x, cs, eps, B, rr.data(), xd2);
          } else if (simd_) {
            support_residual6_avx2(A, lda, support, k, x, cs, eps, B, rr.data(), xd2);
          } else
#else
          if (R != nullptr) {
            residual6_rows(R, ldr, n, x, cs, eps, B, rr.data(), xd2);
          } else
#endif
          {
            support_residual6(A, lda, support, k, x, cs, eps, B, rr.data(), xd2);
          }
        } else {
          RowVec rr1 = RowVec::Zero(m);
          double xd2_1 = 0.0;
          int i = 0;
          for (; i + 1 < k; i += 2) {
            const int j0 = support[i];
            const int j1 = support[i + 1];
            rr.noalias() -= x[j0] * Col(col(j0), m);
            rr1.noalias() -= x[j1] * Col(col(j1), m);
            xd2 += (cs[j0] + eps) * x[j0] * x[j0];
            xd2_1 += (cs[j1] + eps) * x[j1] * x[j1];
          }
          if (i < k) {
            const int j0 = support[i];
            rr.noalias() -= x[j0] * Col(col(j0), m);
            xd2 += (cs[j0] + eps) * x[j0] * x[j0];
          }
          rr += rr1;
          xd2 += xd2_1;
        }
        double d2 = 0.0;
        for (int i = 0; i < m; ++i)
          d2 += (rr(i) - eps * yf[i]) * (rr(i) - eps * yf[i]);
        const double r2 = rr.squaredNorm();
        const double u = kUnitRoundoff;
        const double gm = m * u / (1.0 - m * u);
        const double gn = (k + 1) * u / (1.0 - (k + 1) * u);
        const double s_lb = std::sqrt(b2_) + std::sqrt(xd2);
        cert_kkt_ = s_lb > 0.0 ? (std::sqrt(d2) + eps * (gm + kSignTol + 2.0 * u) * std::sqrt(y2) +
                                  2.0 * u * std::sqrt(r2)) /
                                         s_lb +
                                     gn
                               : 0.0;
        cert_objective_ = r2 + eps * x2;
        // Upper bound of the rounding of rr: gamma_(k+1) times s <= |b| + sqrt(k) sqrt(xd2).
        cert_rounding_ = gn * (std::sqrt(b2_) + std::sqrt(k * xd2));
        result.objective = cert_objective_;
      }
      result.status = NnlsStatus::kConverged;
      break;
    }
    if (!have_y) {
      for (int i = 0; i < m; ++i)
        y[i] = yf[i];
      for (int j = 0; j < n; ++j)
        s[j] = sf[j];
      have_y = true;
    } else {
      // Armijo backtracking on phi along the Newton direction d; A^T y is linear in y.
      for (int i = 0; i < m; ++i)
        d[i] = yf[i] - y[i];
      double dmd = 0.0;  // d^T M d = sum_k D_k (L^T d)_k^2 = -grad phi . d
      for (int k = 0; k < m; ++k) {
        double acc = d[k];
        for (int i = k + 1; i < m; ++i)
          acc += L[k * ldm + i] * d[i];
        dmd += L[k * ldm + k] * acc * acc;
      }
      const double phi0 = dual(y, s);
      for (int j = 0; j < n; ++j)
        sf[j] -= s[j];  // A^T d
      double t = 1.0;
      bool accepted = false;
      for (int ls = 0; ls < kMaxLineSearch; ++ls) {
        for (int i = 0; i < m; ++i)
          yf[i] = y[i] + t * d[i];
        for (int j = 0; j < n; ++j)
          st[j] = s[j] + t * sf[j];
        if (dual(yf, st) <= phi0 - kArmijo * t * dmd) {
          accepted = true;
          break;
        }
        t *= 0.5;
      }
      if (!accepted) break;  // no descent left at rounding level: stop with the best point
      for (int i = 0; i < m; ++i)
        y[i] = yf[i];
      for (int j = 0; j < n; ++j)
        s[j] = st[j];
    }
    // The primal point max(0, A^T y) of every dual iterate is feasible; keep the best one.
    for (int j = 0; j < n; ++j)
      st[j] = s[j] > 0.0 ? s[j] : 0.0;
    const double obj = primal(st);
    if (obj < best_obj) {
      best_obj = obj;
      best_x_.head(n) = z_.head(n);
    }
    if (iter + 1 >= cap) break;
    // New passive set P(y) = {a_j^T y > 0}: one rank-one update of M per column that changed,
    // or (6 rows, more than a third of the columns changed: a cold start's first steps) one
    // rebuild, which streams all columns through registers at less than the cost of that many
    // read-modify-write updates of M.
    int changed = 0;
    for (int j = 0; j < n; ++j)
      changed += (s[j] > 0.0 ? 1 : 0) != P[j] ? 1 : 0;
    const bool rebuild = (iter + 1) % 16 == 0 || (N == 6 && 3 * changed > n);
    for (int j = 0; j < n; ++j) {
      const unsigned char p = s[j] > 0.0 ? 1 : 0;
      if (p != P[j]) {
        if (!rebuild) gram(j, p ? 1.0 : -1.0);
        P[j] = p;
      }
    }
    // Also periodically rebuilt from scratch so rank-one cancellation cannot accumulate.
    if (rebuild) rebuild_gram();
  }
  if (result.status != NnlsStatus::kConverged) {
    if (have_y) {
      x_.head(n) = best_x_.head(n);
    } else {
      x_.head(n).setZero();
    }
    result.objective = primal(x);
  }
  result.iterations = iter + 1;
  return result;
}

// One step of iterative refinement of (eps I + A_P^T A_P) x_P = A_P^T b. The gradient
// g_P = A_P^T (b - A_P x_P) - eps x_P is formed accurately from the columns, and the correction
// (eps I + A_P^T A_P)^-1 g = (g - A_P^T M^-1 A_P g) / eps uses the 6x6 factor again (Woodbury).
template <int N>
double NnlsSolver::refine_impl(const MatRef& a, const VecRef& b, double eps,
                               double max_ratio) noexcept {
  const int m = N > 0 ? N : rows_;
  const int n = cols_;
  const double* const A = a.data();
  const Eigen::Index lda = a.outerStride();
  double* const M = m_.data();
  const Eigen::Index ldm = m_.rows();
  unsigned char* const P = passive_.data();
  // M must belong to the support of x: drop columns kept in P only by the sign tolerance.
  for (int j = 0; j < n; ++j) {
    if (P[j] && !(x_(j) > 0.0)) {
      const double* c = A + j * lda;
      for (int k = 0; k < m; ++k) {
        for (int i = k; i < m; ++i)
          M[k * ldm + i] -= c[k] * c[i];
      }
      P[j] = 0;
    }
  }
  // The Newton method leaves an L D L^T factor in l_; the correction below needs the Cholesky
  // factor of M as it now is (solve_in_place).
  factor();
  double* const r = resid_.data();
  double* const v = tmp_.data();
  for (int i = 0; i < m; ++i) {
    r[i] = b(i);
    v[i] = 0.0;
  }
  for (int j = 0; j < n; ++j) {
    if (!P[j]) continue;
    const double* c = A + j * lda;
    for (int i = 0; i < m; ++i)
      r[i] -= c[i] * x_(j);
  }
  for (int j = 0; j < n; ++j) {
    if (!P[j]) continue;
    const double* c = A + j * lda;
    double g = -eps * x_(j);
    for (int i = 0; i < m; ++i)
      g += c[i] * r[i];
    z_(j) = g;
    for (int i = 0; i < m; ++i)
      v[i] += c[i] * g;
  }
  solve_in_place(tmp_.head(m));
  double dx2 = 0.0, x2 = 0.0;
  for (int j = 0; j < n; ++j) {
    if (!P[j]) continue;
    const double* c = A + j * lda;
    double av = 0.0;
    for (int i = 0; i < m; ++i)
      av += c[i] * v[i];
    z_(j) = (z_(j) - av) / eps;
    dx2 += z_(j) * z_(j);
    x2 += x_(j) * x_(j);
  }
  // The correction must be small and shrinking (refinement converging); otherwise (or if
  // non-finite) it is not trustworthy and x is kept as it was.
  const double ratio = std::sqrt(dx2 / std::max(x2, std::numeric_limits<double>::min()));
  if (!(ratio <= 0.5) || !(ratio < max_ratio)) return ratio;
  for (int j = 0; j < n; ++j) {
    if (P[j]) x_(j) = std::max(0.0, x_(j) + z_(j));
  }
  return ratio;
}

MCPC_INLINE NnlsResult NnlsSolver::solve_regularized(const MatRef& a, const VecRef& b, double eps,
                                                     bool warm, int cap) noexcept {
  if (rows_ == 6) return solve_regularized_impl<6>(a, b, eps, warm, cap);
  return solve_regularized_impl<0>(a, b, eps, warm, cap);
}

MCPC_INLINE void NnlsSolver::factor() noexcept {
  const int m = rows_;
  for (int j = 0; j < m; ++j) {
    double d = m_(j, j);
    for (int k = 0; k < j; ++k)
      d -= l_(j, k) * l_(j, k);
    const double floor = 1e-14 * m_(j, j) + std::numeric_limits<double>::min();
    const double ljj = std::sqrt(std::max(d, floor));
    l_(j, j) = ljj;
    for (int i = j + 1; i < m; ++i) {
      double s = m_(i, j);
      for (int k = 0; k < j; ++k)
        s -= l_(i, k) * l_(j, k);
      l_(i, j) = s / ljj;
    }
  }
}

MCPC_INLINE void NnlsSolver::solve_in_place(Eigen::Ref<Eigen::VectorXd> v) const noexcept {
  const int m = rows_;
  for (int i = 0; i < m; ++i) {  // L u = v
    double s = v(i);
    for (int k = 0; k < i; ++k)
      s -= l_(i, k) * v(k);
    v(i) = s / l_(i, i);
  }
  for (int i = m - 1; i >= 0; --i) {  // L^T y = u
    double s = v(i);
    for (int k = i + 1; k < m; ++k)
      s -= l_(k, i) * v(k);
    v(i) = s / l_(i, i);
  }
}

}  // namespace mcpc::contact
