// NnlsSolver (nnls.hpp), Lawson-Hanson (eps = 0): the active-set method on a thin QR of the
// passive columns, updated as columns enter and leave.
// A part of nnls_impl.hpp, compiled in its translation unit: include that header, not this one.
#pragma once

#ifndef MCPC_CONTACT_NNLS_IMPL_PARTS
#error "a part of mcpc/contact/detail/nnls_impl.hpp: include that header"
#endif

namespace mcpc::contact {

// ---- Lawson-Hanson ---------------------------------------------------------------------------

namespace detail {

// A column whose component orthogonal to the passive columns is below this fraction of its norm
// is numerically dependent and not admitted (its gradient is then below 1e-11 |a_j| |r|, inside
// the KKT tolerance).
constexpr double kDependenceTol = 1e-11;

}  // namespace detail

MCPC_INLINE void NnlsSolver::LawsonHansonWorkspace::resize(int rows, int cols) {
  rejected.assign(static_cast<std::size_t>(cols), 0);
  order.assign(static_cast<std::size_t>(rows), 0);
  q = Eigen::MatrixXd::Zero(rows, rows);
  r = Eigen::MatrixXd::Zero(rows, rows);
  qtb = Eigen::VectorXd::Zero(rows);
  v = Eigen::VectorXd::Zero(rows);
}

MCPC_INLINE bool NnlsSolver::qr_append(const MatRef& a, int col) noexcept {
  const int m = rows_;
  const int k = lh_.k;
  const double norm0 = col_norm_(col);
  if (k >= m || !(norm0 > 0.0)) return false;
  auto v = lh_.v.head(m);
  v = a.col(col);
  auto rc = lh_.r.col(k).head(k);
  rc.setZero();
  // Classical Gram-Schmidt, twice ("twice is enough"), keeps Q orthonormal to rounding.
  for (int pass = 0; pass < 2 && k > 0; ++pass) {
    auto c = lh_.qtb.head(k);
    at_times(lh_.q.data(), lh_.q.outerStride(), m, k, v.data(), c.data());   // c = Q^T v
    sub_times(lh_.q.data(), lh_.q.outerStride(), m, k, c.data(), v.data());  // v -= Q c
    rc += c;
  }
  const double rho = v.norm();
  if (!(rho > kDependenceTol * norm0)) return false;
  lh_.q.col(k).head(m) = v / rho;
  lh_.r(k, k) = rho;
  lh_.order[k] = col;
  ++lh_.k;
  return true;
}

MCPC_INLINE void NnlsSolver::qr_remove(int position) noexcept {
  const int m = rows_;
  const int k = lh_.k;
  for (int c = position; c < k - 1; ++c) {
    lh_.order[c] = lh_.order[c + 1];
    lh_.r.col(c).head(c + 2) = lh_.r.col(c + 1).head(c + 2);
  }
  // R is now upper Hessenberg from `position`; Givens rotations restore the triangle.
  for (int c = position; c < k - 1; ++c) {
    const double p = lh_.r(c, c);
    const double q = lh_.r(c + 1, c);
    const double h = std::hypot(p, q);
    if (h == 0.0) continue;
    const double cs = p / h;
    const double sn = q / h;
    for (int cc = c; cc < k - 1; ++cc) {
      const double t1 = lh_.r(c, cc);
      const double t2 = lh_.r(c + 1, cc);
      lh_.r(c, cc) = cs * t1 + sn * t2;
      lh_.r(c + 1, cc) = -sn * t1 + cs * t2;
    }
    lh_.r(c + 1, c) = 0.0;
    for (int i = 0; i < m; ++i) {
      const double q1 = lh_.q(i, c);
      const double q2 = lh_.q(i, c + 1);
      lh_.q(i, c) = cs * q1 + sn * q2;
      lh_.q(i, c + 1) = -sn * q1 + cs * q2;
    }
  }
  --lh_.k;
}

MCPC_INLINE void NnlsSolver::qr_solve(const VecRef& b) noexcept {
  const int m = rows_;
  const int k = lh_.k;
  auto c = lh_.qtb.head(k);
  at_times(lh_.q.data(), lh_.q.outerStride(), m, k, b.data(), c.data());  // c = Q^T b
  for (int i = k - 1; i >= 0; --i) {
    double sum = c(i);
    for (int jj = i + 1; jj < k; ++jj)
      sum -= lh_.r(i, jj) * z_(jj);
    z_(i) = sum / lh_.r(i, i);
  }
}

MCPC_INLINE NnlsResult NnlsSolver::solve_lawson_hanson(const MatRef& a, const VecRef& b, bool warm,
                                                       int cap) noexcept {
  NnlsResult result;
  const int m = rows_;
  const int n = cols_;
  x_.head(n).setZero();
  for (int jj = 0; jj < n; ++jj)
    lh_.rejected[static_cast<std::size_t>(jj)] = 0;
  for (int j = 0; j < n; ++j)
    col_norm_(j) = std::sqrt(col_sq_(j));
  lh_.k = 0;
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
    for (int guard = 0; guard <= m && lh_.k > 0; ++guard) {
      qr_solve(b);
      bool dropped = false;
      for (int i = lh_.k - 1; i >= 0; --i) {
        if (!(z_(i) > 0.0)) {
          passive_[lh_.order[i]] = 0;
          qr_remove(i);
          dropped = true;
        }
      }
      if (!dropped) break;
    }
    if (lh_.k > 0) qr_solve(b);
    for (int i = 0; i < lh_.k; ++i)
      x_(lh_.order[i]) = std::max(z_(i), 0.0);
  }

  auto resid = resid_.head(m);
  auto update_residual = [&]() {
    resid = b;
    for (int i = 0; i < lh_.k; ++i)
      resid -= a.col(lh_.order[i]) * x_(lh_.order[i]);
  };
  update_residual();

  int iter = 0;
  result.status = NnlsStatus::kIterationLimit;
  while (true) {
    auto g = grad_.head(n);
    at_times(a.data(), a.outerStride(), m, n, resid.data(), g.data());  // g = A^T r
    // Candidate: the largest gradient among admissible columns; dependent ones are skipped.
    int entered = -1;
    while (true) {
      int best = -1;
      double best_g = 0.0;
      for (int j = 0; j < n; ++j) {
        if (passive_[j] || lh_.rejected[j]) continue;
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
      lh_.rejected[best] = 1;
    }
    if (entered < 0) {
      result.status = NnlsStatus::kConverged;
      break;
    }
    if (iter >= cap) {
      qr_remove(lh_.k - 1);  // undo the tentative append; x stays the best (monotone) iterate
      break;
    }
    ++iter;
    passive_[entered] = 1;

    // Inner loop: move toward the unconstrained LS solution on P, dropping columns that hit 0.
    bool first = true;
    for (int guard = 0; guard <= m + 1; ++guard) {
      qr_solve(b);
      if (first && !(z_(lh_.k - 1) > 0.0)) {
        // Rounding made the entering column useless: reject it until P changes.
        passive_[entered] = 0;
        lh_.rejected[entered] = 1;
        qr_remove(lh_.k - 1);
        break;
      }
      first = false;
      double alpha = 2.0;
      int blocking = -1;
      for (int i = 0; i < lh_.k; ++i) {
        if (!(z_(i) > 0.0)) {
          const double xi = x_(lh_.order[i]);
          const double t = xi / (xi - z_(i));
          if (t < alpha) {
            alpha = t;
            blocking = i;
          }
        }
      }
      if (blocking < 0) {
        for (int i = 0; i < lh_.k; ++i)
          x_(lh_.order[i]) = z_(i);
        for (int jj = 0; jj < n; ++jj)
          lh_.rejected[static_cast<std::size_t>(jj)] = 0;
        break;
      }
      for (int i = 0; i < lh_.k; ++i) {
        const int j = lh_.order[i];
        x_(j) += alpha * (z_(i) - x_(j));
      }
      // Remove the blocking column and every other one that reached zero (to rounding).
      for (int i = lh_.k - 1; i >= 0; --i) {
        const int j = lh_.order[i];
        if (i == blocking || x_(j) <= 0.0) {
          x_(j) = 0.0;
          passive_[j] = 0;
          qr_remove(i);
        }
      }
      for (int jj = 0; jj < n; ++jj)
        lh_.rejected[static_cast<std::size_t>(jj)] = 0;
      if (lh_.k == 0) break;
    }
    update_residual();
  }
  result.iterations = iter;
  result.objective = resid.squaredNorm();
  return result;
}

}  // namespace mcpc::contact
