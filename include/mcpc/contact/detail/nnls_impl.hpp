// Definitions of NnlsSolver (nnls.hpp): one translation unit of mcpc::core_compiled, or inline in
// the header-only mode. The shared constants and helpers, the constructor and the small members
// are here; the solver's stages are the parts included at the end, each in its own file:
//
//   nnls_impl_scaling.hpp        entry and scaling: input checks, column norms, powers of two,
//                                the dominant-eps closed form, the first stage, the conclusion
//   nnls_impl_certificate.hpp    the KKT check, in working units and in the caller's units
//   nnls_impl_stacked.hpp        the stable fallback: Lawson-Hanson on [A; sqrt(eps) I]
//   nnls_impl_lawson_hanson.hpp  eps = 0: Lawson-Hanson on a thin QR of the passive columns
//   nnls_impl_newton.hpp         eps > 0: semismooth Newton on the rows-dimensional dual
//
// The parts are not impl headers of their own (the core_tus glob of CMakeLists.txt matches
// *_impl.hpp, not *_impl_<part>.hpp): they are compiled here, once, and refuse to be included
// from anywhere else.
#pragma once
#include "mcpc/config/params.hpp"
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
// The check accepts half the guaranteed tolerance: its own rounding, at most
// (rows + cols + 2) u <= 9.4e-13 within the capacity limits, then cannot carry the true error of
// an accepted x past kNnlsKktTolerance.
constexpr double kAcceptTol = 0.5 * kNnlsKktTolerance;
constexpr double kUnitRoundoff = 0x1p-53;

// The condition f(x) <= (1 + tol) |b|^2 (never worse than x = 0) for the true f, from the
// computed objective and a bound gamma_s of the rounding of the computed residual: the true |r|
// is within gamma_s of the computed one, so the true f is at most (sqrt(f) + gamma_s)^2 (to a
// relative 4u). Without the margin a solve whose x are huge and cancel (s >> |b| / u) passed with
// a computed residual of rounding noise while the true f was 1e209 |b|^2 (fuzz_nnls).
MCPC_INLINE bool not_worse_than_zero(double objective, double gamma_s, double b2) {
  const double bound = std::sqrt(objective) + gamma_s;
  return bound * bound * (1.0 + 4.0 * kUnitRoundoff) <= b2 * (1.0 + kNnlsKktTolerance);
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

MCPC_COLD MCPC_INLINE void NnlsParams::validate() const {
  param::int_in("NnlsParams", "max_rows", max_rows, 1, kNnlsMaxRowsLimit);
  param::int_in("NnlsParams", "max_cols", max_cols, 1, kNnlsMaxColsLimit);
  param::int_at_least("NnlsParams", "max_iterations", max_iterations, 0);
}

MCPC_INLINE NnlsSolver::NnlsSolver(const NnlsParams& params) : params_(params) {
  params.validate();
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
  // The hot buffers first, the large ones of the rare paths last (the order of main's solver).
  lh_.resize(m, n);
  resid_ = Eigen::VectorXd::Zero(m);
  newton_.resize(m, n);
  scaling_.resize(m, n);
  stacked_.resize(m, n);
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

}  // namespace mcpc::contact

#define MCPC_CONTACT_NNLS_IMPL_PARTS

// Entry and scaling (solve, solve_transposed, conclude).
#include "mcpc/contact/detail/nnls_impl_scaling.hpp"

// Certificate (check, check_caller).
#include "mcpc/contact/detail/nnls_impl_certificate.hpp"

// Stacked fallback (solve_stacked).
#include "mcpc/contact/detail/nnls_impl_stacked.hpp"

// Lawson-Hanson (solve_lawson_hanson).
#include "mcpc/contact/detail/nnls_impl_lawson_hanson.hpp"

// Newton (solve_regularized).
#include "mcpc/contact/detail/nnls_impl_newton.hpp"

#undef MCPC_CONTACT_NNLS_IMPL_PARTS
