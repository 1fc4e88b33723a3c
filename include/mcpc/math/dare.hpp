// Discrete algebraic Riccati equation (DARE) by the structure-preserving doubling algorithm.
//
//   P = A' P A + Q - A' P B (R + B' P B)^-1 B' P A
//
// This is the Riccati equation behind the preview-control gains of eq. (5) (Katayama 1985). The
// doubling iteration (Chu, Fan, Lin 2005) converges quadratically and needs only N x N solves, so
// the paper's 3-state systems take a handful of microseconds. Inputs are checked first (finite,
// R > 0, Q >= 0, (A, B) stabilizable, (A, Q) detectable), and a result counts as converged only
// if it solves the equation (relative residual <= kDareMaxResidual); nothing here loops forever,
// throws or, for fixed-size matrices, allocates.
#pragma once

#include "mcpc/config/abi.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <limits>

#include "mcpc/math/detail/small_dense.hpp"

namespace mcpc {

enum class DareStatus {
  kConverged,       ///< P solves the DARE; the closed loop A - B K is stable
  kIterationLimit,  ///< max_iterations reached before the tolerance; P is the last iterate
  kInvalidInput,  ///< non-finite entries, R not symmetric positive definite, Q not PSD, bad options
  kNotStabilizable,   ///< (A, B) has an uncontrollable mode with |lambda| >= 1
  kNotDetectable,     ///< (A, Q) has an unobservable mode with |lambda| >= 1
  kNumericalFailure,  ///< the iteration broke down (singular or non-finite intermediate)
};

inline const char* to_string(DareStatus s) noexcept {
  switch (s) {
    case DareStatus::kConverged:
      return "converged";
    case DareStatus::kIterationLimit:
      return "iteration limit reached";
    case DareStatus::kInvalidInput:
      return "invalid input";
    case DareStatus::kNotStabilizable:
      return "(A, B) is not stabilizable";
    case DareStatus::kNotDetectable:
      return "(A, Q) is not detectable";
    case DareStatus::kNumericalFailure:
      return "numerical failure";
  }
  return "unknown";
}

/// Largest relative residual ||P - Ric(P)||_F / ||P||_F accepted as a solution. P is then the
/// exact solution for a Q perturbed by at most this times ||P|| (backward error): 1e-6 is orders
/// below the precision weights are tuned with, while a P that double precision cannot resolve
/// (weights 1e50 apart) leaves a residual near 1.
inline constexpr double kDareMaxResidual = 1e-6;
/// Largest accepted DareOptions::tolerance: doubling converges quadratically, so stopping at a
/// relative change tol leaves an error of about tol^2, which must stay below kDareMaxResidual.
inline constexpr double kDareMaxTolerance = 1e-3;

struct DareOptions {
  int max_iterations =
      100;  ///< doubling steps; each squares the contraction, 100 is far beyond need
  /// Stop when ||H_{k+1} - H_k||_F <= tolerance * ||H_{k+1}||_F; in (0, kDareMaxTolerance].
  double tolerance = 1e-12;
};

template <int N>
struct DareResult {
  /// The stabilizing solution when status is kConverged (or the last iterate on kIterationLimit);
  /// all NaN on every other status, so a P that should not be used cannot look plausible.
  Eigen::Matrix<double, N, N> p;
  DareStatus status = DareStatus::kInvalidInput;
  int iterations = 0;
  /// ||P - (A'PA + Q - A'PB (R + B'PB)^-1 B'PA)||_F / ||P||_F (NaN when p is NaN).
  double residual = std::numeric_limits<double>::quiet_NaN();
  /// Spectral radius of the closed loop A - B K with K = (R + B'PB)^-1 B'PA (NaN when p is NaN).
  double spectral_radius = std::numeric_limits<double>::quiet_NaN();
  /// Human-readable reason (static string).
  const char* message = "";
  bool ok() const noexcept { return status == DareStatus::kConverged; }
};

/// Spectral radius max |lambda_i(M)| (NaN when M has a non-finite entry or the eigenvalue
/// iteration fails). Fixed sizes use detail::dense::small_spectral_radius (balancing, Hessenberg
/// reduction and Francis QR on plain arrays: the algorithm of Eigen's EigenSolver at a fraction
/// of its compile time, see math/detail/small_dense.hpp); dynamic sizes use Eigen::EigenSolver.
template <typename Derived>
double spectral_radius(const Eigen::MatrixBase<Derived>& m) noexcept {
  using Plain = typename Derived::PlainObject;
  constexpr int kRows = Plain::RowsAtCompileTime;
  if constexpr (kRows != Eigen::Dynamic && kRows == Plain::ColsAtCompileTime) {
    const Plain a = m.eval();
    double h[kRows][kRows];
    for (int i = 0; i < kRows; ++i)
      for (int j = 0; j < kRows; ++j)
        h[i][j] = a(i, j);
    return detail::dense::small_spectral_radius<kRows>(h);
  } else {
    Eigen::EigenSolver<Plain> es(m.eval(), false);
    if (es.info() != Eigen::Success) return std::numeric_limits<double>::quiet_NaN();
    return es.eigenvalues().cwiseAbs().maxCoeff();
  }
}

/// True when every mode of A that (A, B) cannot reach has |lambda| < 1 - margin.
/// Kalman decomposition: the controllable subspace is the range of [B, AB, ..., A^{N-1} B] (rank
/// from its singular values, relative threshold rank_tol, by the one-sided Jacobi SVD of
/// math/detail/small_dense.hpp: the same decomposition as Eigen's JacobiSVD, backward stable and
/// at least as accurate, at a fraction of its compile time; a Krylov matrix that overflows is
/// not stabilizable); with U_u an orthonormal basis of its complement,
/// the uncontrollable dynamics are U_u' A U_u, whose spectrum equals that of P_u A P_u (P_u the
/// projector onto the complement) apart from zeros, which keeps every matrix fixed-size.
///
/// The rank decision does not depend on the units of the state. Row i of the Krylov matrix is
/// divided by the norm of row i of [|B|, |A||B|, ..., |A|^{N-1}|B|] (a diagonal change of state
/// coordinates, under which that scaled matrix is invariant), so a triple integrator sampled at
/// 1 us (rows of size dt^3, dt^2, dt) is as well conditioned as one sampled at 5 ms. A row that is
/// small only through cancellation (rounding noise where the exact entry is 0) stays small
/// relative to its absolute-value row and is still seen as zero.
template <int N, int M>
bool is_stabilizable(const Eigen::Matrix<double, N, N>& a, const Eigen::Matrix<double, N, M>& b,
                     double rank_tol = 1e-10, double margin = 1e-9) noexcept {
  // Plain arrays: krylov[i][k M + j] = (A^k B)(i, j), the same with |A|, |B| in krylov_abs.
  double krylov[N][N * M], krylov_abs[N][N * M];
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < M; ++j) {
      krylov[i][j] = b(i, j);
      krylov_abs[i][j] = std::abs(b(i, j));
    }
  }
  for (int k = 1; k < N; ++k) {
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < M; ++j) {
        double v = 0.0, v_abs = 0.0;
        for (int l = 0; l < N; ++l) {
          v += a(i, l) * krylov[l][(k - 1) * M + j];
          v_abs += std::abs(a(i, l)) * krylov_abs[l][(k - 1) * M + j];
        }
        krylov[i][k * M + j] = v;
        krylov_abs[i][k * M + j] = v_abs;
      }
    }
  }
  double scale[N];  // state i is measured in units of scale[i]
  for (int i = 0; i < N; ++i) {
    double big = 0.0;  // the 2-norm of row i of krylov_abs, scaled against overflow
    for (int k = 0; k < N * M; ++k)
      big = std::fmax(big, krylov_abs[i][k]);
    double s = big;
    if (big > 0.0 && std::isfinite(big)) {
      double sum = 0.0;
      for (int k = 0; k < N * M; ++k)
        sum += (krylov_abs[i][k] / big) * (krylov_abs[i][k] / big);
      s = big * std::sqrt(sum);
    }
    scale[i] = (s > 0.0 && std::isfinite(s)) ? s : 1.0;
    for (int k = 0; k < N * M; ++k)
      krylov[i][k] /= scale[i];
  }
  // Left singular vectors of the scaled Krylov matrix; a Krylov matrix that overflowed (non-finite
  // entries) or an SVD that failed gives no rank decision: not stabilizable.
  double u[N][N], sigma[N];
  if (!detail::dense::small_left_singular<N, N * M>(krylov, u, sigma)) return false;
  double smax = 0.0;
  for (int i = 0; i < N; ++i)
    smax = std::fmax(smax, sigma[i]);
  // proj = I - sum of u_k u_k' over the singular values above rank_tol * smax.
  double proj[N][N];
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      proj[i][j] = i == j ? 1.0 : 0.0;
  for (int k = 0; k < N; ++k) {
    if (!(smax > 0.0 && sigma[k] > rank_tol * smax)) continue;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j)
        proj[i][j] -= u[i][k] * u[j][k];
  }
  // proj * (diag(scale)^-1 A diag(scale)) * proj
  double pa[N][N], uncontrollable[N][N];
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) {
      double v = 0.0;
      for (int l = 0; l < N; ++l)
        v += proj[i][l] * (a(l, j) * scale[j] / scale[l]);
      pa[i][j] = v;
    }
  }
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) {
      double v = 0.0;
      for (int l = 0; l < N; ++l)
        v += pa[i][l] * proj[l][j];
      uncontrollable[i][j] = v;
    }
  }
  const double rho = detail::dense::small_spectral_radius<N>(uncontrollable);
  return std::isfinite(rho) && rho < 1.0 - margin;
}

/// Solves the DARE for the stabilizing P. See the file comment for the checks; the result's
/// status says which one failed.
template <int N, int M>
DareResult<N> solve_dare(const Eigen::Matrix<double, N, N>& a, const Eigen::Matrix<double, N, M>& b,
                         const Eigen::Matrix<double, N, N>& q, const Eigen::Matrix<double, M, M>& r,
                         const DareOptions& options = {}) noexcept {
  // The arithmetic is on plain fixed-size arrays (math/detail/small_dense.hpp): the same
  // operations as with Eigen's matrices, at a fraction of the compile time.
  using detail::dense::SmallMat;
  namespace dense = detail::dense;
  using MatN = SmallMat<N, N>;
  using MatM = SmallMat<M, M>;
  DareResult<N> out;
  out.p.setConstant(std::numeric_limits<double>::quiet_NaN());
  auto fail = [&out](DareStatus s, const char* why) {
    out.status = s;
    out.message = why;
    return out;
  };
  if (options.max_iterations < 1 || !(options.tolerance > 0.0) ||
      !(options.tolerance <= kDareMaxTolerance)) {
    return fail(DareStatus::kInvalidInput,
                "options: max_iterations >= 1 and tolerance in (0, 1e-3] needed");
  }
  const MatN am = dense::small_from<N, N>(a);
  const SmallMat<N, M> bm = dense::small_from<N, M>(b);
  const MatN qm = dense::small_from<N, N>(q);
  const MatM rm = dense::small_from<M, M>(r);
  if (!dense::small_all_finite(am) || !dense::small_all_finite(bm) ||
      !dense::small_all_finite(qm) || !dense::small_all_finite(rm)) {
    return fail(DareStatus::kInvalidInput, "A, B, Q or R has a non-finite entry");
  }
  const MatN at = dense::small_transpose(am);
  const SmallMat<M, N> bt = dense::small_transpose(bm);
  const double rn = dense::small_norm(rm);
  if (dense::small_norm(rm - dense::small_transpose(rm)) > 1e-12 * rn) {
    return fail(DareStatus::kInvalidInput, "R is not symmetric");
  }
  MatM r_chol;
  bool r_diagonal_positive = true;
  for (int i = 0; i < M; ++i)
    r_diagonal_positive = r_diagonal_positive && rm(i, i) > 0.0;
  if (!dense::small_cholesky(rm, r_chol) || !r_diagonal_positive) {
    return fail(DareStatus::kInvalidInput, "R is not positive definite");
  }
  const double qn = dense::small_norm(qm);
  if (dense::small_norm(qm - dense::small_transpose(qm)) > 1e-12 * qn) {
    return fail(DareStatus::kInvalidInput, "Q is not symmetric");
  }
  MatN q_work = qm;
  if (!(dense::small_symmetric_min_eigenvalue<N>(q_work.v) >= -1e-12 * qn)) {
    return fail(DareStatus::kInvalidInput, "Q is not positive semidefinite");
  }
  if (!is_stabilizable<N, M>(a, b)) {
    return fail(DareStatus::kNotStabilizable,
                "(A, B) has an uncontrollable mode with |lambda| >= 1");
  }
  if (!is_stabilizable<N, N>(a.transpose(), q)) {
    return fail(DareStatus::kNotDetectable, "(A, Q) has an unobservable mode with |lambda| >= 1");
  }

  // Doubling: A_{k+1} = A_k W^-1 A_k, G_{k+1} = G_k + A_k W^-1 G_k A_k', H_{k+1} = H_k + A_k' H_k
  // W^-1 A_k with W = I + G_k H_k; H_k increases monotonically to P.
  const MatN identity = dense::small_identity<N>();
  MatN ak = am;
  MatN gk = bm * dense::small_cholesky_solve(r_chol, bt);
  MatN hk = qm;
  bool converged = false;
  int it = 0;
  while (it < options.max_iterations) {
    ++it;
    // W^-1 [A_k, G_k] by one LU factorization (partial pivoting) of W.
    MatN lu = identity + gk * hk;
    double rhs[N][2 * N];
    int perm[N];
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < N; ++j) {
        rhs[i][j] = ak(i, j);
        rhs[i][N + j] = gk(i, j);
      }
    }
    dense::small_lu<N>(lu.v, perm);
    dense::small_lu_solve<N, 2 * N>(lu.v, perm, rhs);
    MatN w_a, w_g;
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < N; ++j) {
        w_a(i, j) = rhs[i][j];
        w_g(i, j) = rhs[i][N + j];
      }
    }
    const MatN ak_t = dense::small_transpose(ak);
    const MatN h_next = hk + ak_t * hk * w_a;
    const MatN g_next = gk + ak * w_g * ak_t;
    ak = ak * w_a;
    if (!dense::small_all_finite(h_next) || !dense::small_all_finite(g_next) ||
        !dense::small_all_finite(ak)) {
      return fail(DareStatus::kNumericalFailure, "non-finite value in the doubling iteration");
    }
    const double change = dense::small_norm(h_next - hk);
    hk = dense::small_symmetric_part(h_next);
    gk = dense::small_symmetric_part(g_next);
    if (change <= options.tolerance * dense::small_norm(hk)) {
      converged = true;
      break;
    }
  }
  // Doubling works with W = I + G H, whose condition grows like 1 / R (the paper's R = 1e-8 gives
  // cond(W) ~ 1e8), so the iterate is accurate to ~1e-10 only. Newton steps on the residual
  // (Hewer 1971) restore full accuracy: with A_c from the current P, solve the Stein equation
  // A_c' dP A_c - dP = -Res(P) (Kronecker form, N^2 x N^2) and keep dP while it helps.
  // Res(P) = A'PA + Q - A'PB K - P with K = (R + B'PB)^-1 B'PA; a non-positive R + B'PB (not
  // possible for R > 0 and P >= 0 but for rounding) makes it NaN.
  auto residual_of = [&](const MatN& p, SmallMat<M, N>& k) {
    const SmallMat<M, N> btp = bt * p;
    MatM s_chol;
    if (!dense::small_cholesky(rm + btp * bm, s_chol)) {
      for (int i = 0; i < M; ++i)
        for (int j = 0; j < N; ++j)
          k(i, j) = std::numeric_limits<double>::quiet_NaN();
    } else {
      k = dense::small_cholesky_solve(s_chol, btp * am);
    }
    const MatN atp = at * p;
    return MatN(atp * am + qm - atp * bm * k - p);
  };
  SmallMat<M, N> k;
  MatN res = residual_of(hk, k);
  for (int newton = 0; newton < 3 && converged; ++newton) {
    const MatN ac = am - bm * k;
    // vec(dP) (column-major) solves (I - A_c' (x) A_c') vec(dP) = vec(Res): block (i, j) of the
    // Kronecker product is A_c(j, i) A_c'.
    double stein[N * N][N * N], dp[N * N][1];
    int perm[N * N];
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j)
        for (int r2 = 0; r2 < N; ++r2)
          for (int c2 = 0; c2 < N; ++c2)
            stein[i * N + r2][j * N + c2] =
                (i * N + r2 == j * N + c2 ? 1.0 : 0.0) - ac(j, i) * ac(c2, r2);
    for (int i = 0; i < N * N; ++i)
      dp[i][0] = res(i % N, i / N);
    dense::small_lu<N * N>(stein, perm);
    dense::small_lu_solve<N * N, 1>(stein, perm, dp);
    MatN p_new = hk;
    for (int i = 0; i < N * N; ++i)
      p_new(i % N, i / N) += dp[i][0];
    p_new = dense::small_symmetric_part(p_new);
    SmallMat<M, N> k_new;
    const MatN res_new = residual_of(p_new, k_new);
    if (!dense::small_all_finite(res_new) ||
        !(dense::small_norm(res_new) < dense::small_norm(res))) {
      break;
    }
    hk = p_new;
    k = k_new;
    res = res_new;
  }
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      out.p(i, j) = hk(i, j);
  out.iterations = it;
  out.residual =
      dense::small_norm(res) / std::max(dense::small_norm(hk), std::numeric_limits<double>::min());
  MatN closed_loop = am - bm * k;
  out.spectral_radius = dense::small_spectral_radius<N>(closed_loop.v);
  if (!std::isfinite(out.residual) || !std::isfinite(out.spectral_radius)) {
    out.p.setConstant(std::numeric_limits<double>::quiet_NaN());
    return fail(DareStatus::kNumericalFailure, "non-finite residual or closed-loop spectrum");
  }
  if (!converged) {
    out.status = DareStatus::kIterationLimit;
    out.message = "iteration limit reached before the tolerance";
    return out;
  }
  if (!(out.residual <= kDareMaxResidual)) {
    // The doubling "converged" to something that is not a solution: the weights are too far
    // apart for double precision (e.g. R = 1e-60 next to Q = 1e2 gives a relative residual ~1).
    out.p.setConstant(std::numeric_limits<double>::quiet_NaN());
    return fail(DareStatus::kNumericalFailure,
                "relative residual above 1e-6: the weights are too far apart for double "
                "precision");
  }
  if (out.spectral_radius >= 1.0) {
    out.p.setConstant(std::numeric_limits<double>::quiet_NaN());
    return fail(DareStatus::kNumericalFailure, "converged P does not stabilize the closed loop");
  }
  out.status = DareStatus::kConverged;
  out.message = "converged";
  return out;
}

#ifdef MCPC_SEPARATE_COMPILATION
// Compiled once in mcpc::core_compiled (math/detail/dare_impl.hpp): the planner's size.
extern template DareResult<3> solve_dare<3, 1>(const Eigen::Matrix<double, 3, 3>&,
                                               const Eigen::Matrix<double, 3, 1>&,
                                               const Eigen::Matrix<double, 3, 3>&,
                                               const Eigen::Matrix<double, 1, 1>&,
                                               const DareOptions&) noexcept;
#endif

}  // namespace mcpc
