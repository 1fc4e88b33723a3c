// NnlsSolver (nnls.hpp), entry and scaling: the input checks and column norms, the scaling by
// powers of two, the closed form of a dominant eps, the choice of the first stage, and the
// conclusion (certificate or check, fallback, return to the caller's units).
// A part of nnls_impl.hpp, compiled in its translation unit: include that header, not this one.
#pragma once

#ifndef MCPC_CONTACT_NNLS_IMPL_PARTS
#error "a part of mcpc/contact/detail/nnls_impl.hpp: include that header"
#endif

namespace mcpc::contact {

namespace detail {

// Below this eps / max_j |a_j|^2 the dual Newton method is not used (its 6x6 system has a
// condition number ~ max |a_j|^2 / eps); Lawson-Hanson and, if needed, the stable fallback are.
constexpr double kMinRelativeEps = 1e-10;
// Above this eps / max_j |a_j|^2 the closed form x = max(0, A^T b) / eps is exact to rounding.
constexpr double kDominantRelativeEps = 0x1p60;
// Squared norms of the columns of A and of b outside [2^-200, 2^200] make the solver work on
// copies scaled by powers of two (exact), so no intermediate quantity overflows or underflows.
constexpr double kWindowLow = 0x1p-200;
constexpr double kWindowHigh = 0x1p200;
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

}  // namespace detail

MCPC_INLINE void NnlsSolver::ScalingWorkspace::resize(int rows, int cols) {
  as = Eigen::MatrixXd::Zero(rows, cols);
  ac = Eigen::MatrixXd::Zero(rows, cols);
  bs = Eigen::VectorXd::Zero(rows);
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
  cert_.kkt = -1.0;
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
        scaling_.as(i, j) = v;
        sq += v * v;
      }
      col_sq_(j) = sq;
      a_max2 = std::max(a_max2, sq);
      a_min2 = std::min(a_min2, sq);
    }
    b2 = 0.0;
    for (Eigen::Index i = 0; i < m; ++i) {
      scaling_.bs(i) = std::ldexp(b(i), -eb);
      b2 += scaling_.bs(i) * scaling_.bs(i);
    }
  }
  if (n == 0) {
    result.status = NnlsStatus::kConverged;
    result.objective = b2;
    warm_cols_ = cols_;
    return result;
  }
  const MatRef aw = scale ? MatRef(scaling_.as.topLeftCorner(m, n)) : a;
  const VecRef bw = scale ? VecRef(scaling_.bs.head(m)) : b;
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
  if (stage.status == NnlsStatus::kConverged && cert_.kkt >= 0.0 && !need_fallback) {
    // The Newton method's certificate (an upper bound of the KKT error, see there).
    c.kkt = cert_.kkt;
    c.objective = cert_.objective;
    c.ok = std::isfinite(c.objective) && c.kkt <= kAcceptTol &&
           not_worse_than_zero(c.objective, cert_.rounding, b2_);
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
      scaling_.ac(i, j) = row[j];
  }
  scaling_.ac_ready = true;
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
    return solve(scaling_.ac.topLeftCorner(m, n), b, eps, warm_start);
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
  cert_.kkt = -1.0;
  scaling_.ac_ready = false;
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
  const MatRef ac = scaling_.ac.topLeftCorner(6, n);  // filled from the rows where needed
  const NnlsResult stage =
      solve_regularized_impl<6>(ac, b, eps, warm, cap, at.data(), at.outerStride());
  if (stage.status == NnlsStatus::kConverged && cert_.kkt >= 0.0 &&
      std::isfinite(cert_.objective) && cert_.kkt <= kAcceptTol &&
      not_worse_than_zero(cert_.objective, cert_.rounding, b2_)) {
    result.iterations = stage.iterations;
    result.by_rows = true;
    return finish(result, NnlsStatus::kConverged, cert_.objective, cert_.kkt, 0);
  }
  // Not certified by the Newton method: the exact check and the fallback, on the columns.
  if (!scaling_.ac_ready) columns_from_rows(at.data(), at.outerStride(), 6, ni);
  return conclude(ac, b, eps, ac, b, eps, 0, 0, false, false, false, cap, stage, result);
}

}  // namespace mcpc::contact
