// Wrench projection (eq. 9-10) and distribution (eq. 13-14) over a contact set.
//
// Both are the same problem over the generators of the current contacts:
//
//     min_lambda  ||G lambda - w||_W^2 + eps ||lambda||^2 + sum_i ||w_i^local||_S^2,  lambda >= 0
//
// with G = [G_1 ... G_N] (eq. 8) in world axes and moments about a caller-chosen point c
// (c^p for the projection of eq. 9, c^a for the distribution of eq. 13), W = diag(wrench_weight),
// eps = regularization, and the footnote-1 penalty S = diag(local_penalty) on each contact's
// wrench in its own frame (moments there keep the CoP off the polygon edges, tangential forces
// keep the force off the friction cone boundary). With eps = 0 and S = 0 this is exactly the
// paper's eq. (9)/(13). The paper solves it with QLD; here the NNLS of nnls.hpp is used.
//
// Departure from the paper: the paper takes every moment about the world origin (p_ij x rho_ijk
// in G, c^p x f^p in w^p). Here the moments of the desired wrench and of every generator are
// taken about the caller's point (c^p or c^a), formed from the contact origin relative to that
// point, so the result is invariant to translating the whole scene (it does not depend on where
// the robot stands). A feasible wrench is reproduced exactly about any point. For an infeasible
// wrench the minimizer does depend on the point in both formulations, because changing the
// reference point maps [f; n] -> [f; n + d x f], which is not an isometry; about the CoM the
// moment error is the one the centroidal dynamics see, which is the natural choice.
//
// Use one ContactWrenchSolver per use (one for the projection, one for the distribution) so each
// warm-starts from its own previous passive set.
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include <Eigen/Dense>
#include <vector>

#include "mcpc/contact/contact_set.hpp"
#include "mcpc/contact/nnls.hpp"
#include "mcpc/math/types.hpp"

namespace mcpc::contact {

/// Largest ContactWrenchSolverParams::max_generators: every contact at its hard limit of
/// kMaxContactGenerators columns. With penalty rows the workspace is then (6 + 6 kMaxContacts) x
/// kMaxSolverGenerators doubles (26 MB), the most a solver can ask for.
inline constexpr int kMaxSolverGenerators = kMaxContacts * kMaxContactGenerators;

struct ContactWrenchSolverParams {
  /// Contacts per solve [-], in [1, kMaxContacts]; with k non-zero local_penalty entries, also
  /// 6 + k max_contacts <= kNnlsMaxRowsLimit (256).
  int max_contacts = 8;
  int max_generators = 512;  ///< Columns of G (sum of vertices x ridges) [-], in [1, 8192].
  /// eps: weight of ||lambda||^2 [-] (lambda in [N]); > 0 spreads force over all vertices.
  /// 0 gives the paper's unregularized problem (Lawson-Hanson).
  double regularization = 1e-6;
  /// Diagonal of W on the resultant error [f; n] ([1/N^2], [1/(Nm)^2] relative).
  Vector6d wrench_weight = Vector6d::Ones();
  /// Footnote 1: diagonal weights on each contact's wrench in its local frame [f; n]; 0 = off.
  Vector6d local_penalty = Vector6d::Zero();
  int max_iterations = 0;  ///< NNLS iteration cap; 0 = automatic (3 x columns + 20).
  /// NnlsParams::simd: the AVX2 + FMA kernels of the 6-row NNLS where the CPU has them; false for
  /// results that are bit-identical on every x86-64 CPU.
  bool simd = true;

  /// Throws std::invalid_argument naming the field and the value (the solver calls it first).
  void validate() const;
};

enum class WrenchStatus {
  kConverged,       ///< Solved; lambda meets the KKT conditions of the assembled problem to
                    ///< kNnlsKktTolerance (nnls.hpp), eps and penalty rows included.
  kInaccurate,      ///< The NNLS could not certify the KKT conditions (precision exhausted,
                    ///< or out of the double range); the best feasible lambda found is returned.
  kIterationLimit,  ///< NNLS cap reached; the best feasible lambda is returned.
  kNoContact,       ///< Empty contact set (flight phase): zero contact wrench.
  /// Non-finite wrench or point, a wrench whose square overflows (|w| beyond ~1e154), or a
  /// non-finite solution: zero contact wrench.
  kInvalidInput,
  /// More contacts or generator columns than max_contacts / max_generators: zero contact wrench.
  kCapacityExceeded,
};

const char* to_string(WrenchStatus status) noexcept;

/// Wrench of one contact (eq. 14).
struct ContactWrench {
  LimbId limb = 0;
  int first_column = 0;  ///< Offset of lambda_i in lambda.
  int num_columns = 0;
  /// World axes: [force [N]; moment about the contact frame origin [Nm]].
  Vector6d world = Vector6d::Zero();
  /// Contact frame: [force [N]; moment about the contact origin [Nm]] (what an F/T sensor at the
  /// contact frame would read as the force applied to the robot).
  Vector6d local = Vector6d::Zero();
};

/// The result of one ContactWrenchSolver::solve() (a solver's answer: XResult).
struct WrenchResult {
  WrenchStatus status = WrenchStatus::kNoContact;
  int iterations = 0;
  double kkt_error = 0.0;  ///< NnlsResult::kkt_error of the assembled problem (0 without NNLS).
  bool warm_started = false;
  Vector3d moment_point = Vector3d::Zero();  ///< Reference point of the moments [m].
  Vector6d desired = Vector6d::Zero();       ///< Input wrench w [N, Nm].
  /// G lambda: the feasible resultant closest to w (eq. 10 before subtracting gravity terms).
  Vector6d resultant = Vector6d::Zero();
  Vector6d residual = Vector6d::Zero();  ///< desired - resultant [N, Nm].
  /// |sqrt(W) residual| / |sqrt(W) desired| in [0, 1] (0 for a zero desired wrench): the fraction
  /// of the desired wrench the contacts cannot produce. lambda = 0 is feasible, so the minimizer
  /// never does worse than 1; a feasible wrench gives the regularization's bias only (< 1e-6).
  double relative_residual = 0.0;
  int num_contacts = 0;
  int num_columns = 0;
  std::vector<ContactWrench> contacts;  ///< First num_contacts entries are valid.
  Eigen::VectorXd lambda;               ///< First num_columns entries are valid [N].

  /// The wrench of `limb`'s contact, or nullptr.
  const ContactWrench* find(LimbId limb) const noexcept;
  Eigen::Ref<const Eigen::VectorXd> lambda_of(const ContactWrench& c) const noexcept {
    return lambda.segment(c.first_column, c.num_columns);
  }
};

/// The name of WrenchResult before 0.2 (solvers return an XResult now).
using WrenchSolution [[deprecated("use contact::WrenchResult")]] = WrenchResult;

class ContactWrenchSolver {
 public:
  /// Throws std::invalid_argument naming the field on invalid parameters.
  explicit ContactWrenchSolver(const ContactWrenchSolverParams& params = {});

  /// eq. (9)/(13): desired resultant wrench w = [f [N]; n [Nm] about moment_point] -> lambda,
  /// the projected resultant G lambda (moment about moment_point) and per-contact wrenches
  /// (eq. 14). noexcept, allocation-free. Warm-starts from the previous call's solution: as it
  /// is when the contact layout (limbs and column counts, in order) is unchanged; across a
  /// contact switch, each contact that stays (same limb and column count) starts from its own
  /// previous support and a new contact from all its columns, so a switch costs about the Newton
  /// steps of the contacts that changed, not a cold start (warm_started tells which happened).
  const WrenchResult& solve(const ContactSet& contacts, const Vector6d& desired_wrench,
                            const Vector3d& moment_point) noexcept;

  /// The last solve's result (what solve() returned).
  const WrenchResult& result() const noexcept { return result_; }
  /// The name of result() before 0.2.
  [[deprecated("use result()")]] const WrenchResult& solution() const noexcept { return result_; }
  const ContactWrenchSolverParams& params() const noexcept { return params_; }
  /// The next solve starts cold (no previous support, not even across a switch).
  void reset_warm_start() noexcept {
    nnls_.reset_warm_start();
    layout_size_ = -1;
  }

  /// Whether the last solve's contact layout (limbs and column counts, in order) is that of
  /// `contacts`: the next solve then warm-starts as it is, without a switch.
  bool same_layout(const ContactSet& contacts) const noexcept;
  /// The next solve starts from the support of `other`, a solution of another solver (e.g. this
  /// cycle's projection for the distribution at a contact switch), as if this solver had
  /// returned it: on the same contact set the solve is then warm. Ignored when `other` holds no
  /// solution or exceeds this solver's capacity. Only the path changes, not the solution.
  void warm_start_from(const WrenchResult& other) noexcept;

  /// The assembled problem of the last solve, for inspection and tests: rows
  /// [blockdiag(sqrt(S) L_i); sqrt(W) G], right-hand side [0; sqrt(W) w] (penalty rows first).
  /// A copy (allocates): without penalty rows the solver holds A transposed.
  Eigen::MatrixXd last_matrix() const;
  Eigen::Ref<const Eigen::VectorXd> last_rhs() const noexcept { return b_.head(rows_); }

 private:
  void zero_contact_wrench(WrenchStatus status) noexcept;

  ContactWrenchSolverParams params_;
  NnlsSolver nnls_;
  int penalty_rows_ = 0;  // rows of S per contact (nonzero local_penalty entries)
  int penalty_index_[6] = {0, 0, 0, 0, 0, 0};
  double sqrt_penalty_[6] = {0, 0, 0, 0, 0, 0};             // sqrt(local_penalty) per penalty row
  double sqrt_weight_[6] = {1.0, 1.0, 1.0, 1.0, 1.0, 1.0};  // sqrt(wrench_weight)
  int rows_ = 6;
  // The NNLS matrix: A^T (for the NNLS's row form: regularized, no penalty rows) or A.
  Eigen::MatrixXd a_;
  bool transposed_ = false;  // a_ holds A^T (fixed at construction)
  Eigen::VectorXd b_;
  std::vector<LimbId> layout_limb_;
  std::vector<int> layout_cols_;
  std::vector<double> column_scale_;  // 1 / sqrt(Contact::weight()) per contact of the solve
  int layout_size_ = -1;  // contacts of the previous solve's layout (-1: none to start from)
  Eigen::VectorXd seed_;  // a switch's warm start: the old solution on the new layout
  WrenchResult result_;
};

/// Names that read like the paper: one instance for eq. (9-10), one for eq. (13-14).
using WrenchProjector = ContactWrenchSolver;
using WrenchDistributor = ContactWrenchSolver;

}  // namespace mcpc::contact

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/contact/detail/wrench_distribution_impl.hpp"
#endif
