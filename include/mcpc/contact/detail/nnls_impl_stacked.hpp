// NnlsSolver (nnls.hpp), stacked fallback: Lawson-Hanson on [A; sqrt(eps) I] with a
// row-sorted, column-pivoted Householder QR per passive set.
// A part of nnls_impl.hpp, compiled in its translation unit: include that header, not this one.
#pragma once

#ifndef MCPC_CONTACT_NNLS_IMPL_PARTS
#error "a part of mcpc/contact/detail/nnls_impl.hpp: include that header"
#endif

namespace mcpc::contact {

// ---- Stable fallback: Lawson-Hanson on [A; sqrt(eps) I] ---------------------------------------

MCPC_INLINE void NnlsSolver::StackedWorkspace::resize(int rows, int cols) {
  cq = Eigen::MatrixXd::Zero(cols + rows, rows);
  hbeta = Eigen::VectorXd::Zero(rows);
  wv = Eigen::VectorXd::Zero(cols + rows);
  rperm.assign(static_cast<std::size_t>(cols + rows), 0);
  cperm.assign(static_cast<std::size_t>(rows), 0);
  plist.assign(static_cast<std::size_t>(cols), 0);
  saved.assign(static_cast<std::size_t>(cols), 0);
  rejected.assign(static_cast<std::size_t>(cols), 0);
}

// Minimum-norm solution of [A_P, sqrt(eps) I] [x_P; t] = b (so x_P minimizes
// |A_P x - b|^2 + eps |x|^2): Householder QR with column pivoting of C = [A_P^T; sqrt(eps) I]
// (K = k + rows rows, rows columns) after sorting its rows by decreasing norm, then
// R^T u = Pi_c^T b and [x_P; t] = Pi_r^T Q [u; 0].
MCPC_INLINE void NnlsSolver::stacked_solve(const MatRef& a, const VecRef& b, double eps,
                                           int k) noexcept {
  const int m = rows_;
  const int rows = k + m;
  int* const perm = stacked_.rperm.data();
  int* const cp = stacked_.cperm.data();
  for (int i = 0; i < rows; ++i)
    perm[i] = i;
  const double* const cs = col_sq_.data();
  const int* const pl = stacked_.plist.data();
  auto key = [&](int i) { return i < k ? cs[pl[i]] : eps; };
  std::sort(perm, perm + rows, [&](int p, int q) { return key(p) > key(q); });
  double* const C = stacked_.cq.data();
  const Eigen::Index ldc = stacked_.cq.rows();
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
      stacked_.hbeta(c) = 0.0;
      continue;
    }
    const double norm = std::sqrt(alpha * alpha + tail2);
    const double beta = alpha >= 0.0 ? -norm : norm;
    const double tau = (beta - alpha) / beta;
    const double inv = 1.0 / (alpha - beta);
    for (int r = c + 1; r < rows; ++r)
      v[r] *= inv;
    v[c] = beta;
    stacked_.hbeta(c) = tau;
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
  double* const w = stacked_.wv.data();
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
    const double tau = stacked_.hbeta(c);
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
  unsigned char* const rejected = stacked_.rejected.data();
  int* const pl = stacked_.plist.data();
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
  int* const saved = stacked_.saved.data();  // scratch: the support before a trial step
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
    at_times(a.data(), a.outerStride(), m, n, r.data(), g.data());  // g = A^T r: -G_j where x_j = 0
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

}  // namespace mcpc::contact
