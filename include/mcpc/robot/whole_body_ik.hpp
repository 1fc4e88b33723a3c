// Whole-body inverse kinematics: weighted damped least squares over the floating base and all
// joints, with CoM, base-orientation and limb-end (frame) pose tasks and a low-stiffness posture
// task; joint position and velocity limits respected (paper Sec. V-A).
//
// Each iteration linearizes all tasks at the current configuration and takes the step
//   dq = argmin  sum_k || W_k^(1/2) (J_k dq - e_k) ||^2  +  lambda || dq - z ||^2
//        s.t.    dq_lo <= dq_j <= dq_hi   (joint position limits; velocity limits times dt)
// with e_k the task error (expressed in the target frame for frame tasks so that single axes can
// be selected), lambda = E + damping (E = half the weighted squared error; Sugihara's
// Levenberg-Marquardt damping, robust near singularities and for unreachable targets) and z the
// posture step posture_gain * (q_nominal - q) on the joints (0 on the base).
//
// Departure from the paper: the paper runs an acceleration-based QP IK (mc_rtc) with the posture
// as a low-weight task. This IK works at the position level (it returns the joint positions the
// position-controlled robot is commanded, one solve per control cycle; joint velocity limits
// enter through dt), which needs no joint-acceleration integration. Here the posture enters through
// the damping term, which equals resolving it in the (damped) null space of the other tasks: where
// the tasks leave freedom the posture step is applied in full, elsewhere it is scaled by lambda /
// (sigma^2 + lambda). Reachable tasks are therefore met to the solver tolerance instead of being
// biased by the posture, and the posture still pulls unconstrained limbs (a hand without contact)
// toward the nominal posture. The posture step is taken in the FIRST iteration of each solve() only
// (one step of posture_gain * (q_nominal - q) per control cycle: the low stiffness); later
// iterations are pure task steps, which converge quadratically (a posture step in every iteration
// moves along the curved null space and keeps re-creating second-order task errors).
//
// Velocity convention of the step: v of configuration.hpp (base angular part in world).
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include <Eigen/Dense>
#include <limits>
#include <vector>

#include "mcpc/math/pose.hpp"
#include "mcpc/math/types.hpp"
#include "mcpc/robot/configuration.hpp"
#include "mcpc/robot/kinematics.hpp"
#include "mcpc/robot/robot_model.hpp"
#include "mcpc/robot/tree_solver.hpp"

namespace mcpc::robot {

/// Upper limit of WholeBodyIkParams::max_tasks (a humanoid needs about 10: CoM, base, limbs).
inline constexpr int kMaxIkTasks = 256;

struct WholeBodyIkParams {
  int max_iterations = 30;              ///< steps per solve() (>= 1)
  double position_tolerance = 1e-7;     ///< [m] converged when every selected axis is within
  double orientation_tolerance = 1e-7;  ///< [rad] (both > 0 and finite)
  double damping = 1e-9;                ///< bias damping added to E (> 0) [1]
  double posture_gain = 0.05;           ///< fraction of the posture error per solve(), [0, 1]
  /// Control period [s]. When > 0, |q_j(out) - q_j(in)| <= velocity_j * dt per solve() (joint
  /// velocity limits); 0 disables the velocity limits (e.g. offline posture search).
  double dt = 0.0;
  /// Linear solves per step (>= 1): the first, and one more per joint that blocks the step at
  /// its bound (fixed there, the step re-solved from the point it reached; see bounded_step).
  int max_limit_passes = 6;
  /// Linear solves per solve() over all its steps (>= 0; 0: no bound beyond max_iterations x
  /// max_limit_passes). A solve that runs out stops at its last (feasible) iterate with
  /// kIterationLimit (or kUnreachable with reach_bound's proof): a bound on the work of one
  /// call, the rest left to the next (WholeBodyController::update: the next cycle).
  int max_solves = 0;
  /// Stall test: an iteration that lowers E by less than this fraction counts as stalled; two in
  /// a row with an unmet task ends the solve with kUnreachable.
  double stall_ratio = 1e-4;
  int max_tasks = 8;  ///< capacity of tasks (fixed at construction), in [1, kMaxIkTasks]
  /// Use the AVX2 + FMA forms of the kinematics, the assembly and the tree solver when the CPU
  /// has them (detected at construction; about 15 % faster); false: the portable forms only,
  /// whose rounding is the same on every x86-64 CPU (bit-identical results across machines).
  bool simd = true;

  /// Throws std::invalid_argument ("WholeBodyIkParams.<field> = <value>: must be <rule>").
  void validate() const;
};

enum class IkTaskType {
  kCom,
  kBaseOrientation,
  kFrame,
  kAngularMomentum,
  kNone  ///< task_type() of an index that names no task
};

enum class IkStatus {
  kConverged,  ///< every task within tolerance
  /// Some task cannot be met: no more progress while a task is outside tolerance (reach or
  /// limits), or, at the iteration cap, two position targets farther apart than the kinematic
  /// tree can ever hold the two points (WholeBodyIk::reach_bound): a proof, not a guess.
  kUnreachable,
  /// Iteration cap (max_iterations) or work cap (max_solves) reached while still progressing
  /// (and no such proof): the last iterate is returned, not a solution.
  kIterationLimit,
  /// Wrong joint count, or NaN/inf in q, a target or an enabled task's weight (a weight
  /// set_weight() rejected): q left unchanged
  kInvalidInput,
  /// The name of kIterationLimit before 0.2 (every solver's cap is kIterationLimit now).
  kMaxIterations [[deprecated("use IkStatus::kIterationLimit")]] = kIterationLimit,
};

/// "converged", "unreachable", "iteration limit", "invalid input" ("unknown" otherwise).
constexpr const char* to_string(IkStatus s) noexcept {
  switch (s) {
    case IkStatus::kConverged:
      return "converged";
    case IkStatus::kUnreachable:
      return "unreachable";
    case IkStatus::kIterationLimit:
      return "iteration limit";
    case IkStatus::kInvalidInput:
      return "invalid input";
  }
  return "unknown";
}

struct IkResult {
  IkStatus status = IkStatus::kIterationLimit;
  int iterations = 0;  ///< steps taken
  /// Linear solves of the normal equations over all steps (one per step, plus one per joint
  /// that a step fixes at a bound): with iterations, the solve's work (a deterministic proxy
  /// for its time).
  int solves = 0;
  double max_position_error = 0.0;     ///< [m] over all selected position axes
  double max_orientation_error = 0.0;  ///< [rad] over all selected orientation axes
  int worst_task = -1;                 ///< task with the largest error relative to tolerance
  bool limits_active = false;          ///< some joint was held at a bound in the last step
};

/// Parent of each velocity index (6 base + one per joint) in the tree of the IK's normal matrix
/// sparsity (TreeLowRankSolver): the six base velocities form a chain (their block is dense), a
/// joint's parent is its parent body's joint, or the last base velocity for a joint of the base
/// body (every limb task couples its chain with the whole base).
std::vector<int> velocity_parents(const RobotModel& model);

class WholeBodyIk {
 public:
  /// Keeps a reference to `model` (must outlive this). Throws std::invalid_argument on invalid
  /// params (naming the field and value).
  WholeBodyIk(const RobotModel& model, const WholeBodyIkParams& params = {});

  // ---- configuration (may allocate; throws std::invalid_argument) -----------------------------
  /// CoM position task; weight per world axis [1/m^2] (0 leaves that axis free).
  int add_com_task(const Vector3d& weight);
  /// Base orientation task; weight per world axis [1/rad^2].
  int add_base_orientation_task(const Vector3d& weight);
  /// Pose task of a frame; weight per axis of the TARGET frame [x, y, z, rx, ry, rz]
  /// ([1/m^2], [1/rad^2]); zeros leave axes free (e.g. a hand pressing flat on a wall: the
  /// normal and the two tilts).
  int add_frame_task(int frame, const Vector6d& weight);
  /// Angular momentum task (paper Sec. V-F, the task of its ref. [1]): over one solve(), whose
  /// step dq = q (-) q_start is the commanded motion of one control period dt (params.dt > 0),
  ///   (I_all dq - I_model omega(dq)) / dt = L_target                                    (6)
  /// with I_all the angular rows of the centroidal momentum matrix, omega(dq) the base rotation
  /// of dq and I_model = diag(base_inertia) [kg m^2] the constant inertia the centroidal plan
  /// assumes (CentroidalPlannerParams::inertia). With L_target = 0 (the default) the joints add no
  /// angular momentum beyond what the plan's model gives the base motion, i.e. it makes eq. (6)
  /// hold. Weight per world axis [1/(kg m^2/s)^2]. A soft task, handled like the posture: it
  /// enters the first step of each solve only, whose later pure task steps (minimum-norm) undo
  /// it where it conflicts with the other tasks and keep it in the freedom they leave; it is not
  /// part of the convergence test (its error is in task_error() only). Without this, its weight
  /// (effectively w |I_all / dt|^2, as large as a limb task's) made a compromise that met no
  /// task: handrail_stairs with all four limbs held then left the IK unconverged and fell.
  /// Throws std::invalid_argument when params.dt is 0 or base_inertia is not finite and >= 0.
  int add_angular_momentum_task(const Vector3d& weight, const Vector3d& base_inertia);
  int num_tasks() const noexcept { return static_cast<int>(tasks_.size()); }

  // ---- runtime (noexcept, allocation-free) ----------------------------------------------------
  // Every call taking a task index checks it: an index that add_*_task() did not return
  // (negative, or >= num_tasks()) changes nothing and the call returns false (a bool, not a
  // precondition: a noexcept real-time call must not have undefined behaviour for a bad index).
  /// Target L_target of an angular momentum task [kg m^2/s], world.
  bool set_angular_momentum_target(int task, const Vector3d& l) noexcept;
  /// Target pose: CoM tasks use the position, base-orientation tasks the rotation. Not checked
  /// for finiteness here: solve() reports a non-finite target as kInvalidInput.
  bool set_target(int task, const Pose& target) noexcept;
  bool set_target_position(int task, const Vector3d& p) noexcept;
  bool set_target_rotation(int task, const Matrix3d& r) noexcept;
  /// The task's weights (its first 3 entries for the 3-row tasks). Returns false for a weight
  /// that is negative or not finite, and then stores it as NaN: solve() reports kInvalidInput
  /// while the task is enabled, until a valid weight is set (a NaN weight used to become 0 and
  /// the solve "converged" 0.1 m from the target).
  bool set_weight(int task, const Vector6d& weight) noexcept;
  bool set_enabled(int task, bool enabled) noexcept;
  /// Upper bound [m] on the distance the kinematic tree can put between the points two tasks
  /// place (a frame task's frame origin, a CoM task's CoM) whatever the joints and the base:
  /// the sum, along the tree path between them, of each joint's lever (a revolute joint moves a
  /// point on a circle about its axis, a prismatic one along its range), the CoM as the mass
  /// average of its bodies' bounds. +inf when either task places no point (orientation and
  /// angular momentum tasks) or an index is out of range. solve() uses it at the iteration cap:
  /// two enabled tasks with full position weights whose targets are farther apart than this
  /// (plus their tolerances) cannot both be met, so the status is kUnreachable.
  double reach_bound(int task_a, int task_b) const noexcept;
  /// Nominal joint positions of the posture task (default: the model's neutral joints).
  /// Ignored unless it has num_joints() entries.
  void set_posture(const Eigen::Ref<const Eigen::VectorXd>& q_nominal) noexcept;
  void set_posture_gain(double gain) noexcept;

  /// Moves q toward all targets; returns the status. q.joints must have num_joints() entries and
  /// should be within the joint limits (otherwise the limits pull them back in).
  IkResult solve(Configuration& q) noexcept;

  /// Error of a task after the last solve(), on its selected axes (position part in [m],
  /// orientation part in [rad]; target frame for frame tasks, world for the others; [kg m^2/s]
  /// for an angular momentum task, at the configuration before the last step). A NaN vector
  /// for an index out of range.
  const Vector6d& task_error(int task) const noexcept {
    return valid(task) ? tasks_[static_cast<std::size_t>(task)].error : no_task_error_;
  }
  /// The task's type; kNone for an index out of range.
  IkTaskType task_type(int task) const noexcept {
    return valid(task) ? tasks_[static_cast<std::size_t>(task)].type : IkTaskType::kNone;
  }
  /// Kinematics at the configuration of the last solve()'s final iterate, or of the last
  /// update_kinematics().
  const Kinematics& kinematics() const noexcept { return kin_; }
  /// Puts kinematics() at q (e.g. the commanded configuration before the first solve()).
  void update_kinematics(const Configuration& q) noexcept { kin_.update(q); }
  /// update_kinematics(q), and the work of one step at q without taking it (q, the targets and
  /// the weights unchanged; task_error() is then at q): every workspace and code path of a step
  /// is touched, so that the first solve() after it does not pay for cold memory (a real-time
  /// loop's first cycle; WholeBodyController::reset). Ignored when q has the wrong joint count.
  void warm_up(const Configuration& q) noexcept;
  const WholeBodyIkParams& params() const noexcept { return params_; }

 private:
  struct Task {
    IkTaskType type = IkTaskType::kFrame;
    int frame = -1;
    int rows = 6;  // 3 for CoM and base orientation
    bool enabled = true;
    Vector6d weight = Vector6d::Zero();
    Pose target;                          // angular momentum task: L_target in target.position
    Vector3d inertia = Vector3d::Zero();  // angular momentum task: diag(I_model)
    Vector6d error = Vector6d::Zero();    // selected-axis error (unweighted)
    Vector6d rhs = Vector6d::Zero();      // weighted error sqrt(W) e
    std::vector<int> support;             // velocity indices where the Jacobian can be non-zero
  };
  int add_task(Task t);
  bool valid(int task) const noexcept { return task >= 0 && task < num_tasks(); }
  /// Whether task `t` pins a point in all three directions (a CoM task, or a frame task, with
  /// every position weight > 0 and the task enabled).
  bool pins_point(const Task& t) const noexcept;
  /// Whether two targets are farther apart than reach_bound() allows (see kUnreachable).
  bool out_of_reach() const noexcept;
  /// Bound of reach_bound() between the point `p` of body `bp` and the point `q` of body `bq`
  /// (each in its body's frame).
  double point_bound(int bp, const Vector3d& p, int bq, const Vector3d& q) const;
  /// A task's reach bound to every body's CoM point mass-averaged, or to a frame point.
  double task_bound(const Task& a, const Task& b) const;
  /// Task errors at the current kinematics; returns E = 1/2 sum e^T W e.
  double errors(IkResult& res) noexcept;
  /// Weighted task Jacobians on their supports, and the normal equations h = h_ + u_ u_^T, rhs_
  /// (h_: the sparse tasks, the damping and the posture in the tree storage of tree_; u_: the
  /// dense tasks' weighted Jacobians transposed); `soft`: include the angular momentum tasks (the
  /// first step of a solve).
  void assemble(double lambda, bool soft) noexcept;
  // assemble()'s body, inlined into its portable and AVX2 + FMA forms.
  void assemble_body(double lambda, bool soft) noexcept;
  void assemble_avx2(double lambda, bool soft) noexcept;
  /// Solves the bounded damped least squares step into dq_; returns whether a bound is active.
  /// At most `passes` linear solves, counted in `solves`. `first`: the first step of a solve()
  /// (the later ones start from the last step's active set where it sits on its bounds).
  bool bounded_step(int passes, bool first, int& solves) noexcept;
  /// g_ = H x_ - rhs_ (the gradient of bounded_step's model at x_), gabs_ its terms' magnitudes.
  void model_gradient() noexcept;

  const RobotModel* model_;
  WholeBodyIkParams params_;
  Kinematics kin_;
  std::vector<Task> tasks_;
  int nv_;
  // A frame task's weighted Jacobian on its support, row-major 6 x support (raw row stride).
  Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor> jr_;
  Matrix3Xd j3_;
  Matrix6Xd cmm_;       // centroidal momentum matrix workspace (angular momentum tasks)
  Eigen::VectorXd dv_;  // q (-) q_start of the current solve
  Configuration q_start_;
  bool has_momentum_task_ = false;
  // Normal matrix h_ + u_ u_^T: h_ the lower triangle in tree_'s compact storage (entries of a
  // velocity and its ancestors: the limb tasks touch only their chain and the base), u_ nv x 3
  // per dense task (CoM, angular momentum; nu_ columns in use by the last assemble()).
  TreeLowRankSolver tree_;
  Eigen::VectorXd h_;
  Eigen::MatrixXd u_;
  int nu_ = 0;
  Eigen::VectorXd rhs_, dq_, x_, g_, gabs_, z_, lo_, hi_, q_nominal_, q_lo_, q_hi_;
  std::vector<char> fixed_;
  // bounded_step's active set: the bound each fixed joint is at (+1 upper, -1 lower, 0 free),
  // kept from one step to the next within a solve().
  std::vector<signed char> side_;
  bool simd_ = false;  // assemble() through assemble_avx2 (the CPU has AVX2 and FMA)
  // reach_bound() of every pair of tasks, max_tasks x max_tasks (+inf: no bound).
  Eigen::MatrixXd reach_;
  Vector6d no_task_error_ = Vector6d::Constant(std::numeric_limits<double>::quiet_NaN());
};

}  // namespace mcpc::robot

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/robot/detail/whole_body_ik_impl.hpp"
#endif
