// Non-negative least squares for the wrench projection (eq. 9) and distribution (eq. 13):
//
//     min_x  f(x) = ||A x - b||^2 + eps ||x||^2    s.t.  x >= 0
//
// made for the shape of these problems: few rows (6, or 6 plus some penalty rows) and tens to a
// few hundred columns.
//
// What kConverged means (the guarantee). With G = A^T (A x - b) + eps x (half the gradient of f),
// n_j = sqrt(|a_j|^2 + eps) (the norm of column j of the stacked matrix [A; sqrt(eps) I]) and the
// problem scale s = |b| + sum_j n_j x_j, the returned x satisfies
//
//     x >= 0,   G_j >= -tol n_j s  for every j,   |G_j| <= tol n_j s  where x_j > 0,
//     and f(x) <= (1 + tol) |b|^2 (never worse than x = 0),
//
// with tol = kNnlsKktTolerance = 1e-10, all of it in the caller's units (the problem that was
// asked, not a scaled copy), and f(x) is finite (at most DBL_MAX). The last condition is tested
// with the rounding bound of the computed residual added (gamma s, gamma = (rows + cols + 2) u),
// so it holds for the true f(x): x whose huge entries cancel (s > ~1e14 |b|), where f(x) is
// rounding noise of size (u s)^2, cannot pass it. NnlsResult::kkt_error is the
// measured max_j violation_j / (n_j s). The conditions are evaluated after every solve (one
// A^T r); a solve that cannot meet them returns kInaccurate or kIterationLimit, and one whose x or
// f(x) is beyond the double range kOutOfRange, never kConverged. Why 1e-10:
// the check itself is evaluated in double and carries a relative error of at most
// (rows + cols + 2) u (u = 2^-53; <= 9.4e-13 within the capacity limits below), and the returned
// x of a backward-stable solve has a KKT error of a few u; the check accepts <= tol / 2 and so
// guarantees <= tol with a margin of 50 over its own error. Consequence for the objective (convex
// f, grad f = 2 G): f(x) - f* <= 2 tol s (s + s*), s* the scale of a minimizer; tight when the
// problem is well conditioned (s ~ |b|), weak when huge cancelling x are needed (s >> |b|, an
// almost rank-deficient A with eps ~ 0), where the minimizer is ill-determined anyway.
//
// Algorithms (all on data scaled by powers of two when |A| or |b| is far from 1, so nothing
// overflows or underflows; exact, and undone on return):
//
// * Range: one power of two for all of A cannot keep every column in range when column norms
//   span more than ~2^200 (a column below 2^-200 of the largest, with eps too small to lift it:
//   its squared norm and its gradient underflow in the working units). The KKT conditions would
//   then be checked on another problem than the one asked, so whenever such a column exists, or
//   scaling back rounds entries of x to subnormals, the returned x is certified again in the
//   caller's units with a per-column power-of-two scaling (no squared quantity leaves the double
//   range; same rounding bound as the working check). The solver cannot use columns that small
//   relative to the others: a problem that needs them gets kInaccurate, not a wrong kConverged.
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
//   whose sign changes are swapped at once and a line search on phi makes it globally
//   convergent (the full step if Armijo accepts it, else the exact minimizer along the direction,
//   then halving). M_P is updated by one rank-one term per column that enters or leaves; at 6 rows
//   a fresh 6x6 Cholesky (~70 flops) costs no more than a rank-one update of the factor, so the
//   factor is recomputed from the updated M_P. With more rows (penalty rows of the wrench
//   layer) the sparsity of the columns is used: two dense row runs per column, and an envelope
//   Cholesky that has no fill-in when the dense rows come last. x = A^T y is refined (iterative
//   refinement of the primal passive system) when |y| is large enough to cost accuracy.
//   M_P has condition number up to ~ max |a_j|^2 / eps, so this is the fast path, not the only
//   one:
//   - eps < 1e-10 max_j |a_j|^2: Lawson-Hanson (eps = 0) first; its x is kept only if the
//     regularization is negligible at the scale of b (eps x_j <= tol n_j |b| / 4 on the support)
//     and the KKT check of the eps problem passes. Otherwise (and whenever the Newton method
//     fails the check) the stable fallback runs.
//   - Stable fallback: Lawson-Hanson on the stacked problem [A; sqrt(eps) I] x ~ [b; 0] (full
//     column rank, so every passive set is admissible), warm-started from the support found so
//     far. Each passive least-squares solve is the minimum-norm solution of
//     [A_P, sqrt(eps) I] [x; t] = b through a Householder QR with column pivoting of its transpose
//     after sorting the rows by decreasing norm (Powell-Reid / Cox-Higham: row-wise backward
//     stable, so columns of A of very different norms are each solved to their own accuracy).
//     O((k + rows) rows^2) per step; used only when the fast path cannot certify its answer.
//   - eps > 2^60 max_j |a_j|^2 (the regularization dominates by 18 decades): x = max(0, A^T b) /
//     eps, exact to rounding (its KKT error is <= cols max|a_j|^2 / eps < 1e-16) while every
//     entry is in the normal range; an entry that underflows (a tiny b against a huge eps) is
//     certified as returned, in the caller's units, and is kInaccurate when it cannot be.
//
// Warm start across a change of the columns: set_warm_start(x) seeds the next solve with the
// support of x (the contact layer maps the previous solution onto a new contact layout).
//
// Kernels: the 6-row problems (a plain wrench) run their O(cols) passes - column norms, Gram
// matrix, A^T y, the support and the certificate's residual - through AVX2 + FMA forms when the
// CPU has them (detected at construction; NnlsParams::simd = false keeps the portable forms, for
// results that are bit-identical on every x86-64 CPU). The library itself is compiled for the
// baseline instruction set (detail/nnls_kernels.hpp).
//
// Both fast paths keep the passive set of the last solve for a warm start (consecutive control
// cycles change little). Capacity is fixed at construction; solve() is noexcept and allocates
// nothing.
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include <Eigen/Dense>
#include <cstdint>
#include <vector>

namespace mcpc::contact {

/// Upper limits of NnlsParams (workspace is O(max_rows x (max_cols + max_rows)) doubles).
inline constexpr int kNnlsMaxRowsLimit = 256;
inline constexpr int kNnlsMaxColsLimit = 8192;

/// Capacity and limits of an NnlsSolver. Validated at construction.
struct NnlsParams {
  int max_rows = 6;        ///< Largest number of rows of A, in [1, 256] (6 for a wrench).
  int max_cols = 512;      ///< Largest number of columns of A, in [1, 8192] (pyramid ridges).
  int max_iterations = 0;  ///< Cap per stage (a solve runs at most two); 0: 3 cols + 20.
  /// 6-row problems: use the AVX2 + FMA kernels when the CPU has them (x86-64, detected at
  /// construction; about twice as fast on the Gram matrix). false: the portable kernels only,
  /// whose rounding is the same on every CPU (bit-identical results across machines).
  bool simd = true;

  /// Throws std::invalid_argument ("NnlsParams.<field> = <value>: must be <rule>").
  void validate() const;
};

/// Relative tolerance of the KKT conditions that kConverged guarantees (see the file comment).
inline constexpr double kNnlsKktTolerance = 1e-10;

enum class NnlsStatus {
  kConverged,       ///< x meets the KKT conditions to kNnlsKktTolerance (see the file comment).
  kInaccurate,      ///< No solver stage could certify the KKT conditions in the caller's units
                    ///< (precision exhausted, or columns too small relative to the others, see
                    ///< Range above): the best feasible x found is returned.
  kIterationLimit,  ///< Cap reached; the best feasible x found is returned.
  kInvalidInput,    ///< Sizes beyond capacity, non-finite A or b, or eps < 0 or inf; x = 0.
  /// Not representable in double in the caller's units: the minimizer is beyond DBL_MAX (x = 0
  /// is returned, with objective |b|^2), or the objective at the returned x is (objective = inf,
  /// e.g. |b| > 1.3e154 with a residual of that size). Takes precedence over the other statuses.
  kOutOfRange,
};

const char* to_string(NnlsStatus status) noexcept;

struct NnlsResult {
  NnlsStatus status = NnlsStatus::kInvalidInput;
  int iterations = 0;  ///< All stages: Lawson-Hanson steps and Newton steps.
  int passive = 0;     ///< Number of strictly positive entries of x.
  /// ||A x - b||^2 + eps ||x||^2 at the returned x (inf if > DBL_MAX: then kOutOfRange).
  double objective = 0.0;
  /// max_j violation_j / (n_j s) (file comment), measured or bounded from above; 0 if s = 0.
  double kkt_error = 0.0;
  bool warm_started = false;
  bool fallback = false;  ///< The stable fallback ran (the fast path could not certify x).
  /// solve_transposed: the Newton method ran on the rows of A and certified x there (no column
  /// copy of A was made).
  bool by_rows = false;
};

/// Workspace and solver for min ||A x - b||^2 + eps ||x||^2, x >= 0. One instance per use (its
/// warm start remembers the previous passive set). Not thread safe; copyable.
class NnlsSolver {
 public:
  /// Throws std::invalid_argument naming the field if a capacity is outside its range or the cap
  /// is < 0.
  explicit NnlsSolver(const NnlsParams& params = {});

  /// Solves the problem for A (rows x cols) and b (rows), eps >= 0 finite (see the file comment
  /// for the algorithms and the guarantee of kConverged). With warm_start the previous passive
  /// set is the starting guess when the column count is unchanged (otherwise it starts cold).
  /// noexcept and allocation-free as long as `a` and `b` bind to Eigen::Ref without a temporary
  /// (plain matrices, blocks, maps).
  NnlsResult solve(const Eigen::Ref<const Eigen::MatrixXd>& a,
                   const Eigen::Ref<const Eigen::VectorXd>& b, double eps = 0.0,
                   bool warm_start = true) noexcept;

  /// The same problem with A given by its transpose: `at` is cols x rows (A^T), so each row of A
  /// is contiguous. For a plain wrench (6 rows) in the regularized regime (the wrench layer's
  /// default) the Newton method then works on the rows: the column norms and A^T y are vertical
  /// sums of four columns at a time instead of horizontal ones per column (about 20 % of a warm
  /// 6 x 96 solve). Other shapes and regimes, and a solve the Newton method cannot certify, go
  /// through a column copy of A and solve(), with the same guarantee. The same conditions as
  /// solve() for noexcept and allocation-free operation.
  NnlsResult solve_transposed(const Eigen::Ref<const Eigen::MatrixXd>& at,
                              const Eigen::Ref<const Eigen::VectorXd>& b, double eps = 0.0,
                              bool warm_start = true) noexcept;

  /// The solution of the last solve (size cols).
  Eigen::Ref<const Eigen::VectorXd> x() const noexcept { return x_.head(cols_); }

  /// Forget the passive set (the next solve starts cold).
  void reset_warm_start() noexcept { warm_cols_ = -1; }

  /// The next solve with warm_start and x.size() columns starts from the support of x (x_j > 0:
  /// passive), as if the previous solve had returned x: a warm start carried across a change of
  /// the columns (a contact switch maps the old solution onto the new layout). Entries beyond
  /// max_cols are ignored. The solution itself is not changed by a seed, only the path to it.
  void set_warm_start(const Eigen::Ref<const Eigen::VectorXd>& x) noexcept;

  const NnlsParams& params() const noexcept { return params_; }

 private:
  using MatRef = Eigen::Ref<const Eigen::MatrixXd>;
  using VecRef = Eigen::Ref<const Eigen::VectorXd>;

  // The workspace: what the stages share, then one struct per stage for what only that stage uses
  // (each sized at construction by its resize(max_rows, max_cols), in the stage's file).
  // Sizes: m = max_rows, n = max_cols.

  // ---- Shared by the stages ---------------------------------------------------------------------
  NnlsParams params_;
  int rows_ = 0;
  int cols_ = 0;
  int warm_cols_ = -1;   // column count the stored passive set belongs to; -1: none
  bool simd_ = false;    // params_.simd and the CPU has AVX2 + FMA
  double a_max2_ = 0.0;  // largest squared column norm of the working A
  double b2_ = 0.0;      // |b|^2 of the working b
  Eigen::VectorXd x_;    // solution (n)
  // Scratch of every stage (n): the passive LS solution (indexed like x or like the stage's list
  // of passive columns), A^T r or A^T y, A^T y_full, the best feasible point seen.
  Eigen::VectorXd z_;
  Eigen::VectorXd grad_;
  Eigen::VectorXd s_step_;
  Eigen::VectorXd best_x_;
  Eigen::VectorXd col_sq_;  // squared column norms of the working A (n)
  Eigen::VectorXd col_norm_;
  std::vector<unsigned char> passive_;  // membership flags (n), the warm start
  Eigen::VectorXd resid_;               // residual (m)

  // ---- Entry and scaling (nnls_impl_scaling.hpp) ------------------------------------------------
  struct ScalingWorkspace {
    Eigen::MatrixXd as;  // A scaled by a power of two (m x n), when needed
    Eigen::VectorXd bs;  // b scaled likewise (m)
    // solve_transposed: A as columns (m x n; for the paths without a row form, any row count),
    // filled only when needed.
    Eigen::MatrixXd ac;
    bool ac_ready = false;  // ac holds the current A (solve_transposed)
    void resize(int rows, int cols);
  };
  ScalingWorkspace scaling_;

  // The end of a solve: x_'s passive flags and the result in the caller's units (objective_w in
  // units of 2^(2 eb)).
  NnlsResult finish(NnlsResult result, NnlsStatus status, double objective_w, double kkt,
                    int eb) noexcept;
  // After the first stage of solve() (stage): its certificate or the exact check, the stable
  // fallback if neither passes, the return to the caller's units (a, b, eps as given; aw, bw,
  // eps_w the working data, scaled by 2^-ea and 2^-eb when scale) and the final status.
  NnlsResult conclude(const MatRef& a, const VecRef& b, double eps, const MatRef& aw,
                      const VecRef& bw, double eps_w, int ea, int eb, bool scale, bool recheck,
                      bool need_fallback, int cap, const NnlsResult& stage,
                      NnlsResult result) noexcept;
  // A^T (rows x cols at `rows`, leading dimension ldr) into scaling_.ac as columns.
  void columns_from_rows(const double* rows, Eigen::Index ldr, int m, int n) noexcept;
  int max_iterations(int cols) const noexcept;

  // ---- Certificate (nnls_impl_certificate.hpp) --------------------------------------------------
  struct Check {
    double kkt = 0.0;        // measured scaled KKT error
    double objective = 0.0;  // f(x) (working units)
    bool ok = false;         // kkt <= tol / 2, f(x) <= (1 + tol) |b|^2, finite
  };
  // The Newton method's certificate of its x, read by conclude() and solve_transposed().
  struct Certificate {
    double kkt = -1.0;  // upper bound of the KKT error (-1: none)
    double objective = 0.0;
    double rounding = 0.0;  // bound of the rounding of the residual (gamma s)
  };
  Certificate cert_;

  Check check(const MatRef& a, const VecRef& b, double eps) noexcept;
  // The same conditions for x_ in the caller's units (a, b, eps as given), each column scaled by
  // its own power of two; objective in units of 2^(2 eb) (the working units of b).
  Check check_caller(const MatRef& a, const VecRef& b, double eps, int eb) noexcept;
  template <int N>
  Check check_impl(const MatRef& a, const VecRef& b, double eps) noexcept;

  // ---- Stable fallback (nnls_impl_stacked.hpp) --------------------------------------------------
  struct StackedWorkspace {
    Eigen::MatrixXd cq;                   // (n + m) x m: rows-sorted [A_P^T; sqrt(eps) I]
    Eigen::VectorXd hbeta;                // Householder scalars (m)
    Eigen::VectorXd wv;                   // (n + m)
    std::vector<int> rperm;               // sorted position -> row of [A_P^T; sqrt(eps) I] (n + m)
    std::vector<int> cperm;               // pivoted position -> column (row of A) (m)
    std::vector<int> plist;               // passive columns (n)
    std::vector<int> saved;               // the passive columns before a trial step (n)
    std::vector<unsigned char> rejected;  // columns skipped until P changes (n)
    void resize(int rows, int cols);
  };
  StackedWorkspace stacked_;

  NnlsResult solve_stacked(const MatRef& a, const VecRef& b, double eps, int cap) noexcept;
  // Minimum-norm solve of [A_P, sqrt(eps) I] [x; t] = b for the k columns listed in
  // stacked_.plist, result in z_ (indexed like plist).
  void stacked_solve(const MatRef& a, const VecRef& b, double eps, int k) noexcept;

  // ---- Lawson-Hanson (nnls_impl_lawson_hanson.hpp) ----------------------------------------------
  struct LawsonHansonWorkspace {
    Eigen::MatrixXd q;       // rows x k orthonormal basis of the passive columns (m x m)
    Eigen::MatrixXd r;       // k x k upper triangular (m x m)
    Eigen::VectorXd qtb;     // Q^T b, Q^T v (m)
    Eigen::VectorXd v;       // the column being appended (m)
    std::vector<int> order;  // passive columns in QR order (m)
    std::vector<unsigned char> rejected;  // dependent columns skipped until P changes (n)
    int k = 0;                            // number of passive columns in the QR
    void resize(int rows, int cols);
  };
  LawsonHansonWorkspace lh_;

  NnlsResult solve_lawson_hanson(const MatRef& a, const VecRef& b, bool warm, int cap) noexcept;
  // Thin QR of the passive columns.
  bool qr_append(const MatRef& a, int col) noexcept;
  void qr_remove(int position) noexcept;
  void qr_solve(const VecRef& b) noexcept;  // z_ of the passive columns

  // ---- Newton (nnls_impl_newton.hpp) ------------------------------------------------------------
  struct NewtonWorkspace {
    Eigen::MatrixXd m;       // Gram matrix eps I + A_P A_P^T (lower triangle) (m x m)
    Eigen::MatrixXd l;       // its factor: L D L^T in the Newton method, Cholesky in the refinement
    Eigen::VectorXd y;       // current dual point (m)
    Eigen::VectorXd y_full;  // Newton point (m)
    Eigen::VectorXd dir;     // y_full - y (m)
    Eigen::VectorXd v;       // refinement: A_P g (m)
    std::vector<int> runs;   // dynamic rows: 2 non-zero row runs per column (4 n)
    std::vector<int> support;     // the support, compacted (n)
    std::vector<double> break_t;  // line search: where a_j^T (y + t d) changes sign (n)
    std::vector<int> break_j;     // ... and the column (n)
    void resize(int rows, int cols);
  };
  NewtonWorkspace newton_;

  NnlsResult solve_regularized(const MatRef& a, const VecRef& b, double eps, bool warm,
                               int cap) noexcept;
  // N = compile-time row count, 0 = dynamic.
  // rows != nullptr (6 rows only): A by rows there (leading dimension ldr), `a` then refers to
  // scaling_.ac, filled from the rows only where a column is needed (the refinement, which is
  // rare).
  template <int N>
  NnlsResult solve_regularized_impl(const MatRef& a, const VecRef& b, double eps, bool warm,
                                    int cap, const double* rows = nullptr,
                                    Eigen::Index ldr = 0) noexcept;
  template <int N>
  double refine_impl(const MatRef& a, const VecRef& b, double eps, double max_ratio) noexcept;
  void factor() noexcept;                                             // newton_.l = chol(M)
  void solve_in_place(Eigen::Ref<Eigen::VectorXd> v) const noexcept;  // v = M^-1 v
};

}  // namespace mcpc::contact

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/contact/detail/nnls_impl.hpp"
#endif
