// Non-negative least squares for the wrench projection (eq. 9) and distribution (eq. 13):
//
//     min_x  ||A x - b||^2 + eps ||x||^2    s.t.  x >= 0
//
// made for the shape of these problems: few rows (6, or 6 plus some penalty rows) and tens to a
// few hundred columns. Two algorithms share one workspace:
//
// * eps == 0: Lawson-Hanson active set. The passive columns are kept as a thin QR factorization
//   A_P = Q R (Q: rows x k, k <= rows) that is updated when a column enters (Gram-Schmidt with
//   one re-orthogonalization) or leaves (Givens rotations), never recomputed. A column that is
//   zero or (numerically) in the span of the passive columns is never admitted, so dependent
//   columns - friction ridges with mu = 0, collinear polygon vertices - cannot break the factor.
//
// * eps > 0 (the regularized mode, which spreads force over all vertices instead of loading a few
//   polygon corners): the Woodbury / push-through identity
//       (eps I + A_P^T A_P)^-1 A_P^T b = A_P^T (eps I + A_P A_P^T)^-1 b
//   turns each passive-set solve into one with the rows x rows matrix M_P = eps I + A_P A_P^T.
//   With y = M_P^-1 b the solution is x = max(0, A^T y) and the residual b - A x = eps y, so the
//   optimality conditions depend on the small vector y alone. The solver is a semismooth Newton
//   method on the strongly convex dual phi(y) = eps/2 |y|^2 + 1/2 |max(0, A^T y)|^2 - b^T y,
//   whose Newton step for passive set P = {j : a_j^T y > 0} is exactly y = M_P^-1 b; all columns
//   whose sign changes are swapped at once and an Armijo line search on phi makes it globally
//   convergent. M_P is updated by one rank-one term per column that enters or leaves; at 6 rows a
//   fresh 6x6 Cholesky (~70 flops) costs no more than a rank-one update of the factor, so the
//   factor is recomputed from the updated M_P. With more rows (penalty rows of the wrench
//   layer) the sparsity of the columns is used: two dense row runs per column, and an envelope
//   Cholesky that has no fill-in when the dense rows come last. x = A^T y is refined (iterative
//   refinement of the primal passive system) when |y| is large enough to cost accuracy.
//   eps < 1e-10 max_j |a_j|^2 is below what the dual resolves in double precision and is
//   treated as 0 (Lawson-Hanson); the KKT residual then differs by eps x only.
//
// Both keep the passive set of the last solve for a warm start (consecutive control cycles
// change little). Capacity is fixed at construction; solve() is noexcept and allocates nothing.
#pragma once

#include "mcpc/abi.hpp"

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

namespace mcpc::contact {

/// Capacity and limits of an NnlsSolver. Validated at construction.
struct NnlsParams {
  int max_rows = 6;        ///< Largest number of rows of A (6 for a wrench; more with penalties).
  int max_cols = 512;      ///< Largest number of columns of A (friction pyramid ridges).
  int max_iterations = 0;  ///< Iteration cap per solve; 0 selects 3 * cols + 20.
};

enum class NnlsStatus {
  kConverged,       ///< KKT conditions hold to rounding.
  kIterationLimit,  ///< Cap reached; the best feasible x found is returned.
  kInvalidInput,    ///< Sizes beyond capacity, non-finite A or b, or eps < 0; x = 0.
};

const char* to_string(NnlsStatus status) noexcept;

struct NnlsResult {
  NnlsStatus status = NnlsStatus::kInvalidInput;
  int iterations = 0;      ///< Outer iterations (Lawson-Hanson) or Newton steps (eps > 0).
  int passive = 0;         ///< Number of strictly positive entries of x.
  double objective = 0.0;  ///< ||A x - b||^2 + eps ||x||^2 at the returned x.
  bool warm_started = false;
};

/// Workspace and solver for min ||A x - b||^2 + eps ||x||^2, x >= 0. One instance per use (its
/// warm start remembers the previous passive set). Not thread safe; copyable.
class NnlsSolver {
 public:
  /// Throws std::invalid_argument naming the field if a capacity is < 1 or the cap < 0.
  explicit NnlsSolver(const NnlsParams& params = {});

  /// Solves the problem for A (rows x cols) and b (rows). eps >= 0 selects the algorithm (see
  /// the file comment). With warm_start the previous passive set is the starting guess when the
  /// column count is unchanged (otherwise it starts cold). noexcept and allocation-free as long as
  /// `a` and `b` bind to Eigen::Ref without a temporary (plain matrices, blocks, maps).
  NnlsResult solve(const Eigen::Ref<const Eigen::MatrixXd>& a,
                   const Eigen::Ref<const Eigen::VectorXd>& b, double eps = 0.0,
                   bool warm_start = true) noexcept;

  /// The solution of the last solve (size cols).
  Eigen::Ref<const Eigen::VectorXd> x() const noexcept { return x_.head(cols_); }

  /// Forget the passive set (the next solve starts cold).
  void reset_warm_start() noexcept { warm_cols_ = -1; }

  const NnlsParams& params() const noexcept { return params_; }

 private:
  using MatRef = Eigen::Ref<const Eigen::MatrixXd>;
  using VecRef = Eigen::Ref<const Eigen::VectorXd>;

  NnlsResult solve_lawson_hanson(const MatRef& a, const VecRef& b, bool warm) noexcept;
  NnlsResult solve_regularized(const MatRef& a, const VecRef& b, double eps, bool warm) noexcept;

  // Lawson-Hanson helpers (thin QR of the passive columns).
  bool qr_append(const MatRef& a, int col) noexcept;
  void qr_remove(int position) noexcept;
  void qr_solve(const VecRef& b) noexcept;  // z_ of the passive columns

  // Regularized helpers (N = compile-time row count, 0 = dynamic).
  template <int N>
  NnlsResult solve_regularized_impl(const MatRef& a, const VecRef& b, double eps,
                                    bool warm) noexcept;
  template <int N>
  double refine_impl(const MatRef& a, const VecRef& b, double eps, double max_ratio) noexcept;
  void factor() noexcept;                                             // l_ = chol(M)
  void solve_in_place(Eigen::Ref<Eigen::VectorXd> v) const noexcept;  // v = M^-1 v
  int max_iterations(int cols) const noexcept;

  NnlsParams params_;
  int rows_ = 0;
  int cols_ = 0;
  int warm_cols_ = -1;
  double a_max2_ = 0.0;  // largest squared column norm of the current A  // column count the stored
                         // passive set belongs to; -1: none

  Eigen::VectorXd x_;       // solution (max_cols)
  Eigen::VectorXd z_;       // passive LS solution, indexed like x (max_cols)
  Eigen::VectorXd grad_;    // A^T r or A^T y (max_cols)
  Eigen::VectorXd s_step_;  // A^T y_full (max_cols)
  Eigen::VectorXd best_x_;  // best feasible point seen (max_cols)
  Eigen::VectorXd col_norm_;
  std::vector<unsigned char> passive_;   // membership flags (max_cols)
  std::vector<unsigned char> rejected_;  // LH: dependent columns skipped until P changes
  std::vector<int> order_;               // LH: passive columns in QR order
  std::vector<int> runs_;                // regularized, dynamic rows: 2 non-zero row runs / column

  Eigen::MatrixXd q_;  // LH: rows x k orthonormal basis (max_rows^2)
  Eigen::MatrixXd r_;  // LH: k x k upper triangular (max_rows^2)
  Eigen::VectorXd qtb_;
  Eigen::VectorXd resid_;  // rows

  Eigen::MatrixXd m_;  // regularized: Gram matrix eps I + A_P A_P^T (lower triangle)
  Eigen::MatrixXd l_;  // its Cholesky factor
  Eigen::VectorXd y_;  // current dual point
  Eigen::VectorXd y_full_;
  Eigen::VectorXd dir_;
  Eigen::VectorXd tmp_;
  int k_ = 0;  // LH: number of passive columns in the QR
};

}  // namespace mcpc::contact
