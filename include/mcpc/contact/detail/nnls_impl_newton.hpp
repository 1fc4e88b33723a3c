// NnlsSolver (nnls.hpp), Newton (eps > 0): the semismooth Newton method on the rows-dimensional
// dual, with its Gram matrix, LDL^T factor, line search and iterative refinement.
// A part of nnls_impl.hpp, compiled in its translation unit: include that header, not this one.
#pragma once

#ifndef MCPC_CONTACT_NNLS_IMPL_PARTS
#error "a part of mcpc/contact/detail/nnls_impl.hpp: include that header"
#endif

namespace mcpc::contact {

namespace detail {

// Regularized mode: a_j^T y within this fraction of |a_j| |y| of zero counts as either sign.
constexpr double kSignTol = 1e-13;
constexpr double kArmijo = 1e-4;
constexpr int kMaxLineSearch = 60;

}  // namespace detail

MCPC_INLINE void NnlsSolver::NewtonWorkspace::resize(int rows, int cols) {
  m = Eigen::MatrixXd::Zero(rows, rows);
  l = Eigen::MatrixXd::Zero(rows, rows);
  y = Eigen::VectorXd::Zero(rows);
  y_full = Eigen::VectorXd::Zero(rows);
  dir = Eigen::VectorXd::Zero(rows);
  v = Eigen::VectorXd::Zero(rows);
  runs.assign(4 * static_cast<std::size_t>(cols), 0);
  support.assign(static_cast<std::size_t>(cols), 0);
  break_t.assign(static_cast<std::size_t>(cols), 0.0);
  break_j.assign(static_cast<std::size_t>(cols), 0);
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
  // A by rows (solve_transposed): the kernels over rows; `a` (scaling_.ac) is filled from them only
  // for the refinement.
  const double* const R = N == 6 ? rows : nullptr;
  cert_.kkt = -1.0;
  const int m = N > 0 ? N : rows_;
  const int n = cols_;
  const double* const A = a.data();
  const Eigen::Index lda = a.outerStride();
  const double* const B = b.data();
  double* const M = newton_.m.data();
  double* const L = newton_.l.data();
  const Eigen::Index ldm = newton_.m.rows();
  double* const y = newton_.y.data();
  double* const yf = newton_.y_full.data();
  double* const d = newton_.dir.data();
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
  int* const runs = newton_.runs.data();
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
  // diagonal of newton_.l, D on it. Without square roots: the pivots' chain of a square root and a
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
  // The exact line search: along y + t d, phi is a convex piecewise quadratic whose pieces
  // change where a column's a_j^T (y + t d) = u_j + t v_j changes sign (u = A^T y, v = A^T d).
  // Its minimizer is the root of phi'(t) = eps y^T d - b^T d + eps t d^T d
  // + sum_j v_j max(0, u_j + t v_j), piecewise linear and increasing: walked from t = 0 over the
  // sign changes in increasing order (the next one found by a scan: a step crosses few). On the
  // first piece, the one the Newton direction was computed on, the root is t = 1 exactly. Where
  // the Newton point lies beyond columns that turn positive, Armijo halving had to shorten the
  // step to a power of 2 many times over (t down to 2^-19 on scaffold_wall's slowest solve).
  double* const bt = newton_.break_t.data();
  int* const bj = newton_.break_j.data();
  auto exact_step = [&](const double* yy, const double* dd, const double* uu,
                        const double* vv) -> double {
    double yd = 0.0, d2 = 0.0, bd = 0.0;
    for (int i = 0; i < m; ++i) {
      yd += yy[i] * dd[i];
      d2 += dd[i] * dd[i];
      bd += B[i] * dd[i];
    }
    double alpha = eps * yd - bd, beta = eps * d2;  // phi'(t) = alpha + beta t on a piece
    int nb = 0;
    double nearest = std::numeric_limits<double>::infinity();
    for (int j = 0; j < n; ++j) {
      const double u = uu[j], v = vv[j];
      if (u > 0.0 || (u == 0.0 && v > 0.0)) {
        alpha += v * u;
        beta += v * v;
      }
      if ((u > 0.0 && v < 0.0) || (u < 0.0 && v > 0.0)) {
        bt[nb] = -u / v;
        nearest = std::min(nearest, bt[nb]);
        bj[nb++] = j;
      }
    }
    if (nearest >= 1.0) return 1.0;  // the Newton point is on the first piece
    bool first = true;
    for (int k = 0; k < nb; ++k) {
      int next = k;
      for (int q = k + 1; q < nb; ++q)
        next = bt[q] < bt[next] ? q : next;
      std::swap(bt[k], bt[next]);
      std::swap(bj[k], bj[next]);
      if (!(alpha + beta * bt[k] < 0.0)) break;  // the root is on this piece
      first = false;
      const double u = uu[bj[k]], v = vv[bj[k]];
      const double sign = v > 0.0 ? 1.0 : -1.0;  // turns positive / turns off
      alpha += sign * v * u;
      beta += sign * v * v;
    }
    if (first) return 1.0;
    const double root = beta > 0.0 ? -alpha / beta : 1.0;
    return root > 0.0 && std::isfinite(root) ? root : 1.0;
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
      int* const support = newton_.support.data();  // the support, compacted (for the certificate)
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
        if (R != nullptr && !scaling_.ac_ready) columns_from_rows(R, ldr, 6, n);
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
        cert_.kkt = s_lb > 0.0 ? (std::sqrt(d2) + eps * (gm + kSignTol + 2.0 * u) * std::sqrt(y2) +
                                  2.0 * u * std::sqrt(r2)) /
                                         s_lb +
                                     gn
                               : 0.0;
        cert_.objective = r2 + eps * x2;
        // Upper bound of the rounding of rr: gamma_(k+1) times s <= |b| + sqrt(k) sqrt(xd2).
        cert_.rounding = gn * (std::sqrt(b2_) + std::sqrt(k * xd2));
        result.objective = cert_.objective;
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
      // The full step first; where Armijo refuses it, the exact minimizer along d, then halving.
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
        if (ls == 0) {
          const double exact = exact_step(y, d, s, sf);
          t = exact < 1.0 ? exact : 0.5;
        } else {
          t *= 0.5;
        }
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
  double* const M = newton_.m.data();
  const Eigen::Index ldm = newton_.m.rows();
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
  // The Newton method leaves an L D L^T factor in newton_.l; the correction below needs the
  // Cholesky factor of M as it now is (solve_in_place).
  factor();
  double* const r = resid_.data();
  double* const v = newton_.v.data();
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
  solve_in_place(newton_.v.head(m));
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
    double d = newton_.m(j, j);
    for (int k = 0; k < j; ++k)
      d -= newton_.l(j, k) * newton_.l(j, k);
    const double floor = 1e-14 * newton_.m(j, j) + std::numeric_limits<double>::min();
    const double ljj = std::sqrt(std::max(d, floor));
    newton_.l(j, j) = ljj;
    for (int i = j + 1; i < m; ++i) {
      double s = newton_.m(i, j);
      for (int k = 0; k < j; ++k)
        s -= newton_.l(i, k) * newton_.l(j, k);
      newton_.l(i, j) = s / ljj;
    }
  }
}

MCPC_INLINE void NnlsSolver::solve_in_place(Eigen::Ref<Eigen::VectorXd> v) const noexcept {
  const int m = rows_;
  for (int i = 0; i < m; ++i) {  // L u = v
    double s = v(i);
    for (int k = 0; k < i; ++k)
      s -= newton_.l(i, k) * v(k);
    v(i) = s / newton_.l(i, i);
  }
  for (int i = m - 1; i >= 0; --i) {  // L^T y = u
    double s = v(i);
    for (int k = i + 1; k < m; ++k)
      s -= newton_.l(k, i) * v(k);
    v(i) = s / newton_.l(i, i);
  }
}

}  // namespace mcpc::contact
