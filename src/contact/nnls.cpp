#include "mcpc/contact/nnls.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

namespace mcpc::contact {

namespace {

// A column enters the Lawson-Hanson passive set only if its gradient exceeds this fraction of
// |a_j| |b| (rounding in the residual is ~1e-16 |b|, so 1e-12 leaves a wide margin).
constexpr double kGradTol = 1e-12;
// A column whose component orthogonal to the passive columns is below this fraction of its norm
// is numerically dependent and not admitted.
constexpr double kDependenceTol = 1e-11;
// Regularized mode: a_j^T y within this fraction of |a_j| |y| of zero counts as either sign.
constexpr double kSignTol = 1e-13;
constexpr double kArmijo = 1e-4;
// Smallest eps (relative to the largest |a_j|^2) handled by the regularized path.
constexpr double kMinRelativeEps = 1e-10;
constexpr int kMaxLineSearch = 60;

void require(bool ok, const char* field, double value) {
  if (!ok) {
    throw std::invalid_argument(std::string("NnlsParams.") + field +
                                " is invalid: " + std::to_string(value));
  }
}

}  // namespace

const char* to_string(NnlsStatus status) noexcept {
  switch (status) {
    case NnlsStatus::kConverged:
      return "converged";
    case NnlsStatus::kIterationLimit:
      return "iteration limit";
    case NnlsStatus::kInvalidInput:
      return "invalid input";
  }
  return "unknown";
}

NnlsSolver::NnlsSolver(const NnlsParams& params) : params_(params) {
  require(params.max_rows >= 1, "max_rows", params.max_rows);
  require(params.max_cols >= 1, "max_cols", params.max_cols);
  require(params.max_iterations >= 0, "max_iterations", params.max_iterations);
  const int m = params.max_rows;
  const int n = params.max_cols;
  x_ = Eigen::VectorXd::Zero(n);
  z_ = Eigen::VectorXd::Zero(n);
  grad_ = Eigen::VectorXd::Zero(n);
  s_step_ = Eigen::VectorXd::Zero(n);
  best_x_ = Eigen::VectorXd::Zero(n);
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
}

int NnlsSolver::max_iterations(int cols) const noexcept {
  return params_.max_iterations > 0 ? params_.max_iterations : 3 * cols + 20;
}

NnlsResult NnlsSolver::solve(const MatRef& a, const VecRef& b, double eps,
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
  // One pass over A: finiteness (x * 0 is NaN exactly for non-finite x; branch-free, unlike
  // Eigen's allFinite, which dominated the warm solve) and the largest squared column norm.
  double a_max2 = 0.0;
  bool finite = true;
  const double* col = a.data();
  for (Eigen::Index j = 0; j < n; ++j, col += a.outerStride()) {
    double sq = 0.0;
    double zero = 0.0;  // per-column chains, so columns overlap in the pipeline
    for (Eigen::Index i = 0; i < m; ++i) {
      sq += col[i] * col[i];
      zero += col[i] * 0.0;
    }
    finite &= zero == 0.0;
    a_max2 = std::max(a_max2, sq);
  }
  for (Eigen::Index i = 0; i < m; ++i)
    finite &= std::isfinite(b(i));
  if (!std::isfinite(eps) || eps < 0.0 || !finite) {
    x_.head(n).setZero();
    warm_cols_ = -1;
    return result;
  }
  if (n == 0) {
    result.status = NnlsStatus::kConverged;
    result.objective = b.squaredNorm();
    return result;
  }
  const bool warm = warm_start && warm_cols_ == cols_;
  if (!warm) {
    for (int jj = 0; jj < n; ++jj)
      passive_[static_cast<std::size_t>(jj)] = 0;
  }
  // Below ~1e-10 |a|^2 the regularization is beneath what the dual (Woodbury) formulation
  // resolves in double precision (|y| = |residual| / eps); it is then treated as 0.
  a_max2_ = a_max2;
  const bool regularized = eps > 0.0 && eps >= kMinRelativeEps * a_max2;
  result = regularized ? solve_regularized(a, b, eps, warm) : solve_lawson_hanson(a, b, warm);
  if (!regularized && eps > 0.0) result.objective += eps * x_.head(n).squaredNorm();
  result.warm_started = warm;
  // Remember the support of the returned point for the next warm start.
  int count = 0;
  for (Eigen::Index j = 0; j < n; ++j) {
    passive_[j] = x_(j) > 0.0 ? 1 : 0;
    count += passive_[j];
  }
  result.passive = count;
  warm_cols_ = cols_;
  return result;
}

// ---- Lawson-Hanson ---------------------------------------------------------------------------

bool NnlsSolver::qr_append(const MatRef& a, int col) noexcept {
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

void NnlsSolver::qr_remove(int position) noexcept {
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

void NnlsSolver::qr_solve(const VecRef& b) noexcept {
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

NnlsResult NnlsSolver::solve_lawson_hanson(const MatRef& a, const VecRef& b, bool warm) noexcept {
  NnlsResult result;
  const int m = rows_;
  const int n = cols_;
  x_.head(n).setZero();
  for (int jj = 0; jj < n; ++jj)
    rejected_[static_cast<std::size_t>(jj)] = 0;
  for (int j = 0; j < n; ++j)
    col_norm_(j) = a.col(j).norm();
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

  const int cap = max_iterations(n);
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
                                              bool warm) noexcept {
  NnlsResult result;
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
    const double* c = col(j);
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
    for (int k = 0; k < m; ++k) {
      for (int i = k; i < m; ++i)
        M[k * ldm + i] = i == k ? eps : 0.0;
    }
    for (int j = 0; j < n; ++j) {
      if (P[j]) gram(j, 1.0);
    }
  };
  auto factor = [&]() {  // L L^T = M, M >= eps I is positive definite
    if (sparse) {        // envelope: first non-zero of each row of M (fill-in stays inside)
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
      for (int p = sk; p < k; ++p)
        dk -= L[p * ldm + k] * L[p * ldm + k];
      const double floor = 1e-14 * M[k * ldm + k] + std::numeric_limits<double>::min();
      const double lkk = std::sqrt(std::max(dk, floor));
      L[k * ldm + k] = lkk;
      const double inv = 1.0 / lkk;
      for (int i = k + 1; i < m; ++i) {
        if (first(i) > k) {  // outside the envelope of row i
          L[k * ldm + i] = 0.0;
          continue;
        }
        double sum = M[k * ldm + i];
        for (int p = std::max(sk, first(i)); p < k; ++p)
          sum -= L[p * ldm + i] * L[p * ldm + k];
        L[k * ldm + i] = sum * inv;
      }
    }
  };
  auto chol_solve = [&](double* w) {  // w = M^-1 w
    for (int i = 0; i < m; ++i) {
      double sum = w[i];
      for (int p = first(i); p < i; ++p)
        sum -= L[p * ldm + i] * w[p];
      w[i] = sum / L[i * ldm + i];
    }
    for (int i = m - 1; i >= 0; --i) {
      double sum = w[i];
      for (int p = i + 1; p < m; ++p) {
        if (first(p) <= i) sum -= L[i * ldm + p] * w[p];
      }
      w[i] = sum / L[i * ldm + i];
    }
  };
  auto at_times = [&](const double* w, double* out) {  // out = A^T w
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
  auto col_sq = [&](int j) {
    const double* c = col(j);
    double acc = 0.0;
    for (int i = 0; i < m; ++i)
      acc += c[i] * c[i];
    return acc;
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

  const int cap = max_iterations(n);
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
    bool consistent = true;
    for (int j = 0; j < n; ++j) {
      const bool pos = sf[j] > 0.0;
      if (pos != static_cast<bool>(P[j]) && sf[j] * sf[j] > tol2 * col_sq(j)) {
        consistent = false;
        break;
      }
    }
    if (consistent) {
      double x_max = 0.0, x2 = 0.0;
      for (int j = 0; j < n; ++j) {
        x[j] = (P[j] && sf[j] > 0.0) ? sf[j] : 0.0;
        x_max = std::max(x_max, x[j]);
        x2 += x[j] * x[j];
      }
      // x = A^T y carries an absolute error ~ 1e-16 |a| |y| (|y| = |residual| / eps, large
      // when eps is small and the residual is not, e.g. with penalty rows): refine when that
      // could exceed 1e-12 of the solution.
      if (y2 * a_max2_ > 1e8 * x_max * x_max) {
        // Iterative refinement converges linearly (rate ~ cond * 1e-16); a few steps at most.
        double last = std::numeric_limits<double>::infinity();
        for (int step = 0; step < 4; ++step) {
          const double ratio = refine_impl<N>(a, b, eps, last);
          if (!(ratio < last) || ratio <= 1e-15) break;
          last = ratio;
        }
        result.objective = primal(x);
      } else {
        result.objective = eps * eps * y2 + eps * x2;  // residual = eps y at the optimum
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
      double dmd = 0.0;  // d^T M d = |L^T d|^2 = -grad phi . d
      for (int k = 0; k < m; ++k) {
        double acc = 0.0;
        for (int i = k; i < m; ++i)
          acc += L[k * ldm + i] * d[i];
        dmd += acc * acc;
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
    // New passive set P(y) = {a_j^T y > 0}: one rank-one update of M per column that changed.
    for (int j = 0; j < n; ++j) {
      const unsigned char p = s[j] > 0.0 ? 1 : 0;
      if (p != P[j]) {
        gram(j, p ? 1.0 : -1.0);
        P[j] = p;
      }
    }
    // Periodically rebuild M from scratch so rank-one cancellation cannot accumulate.
    if ((iter + 1) % 16 == 0) rebuild_gram();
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
  bool changed = false;
  for (int j = 0; j < n; ++j) {
    if (P[j] && !(x_(j) > 0.0)) {
      const double* c = A + j * lda;
      for (int k = 0; k < m; ++k) {
        for (int i = k; i < m; ++i)
          M[k * ldm + i] -= c[k] * c[i];
      }
      P[j] = 0;
      changed = true;
    }
  }
  if (changed) factor();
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

NnlsResult NnlsSolver::solve_regularized(const MatRef& a, const VecRef& b, double eps,
                                         bool warm) noexcept {
  if (rows_ == 6) return solve_regularized_impl<6>(a, b, eps, warm);
  return solve_regularized_impl<0>(a, b, eps, warm);
}

void NnlsSolver::factor() noexcept {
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

void NnlsSolver::solve_in_place(Eigen::Ref<Eigen::VectorXd> v) const noexcept {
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
