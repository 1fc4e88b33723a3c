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
#include <complex>
#include <limits>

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

/// Spectral radius max |lambda_i(M)|.
template <typename Derived>
double spectral_radius(const Eigen::MatrixBase<Derived>& m) noexcept {
  using Plain = typename Derived::PlainObject;
  Eigen::EigenSolver<Plain> es(m.eval(), false);
  if (es.info() != Eigen::Success) return std::numeric_limits<double>::quiet_NaN();
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

/// True when every mode of A that (A, B) cannot reach has |lambda| < 1 - margin.
/// Kalman decomposition: the controllable subspace is the range of [B, AB, ..., A^{N-1} B] (rank
/// from its SVD, relative threshold rank_tol); with U_u an orthonormal basis of its complement,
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
  Eigen::Matrix<double, N, N * M> krylov;
  Eigen::Matrix<double, N, N * M> krylov_abs;
  Eigen::Matrix<double, N, M> block = b;
  Eigen::Matrix<double, N, M> block_abs = b.cwiseAbs();
  const Eigen::Matrix<double, N, N> a_abs = a.cwiseAbs();
  for (int i = 0; i < N; ++i) {
    krylov.template middleCols<M>(i * M) = block;
    krylov_abs.template middleCols<M>(i * M) = block_abs;
    block = a * block;
    block_abs = a_abs * block_abs;
  }
  Eigen::Matrix<double, N, 1> scale;  // state i is measured in units of scale(i)
  for (int i = 0; i < N; ++i) {
    const double s = krylov_abs.row(i).stableNorm();
    scale(i) = (s > 0.0 && std::isfinite(s)) ? s : 1.0;
  }
  krylov = scale.cwiseInverse().asDiagonal() * krylov;
  const Eigen::Matrix<double, N, N> a_scaled =
      scale.cwiseInverse().asDiagonal() * a * scale.asDiagonal();
  Eigen::JacobiSVD<Eigen::Matrix<double, N, N * M>> svd(krylov, Eigen::ComputeFullU);
  const auto& s = svd.singularValues();
  const double smax = s.size() > 0 ? s(0) : 0.0;
  Eigen::Matrix<double, N, N> proj = Eigen::Matrix<double, N, N>::Identity();
  for (int i = 0; i < s.size(); ++i) {
    if (smax > 0.0 && s(i) > rank_tol * smax) {
      proj -= svd.matrixU().col(i) * svd.matrixU().col(i).transpose();
    }
  }
  const double rho = spectral_radius(proj * a_scaled * proj);
  return std::isfinite(rho) && rho < 1.0 - margin;
}

/// Solves the DARE for the stabilizing P. See the file comment for the checks; the result's
/// status says which one failed.
template <int N, int M>
DareResult<N> solve_dare(const Eigen::Matrix<double, N, N>& a, const Eigen::Matrix<double, N, M>& b,
                         const Eigen::Matrix<double, N, N>& q, const Eigen::Matrix<double, M, M>& r,
                         const DareOptions& options = {}) noexcept {
  using MatN = Eigen::Matrix<double, N, N>;
  using MatM = Eigen::Matrix<double, M, M>;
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
  if (!a.allFinite() || !b.allFinite() || !q.allFinite() || !r.allFinite()) {
    return fail(DareStatus::kInvalidInput, "A, B, Q or R has a non-finite entry");
  }
  const double rn = r.norm();
  if ((r - r.transpose()).norm() > 1e-12 * rn) {
    return fail(DareStatus::kInvalidInput, "R is not symmetric");
  }
  Eigen::LLT<MatM> r_llt(r);
  if (r_llt.info() != Eigen::Success || !(r.diagonal().minCoeff() > 0.0)) {
    return fail(DareStatus::kInvalidInput, "R is not positive definite");
  }
  const double qn = q.norm();
  if ((q - q.transpose()).norm() > 1e-12 * qn) {
    return fail(DareStatus::kInvalidInput, "Q is not symmetric");
  }
  Eigen::SelfAdjointEigenSolver<MatN> q_eig(q, Eigen::EigenvaluesOnly);
  if (q_eig.info() != Eigen::Success || q_eig.eigenvalues().minCoeff() < -1e-12 * qn) {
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
  MatN ak = a;
  MatN gk = b * r_llt.solve(b.transpose());
  MatN hk = q;
  bool converged = false;
  int it = 0;
  while (it < options.max_iterations) {
    ++it;
    const MatN w = MatN::Identity() + gk * hk;
    Eigen::PartialPivLU<MatN> lu(w);
    const MatN w_a = lu.solve(ak);
    const MatN w_g = lu.solve(gk);
    const MatN h_next = hk + ak.transpose() * hk * w_a;
    const MatN g_next = gk + ak * w_g * ak.transpose();
    ak = (ak * w_a).eval();
    if (!h_next.allFinite() || !g_next.allFinite() || !ak.allFinite()) {
      return fail(DareStatus::kNumericalFailure, "non-finite value in the doubling iteration");
    }
    const double change = (h_next - hk).norm();
    hk = 0.5 * (h_next + h_next.transpose());
    gk = 0.5 * (g_next + g_next.transpose());
    if (change <= options.tolerance * hk.norm()) {
      converged = true;
      break;
    }
  }
  // Doubling works with W = I + G H, whose condition grows like 1 / R (the paper's R = 1e-8 gives
  // cond(W) ~ 1e8), so the iterate is accurate to ~1e-10 only. Newton steps on the residual
  // (Hewer 1971) restore full accuracy: with A_c from the current P, solve the Stein equation
  // A_c' dP A_c - dP = -Res(P) (Kronecker form, N^2 x N^2) and keep dP while it helps.
  auto residual_of = [&](const MatN& p, Eigen::Matrix<double, M, N>& k) {
    const MatM s = r + b.transpose() * p * b;
    k = s.llt().solve(b.transpose() * p * a);
    return MatN(a.transpose() * p * a + q - a.transpose() * p * b * k - p);
  };
  Eigen::Matrix<double, M, N> k;
  MatN res = residual_of(hk, k);
  for (int newton = 0; newton < 3 && converged; ++newton) {
    const MatN ac = a - b * k;
    Eigen::Matrix<double, N * N, N * N> stein;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j)
        stein.template block<N, N>(i * N, j * N) = ac(j, i) * ac.transpose();
    stein = Eigen::Matrix<double, N * N, N * N>::Identity() - stein;
    Eigen::Matrix<double, N * N, 1> rhs =
        Eigen::Map<const Eigen::Matrix<double, N * N, 1>>(res.data());
    const Eigen::Matrix<double, N * N, 1> dp_vec = stein.partialPivLu().solve(rhs);
    MatN p_new = hk + Eigen::Map<const MatN>(dp_vec.data());
    p_new = 0.5 * (p_new + p_new.transpose()).eval();
    Eigen::Matrix<double, M, N> k_new;
    const MatN res_new = residual_of(p_new, k_new);
    if (!res_new.allFinite() || !(res_new.norm() < res.norm())) break;
    hk = p_new;
    k = k_new;
    res = res_new;
  }
  out.p = hk;
  out.iterations = it;
  out.residual = res.norm() / std::max(hk.norm(), std::numeric_limits<double>::min());
  out.spectral_radius = spectral_radius(a - b * k);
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
