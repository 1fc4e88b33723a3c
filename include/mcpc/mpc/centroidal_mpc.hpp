// Constrained linear centroidal MPC: the baseline of the paper's Sec. V-G (its reference [5],
// Audren et al. 2014), with the contact wrench cones of eq. (8) imposed at every sample of the
// horizon. See docs/mpc.md for the formulation, the solver and the measured cost.
//
// Horizon: N intervals [t_k, t_k+1), t_k = t0 + k dt (dt = horizon_dt), k = 0 .. N-1. Interval k
// holds the wrench coefficients lambda_k >= 0 of the contacts active over it (eq. 8; the caller
// passes the contact set at t_k, so the horizon follows the contact sequence across switches),
// constant over the interval (zero-order hold). Its contact wrench is w_k = G_k lambda_k, in world
// axes with moments about the linearization point m_k (below).
//
// Dynamics (eq. 3 and eq. 7 with the approximation (6), per axis a of [x y z roll pitch yaw]):
//   c''_k = (f_k - m g) / m,   alpha''_k = n_k / I   (I diagonal, K_Euler ignored as in eq. 7)
// where n_k is the moment about the CoM. The exact moment about the CoM, sum (p - c) x f + n, is
// bilinear in (c, f); as the preview planner does (its moment is taken about its own planned
// CoM, and the projection of eq. 9 uses that point), the MPC takes it about a known point: the
// reference CoM, m_k = (c^ref(t_k) + c^ref(t_k+1)) / 2 (the initial CoM for t_0), or a point the
// caller gives (set_moment_point). The problem is then linear in lambda.
//
// Cost (the same references and Table I weights as the preview planner, eq. 4), summed over the
// samples:
//   q_p |c(t_k+1) - c^ref_k|^2 + q_w |f_k - m g - f^ref_k|^2 + r |(c''_k - c''_k-1) / dt|^2
//   + the same with alpha, n and I for the orientation axes
//   + eps |lambda|^2                                            (regularization of the wrenches)
// with c''_-1 the initial acceleration (jerk across the first interval).
//
// Solver: condensed onto lambda the problem is the regularized NNLS min |A lambda - b|^2 +
// eps |lambda|^2, lambda >= 0 (A has 18 N rows and N x generators columns: beyond the limits of
// contact::NnlsSolver, 256 rows, for N > 14). The cost sees lambda only through the 6 N wrench
// components w = G lambda, so A = B G with B constant (built at construction) and Q = B^T B
// block-diagonal per axis. The solver is a semismooth Newton method on the dual in wrench space,
// r in R^(6N) (the push-through form of nnls.hpp's regularized mode, with A_P A_P^T replaced by
// the 6N x 6N system):
//     phi(r) = eps/2 r^T H r + 1/2 |max(0, G^T r)|^2 - (H q)^T r,   H = Q^-1,  q = B^T b,
//     lambda = max(0, G^T r),  Newton point of passive set P:  (eps H + G_P G_P^T) r = H q,
// with the passive set P = {j : g_j^T r > 0} swapped all at once; the full step when it meets
// Armijo's condition, else the exact minimizer of the piecewise-quadratic phi on the line (global
// convergence); warm start from the previous r (which lives in wrench space, so it survives
// contact switches). One dense Cholesky of 6N x 6N per step (O((6N)^3 / 3), plus O(columns)).
// lambda = max(0, G^T r) loses digits when r is large (references far outside the cones make
// r = (q - Q w) / eps large): the final lambda is polished by primal Newton steps at the passive
// set, (G_P^T Q G_P + eps I) d = -g, solved through the same factor (Woodbury identity).
//
// What kConverged means: the returned lambda meets the KKT conditions of the condensed problem in
// the form of nnls.hpp: with g_j = A^T (A lambda - b) + eps lambda (half the gradient),
// n_j = sqrt(|a_j|^2 + eps) and s = |b| + sum n_j lambda_j,
//   lambda >= 0,  g_j >= -tol n_j s,  |g_j| <= tol n_j s where lambda_j > 0,  f <= (1 + tol) |b|^2
// with tol = kMpcKktTolerance, evaluated after every solve on the problem as asked. A solve that
// cannot meet them reports kIterationLimit or kInaccurate (with the feasible lambda it has),
// never kConverged.
//
// Capacity (N, contacts and generator columns per interval) is fixed at construction;
// set_sample() and solve() are noexcept and allocate nothing.
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include <Eigen/Dense>
#include <array>
#include <vector>

#include "mcpc/contact/contact_set.hpp"
#include "mcpc/math/types.hpp"
#include "mcpc/preview/centroidal_planner.hpp"

namespace mcpc {

/// Upper limit of CentroidalMpcParams::horizon_steps (the dense 6N x 6N system: 18 MB at 250).
inline constexpr int kMpcMaxHorizonSteps = 250;
/// Upper limit of horizon_steps x max_generators (columns of the whole horizon).
inline constexpr int kMpcMaxColumns = 1 << 18;
/// Relative tolerance of the KKT conditions that MpcStatus::kConverged guarantees (file comment).
/// Looser than the NNLS's 1e-10: the 6N x 6N system has a condition number up to about
/// max |G_k|^2 / (eps min eig H) (1e8 for the defaults), and its solution must be certified
/// with a margin.
inline constexpr double kMpcKktTolerance = 1e-9;

/// Parameters of CentroidalMpc; the dynamics and weights default to the preview planner's
/// (Table I, CentroidalPlannerParams), the horizon to [5]'s 3 s in 20 samples.
struct CentroidalMpcParams {
  double mass = 105.0;                           ///< m [kg]
  Vector3d inertia = Vector3d(15.0, 13.0, 3.5);  ///< diagonal of I of eq. (6) [kg m^2]
  double q_linear_position = 2e2;                ///< CoM position error weight [1/m^2]
  double q_linear_wrench = 5e-4;                 ///< resultant force error weight [1/N^2], > 0
  double r_linear = 1e-8;                        ///< CoM jerk weight [s^6/m^2]
  double q_angular_position = 1e2;               ///< Euler angle error weight [1/rad^2]
  double q_angular_wrench = 5e-3;                ///< resultant moment error weight [1/(N m)^2], > 0
  double r_angular = 1e-8;                       ///< Euler angle jerk weight [s^6/rad^2]
  /// eps: weight of |lambda|^2 [1/N^2] (lambda is the normal force of a ridge [N]). > 0: it makes
  /// the problem strongly convex (a unique lambda, force spread over the vertices); 2e-6 of
  /// q_linear_wrench by default, the relative size of the wrench solvers' 1e-6.
  double regularization = 1e-9;
  double horizon_dt = 0.15;  ///< dt: interval length [s] ([5]: 3 s / 20)
  int horizon_steps = 20;    ///< N: intervals, in [1, kMpcMaxHorizonSteps]
  int max_contacts = 8;      ///< contacts per interval, in [1, contact::kMaxContacts]
  /// Generator columns per interval (sum of vertices x ridges), in [1, 8192]
  /// (contact::kMaxSolverGenerators), with horizon_steps x max_generators <= kMpcMaxColumns.
  int max_generators = 256;
  int max_iterations = 50;  ///< Newton steps per solve, in [1, 10000]

  /// The planner's mass, inertia and weights (what the MPC compares against); horizon and
  /// capacity keep their defaults.
  static CentroidalMpcParams from_planner(const CentroidalPlannerParams& planner);

  /// Throws std::invalid_argument naming the first invalid field and its value.
  void validate() const;
};

enum class MpcStatus {
  kConverged,         ///< lambda meets the KKT conditions to kMpcKktTolerance (file comment)
  kIterationLimit,    ///< max_iterations reached before the KKT conditions held; lambda feasible
  kInaccurate,        ///< Newton finished but the certificate failed (precision); lambda feasible
  kInvalidInput,      ///< a sample not set or invalid, or a non-finite initial state; lambda = 0
  kCapacityExceeded,  ///< a sample had more contacts or columns than the capacity; lambda = 0
};

/// "converged", "iteration limit", "inaccurate", "invalid input", "capacity exceeded"
/// ("unknown" otherwise).
constexpr const char* to_string(MpcStatus s) noexcept {
  switch (s) {
    case MpcStatus::kConverged:
      return "converged";
    case MpcStatus::kIterationLimit:
      return "iteration limit";
    case MpcStatus::kInaccurate:
      return "inaccurate";
    case MpcStatus::kInvalidInput:
      return "invalid input";
    case MpcStatus::kCapacityExceeded:
      return "capacity exceeded";
  }
  return "unknown";
}

struct MpcResult {
  MpcStatus status = MpcStatus::kInvalidInput;
  int iterations = 0;  ///< Newton steps (each one factorization of the 6N x 6N system)
  int columns = 0;     ///< entries of lambda over the horizon
  int passive = 0;     ///< entries with lambda > 0
  /// |A lambda - b|^2 + eps |lambda|^2 at the returned lambda (the condensed cost).
  double objective = 0.0;
  /// max_j violation_j / (n_j s) (file comment); 0 if s = 0.
  double kkt_error = 0.0;
  bool warm_started = false;
};

class CentroidalMpc {
 public:
  using Params = CentroidalMpcParams;

  /// Validates params and sizes every buffer. Throws std::invalid_argument naming the field.
  explicit CentroidalMpc(const Params& params = {});

  /// Interval k in [0, N): `contacts` are the contacts active over [t_k, t_k+1) (their generators
  /// are copied, in world axes), `ref` the reference the state at t_k+1 tracks (its CoM also
  /// gives the linearization point, its wrench the resultant wrench reference of the interval).
  /// Returns false, and marks the sample so that solve() reports kInvalidInput (non-finite or
  /// out-of-range reference, k outside [0, N)) or kCapacityExceeded (more contacts or columns
  /// than the capacity), until it is set again. noexcept, no allocation.
  bool set_sample(int k, const contact::ContactSet& contacts,
                  const CentroidalReference& ref) noexcept;

  /// Takes the moments of interval k about `point` [m] (world) instead of the reference CoM
  /// m_k of the file comment, until set_sample(k, ...) is called again (e.g. the CoM of the
  /// previous plan in a receding horizon). Returns false, and changes nothing, for k outside
  /// [0, N) or a non-finite point (or one beyond kMaxPlanMagnitude). noexcept, no allocation.
  bool set_moment_point(int k, const Vector3d& point) noexcept;

  /// Solves over the horizon set by set_sample() from `initial` (its CoM, velocity and
  /// acceleration, Euler angles and rates) at t_0. warm_start: start from the previous solve's
  /// dual point (if there was a valid one). noexcept, no allocation.
  MpcResult solve(const CentroidalPlanState& initial, bool warm_start = true) noexcept;

  /// Forget the previous dual point (the next solve starts cold).
  void reset_warm_start() noexcept { has_warm_ = false; }

  int horizon_steps() const noexcept { return n_; }
  const Params& params() const noexcept { return params_; }
  const MpcResult& result() const noexcept { return result_; }

  /// After solve(): the planned state at t_k+1 (its acceleration is the one held over interval
  /// k), k in [0, N).
  const CentroidalPlanState& planned(int k) const noexcept {
    return planned_[static_cast<std::size_t>(k)];
  }
  /// After solve(): the contact wrench G_k lambda_k of interval k [N, N m], world axes, moment
  /// about moment_point(k) (gravity-inclusive, as w^p of eq. 9).
  Vector6d contact_wrench(int k) const noexcept { return w_.segment<6>(6 * k); }
  /// The resultant wrench of interval k: contact_wrench(k) - [m g; 0] (w-bar of eq. 2).
  Vector6d resultant_wrench(int k) const noexcept;
  /// Linearization point m_k of interval k [m] (after solve()).
  const Vector3d& moment_point(int k) const noexcept {
    return moment_points_[static_cast<std::size_t>(k)];
  }
  /// lambda_k of interval k (its contacts' columns in the order of the contact set) [N].
  Eigen::Ref<const Eigen::VectorXd> lambda(int k) const noexcept {
    return lambda_.segment(offset_[static_cast<std::size_t>(k)],
                           cols_[static_cast<std::size_t>(k)]);
  }
  /// lambda over the whole horizon (interval 0 first).
  Eigen::Ref<const Eigen::VectorXd> lambda() const noexcept { return lambda_.head(total_cols_); }
  /// G_k of interval k (6 x columns, moments about moment_point(k)), valid after solve().
  Eigen::Ref<const Eigen::MatrixXd> generators(int k) const noexcept {
    return gm_.middleCols(offset_[static_cast<std::size_t>(k)], cols_[static_cast<std::size_t>(k)]);
  }
  /// The condensed problem of the last solve, for checks (allocates; not for the control loop):
  /// A (18 N x columns) and b such that the cost is |A lambda - b|^2 + eps |lambda|^2.
  Eigen::MatrixXd condensed_matrix() const;
  Eigen::VectorXd condensed_rhs() const;

 private:
  enum class SampleState : unsigned char { kUnset, kOk, kInvalid, kCapacity };
  // Per axis a (0-2: CoM x y z, 3-5: roll pitch yaw): the constant rows B_a (3N x N) of the
  // condensed cost in the axis component u of w, and Q_a = B_a^T B_a, H_a = Q_a^-1.
  struct Axis {
    double inertia = 1.0;                 // m or I_a
    double gravity = 0.0;                 // m g for z, 0 otherwise (subtracted from u)
    double sp = 0.0, sw = 0.0, sr = 0.0;  // square roots of the weights
    Eigen::MatrixXd b;                    // 3N x N
    Eigen::MatrixXd q;                    // N x N
    Eigen::MatrixXd h;                    // N x N
    Eigen::VectorXd d;                    // 3N: right-hand side of the last solve
    Eigen::VectorXd qd;                   // N: B_a^T d
  };
  void build_axis(int a);
  // Right-hand side d_a for the initial state and the references.
  void build_rhs(const CentroidalPlanState& initial) noexcept;
  void build_generators() noexcept;
  void gtr(const Eigen::VectorXd& r) noexcept;  // gtr_ = G^T r (per interval)
  void gtr_into(const Eigen::VectorXd& r, Eigen::VectorXd& out) noexcept;
  double line_search() noexcept;  // step along dir_ from r_ (gtr_ = G^T r_)
  void hmul(const Eigen::VectorXd& x, Eigen::VectorXd& out) noexcept;  // out = H x
  bool factor_passive() noexcept;  // K = eps H + G_P G_P^T (passive_ flags), Cholesky
  void solve_factored(Eigen::VectorXd& v) const noexcept;                  // v = K^-1 v
  void kp_times(const Eigen::VectorXd& r, Eigen::VectorXd& out) noexcept;  // out = K r
  // lambda = max(0, G^T r), w = G lambda, and the certificate; returns the KKT error.
  double certify(const Eigen::VectorXd& r, double* objective) noexcept;
  double check(double* objective) noexcept;  // the certificate of lambda_ as it is (grad_)
  void refine_primal() noexcept;  // one primal Newton step at the passive set (file comment)
  void fill_plan(const CentroidalPlanState& initial) noexcept;
  void fail(MpcStatus status, const CentroidalPlanState& initial) noexcept;

  Params params_;
  int n_ = 0;     // N
  int maxg_ = 0;  // columns per interval
  std::array<Axis, 6> axes_;
  // Input per interval.
  std::vector<SampleState> state_;
  std::vector<CentroidalReference> refs_;
  std::vector<int> cols_;    // columns of interval k
  std::vector<int> offset_;  // first column of interval k in the compact horizon (solve)
  Eigen::MatrixXd gen_;      // 6 x (N maxg): world axes, moment about each contact's origin
  Eigen::MatrixXd origin_;   // 3 x (N maxg): that origin [m]
  // Solve.
  int total_cols_ = 0;
  Eigen::MatrixXd gm_;  // 6 x (N maxg): G, moments about m_k, compact
  std::vector<Vector3d> moment_points_;
  std::vector<Vector3d> point_override_;     // set_moment_point()
  std::vector<unsigned char> has_override_;  // (per interval)
  Eigen::VectorXd colnorm_;                  // n_j (compact)
  Eigen::VectorXd gtr_;                      // G^T r (compact)
  Eigen::VectorXd lambda_;                   // (compact)
  Eigen::VectorXd grad_;                     // (compact)
  Eigen::VectorXd gtd_;                      // G^T d of the line search (compact)
  Eigen::VectorXd best_;                     // lambda of the best certificate (compact)
  std::vector<unsigned char> passive_;       // (compact)
  Eigen::VectorXd rhs_;                      // H q (6N)
  Eigen::VectorXd qv_;                       // q (6N)
  Eigen::VectorXd r_, rn_, dir_, trial_, tmp_, tmp2_, w_;  // 6N
  Eigen::VectorXd xa_, ya_, da_;                           // one axis: N, N, 3N
  // 6N x 6N: K, then its Cholesky factor L (lower triangle), by rows.
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> k_;
  Vector3d anchor_ = Vector3d::Zero();  // the initial CoM of the solve
  double b_norm_ = 0.0;                 // |b|
  bool has_warm_ = false;
  MpcResult result_;
  std::vector<CentroidalPlanState> planned_;
};

}  // namespace mcpc

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/mpc/detail/centroidal_mpc_impl.hpp"
#endif
