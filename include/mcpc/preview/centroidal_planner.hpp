// 6-DoF centroidal preview planner (paper Sec. III-A, eq. 3-7, Table I).
//
// Six independent jerk-input triple integrators: the CoM axes x, y, z with output
// [c_*, m c''_*] (eq. 3) and the base-orientation ZYX Euler angles alpha = [roll, pitch, yaw]
// with output [alpha_*, I_* alpha''_*] (eq. 7, approximation (6): L ~ I omega, omega ~ alpha').
// Each axis uses the preview law u = -K x + sum_i F_i y_ref[k+i] (eq. 5) with gains computed once
// at construction. The horizon's reference samples live in a ReferenceRing: per control cycle the
// caller pushes only the samples that became visible (about control_dt / horizon_dt of one).
//
// Departures from the paper, and why:
// - The control period (2 ms in the paper) may differ from the horizon period (5 ms): the state
//   is integrated exactly over control_dt, and the references at t + i horizon_dt are linearly
//   interpolated between the two grid samples around them, so nothing is quantized to 5 ms.
// - Positions are stored relative to an anchor (the CoM at reset()), so the numerics do not
//   depend on where the robot stands; outputs are absolute again.
// - The gravity-inclusive wrench of eq. (9) is reported with its moment about the planned CoM,
//   not about the world origin (the same wrench, but free of the c x f cancellation far from the
//   origin); shift it with shift_moment() if another point is wanted.
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include <Eigen/Dense>
#include <vector>

#include "mcpc/math/dare.hpp"
#include "mcpc/math/types.hpp"
#include "mcpc/preview/preview_controller.hpp"
#include "mcpc/preview/reference_ring.hpp"

namespace mcpc {

/// Parameters of the centroidal planner; defaults are the paper's (Table I) for HRP-5P.
struct CentroidalPlannerParams {
  double mass = 105.0;  ///< robot mass m [kg] (HRP-5P, Appendix A)
  /// Diagonal of the constant centroidal inertia I of eq. (6) [kg m^2]. The paper does not give
  /// it; these are estimates for a 105 kg, 1.8 m humanoid in its nominal crouch. Take yours from
  /// the robot model's composite inertia about the CoM.
  Vector3d inertia = Vector3d(15.0, 13.0, 3.5);
  double q_linear_position = 2e2;   ///< Q_L(1,1): CoM position error weight [1/m^2] (Table I)
  double q_linear_wrench = 5e-4;    ///< Q_L(2,2): resultant force error weight [1/N^2] (Table I)
  double r_linear = 1e-8;           ///< R_L: CoM jerk weight [s^6/m^2] (Table I)
  double q_angular_position = 1e2;  ///< Q_A(1,1): Euler angle error weight [1/rad^2] (Table I)
  double q_angular_wrench = 5e-3;   ///< Q_A(2,2): resultant moment error weight [1/(N m)^2]
  double r_angular = 1e-8;          ///< R_A: Euler angle jerk weight [s^6/rad^2] (Table I)
  double horizon_dt = 0.005;        ///< Delta tau: horizon sampling period [s] (Table I)
  int horizon_steps = 400;          ///< N_h: previewed samples, 2.0 s / Delta tau (Table I)
  double control_dt = 0.002;        ///< control period [s] (Sec. V-A: 2 ms)
  DareOptions dare = {};            ///< Riccati solver options
  /// Reuse the feed-forward sums sum_i F_i y_{g+i} of one horizon interval in every control
  /// cycle that falls in it, and carry the sum over the next window into the next interval
  /// (the window moves by one sample). With 2 ms / 5 ms a cycle costs 2/5 of the six dot
  /// products of length N_h on average instead of all of them. false: recompute every cycle.
  bool reuse_feedforward = true;

  /// Throws std::invalid_argument naming the first invalid field and its value.
  void validate() const;
};

/// One reference sample of the horizon (what the motion layer supplies, Sec. V-B/C).
struct CentroidalReference {
  Vector3d com = Vector3d::Zero();     ///< c^ref [m], world
  Vector3d euler = Vector3d::Zero();   ///< alpha^ref, ZYX Euler angles [rad] (paper: zero)
  Vector6d wrench = Vector6d::Zero();  ///< resultant wrench reference [N, N m] (paper: zero)
};

/// Planned centroidal state r^p with its derivatives.
struct CentroidalPlanState {
  Vector3d com = Vector3d::Zero();         ///< c [m]
  Vector3d com_vel = Vector3d::Zero();     ///< c' [m/s]
  Vector3d com_acc = Vector3d::Zero();     ///< c'' [m/s^2]
  Vector3d euler = Vector3d::Zero();       ///< alpha [rad], ZYX: [roll, pitch, yaw]
  Vector3d euler_rate = Vector3d::Zero();  ///< alpha' [rad/s]
  Vector3d euler_acc = Vector3d::Zero();   ///< alpha'' [rad/s^2]
};

enum class PlannerStatus {
  kOk,
  kReferenceStarved,  ///< the caller had not pushed every visible sample; the newest was held
  /// A sample pushed since the last step was not finite, or the newest sample of the horizon is
  /// such a substitute (the source still returns invalid samples): the newest valid one took its
  /// place.
  kInvalidReference,
  /// The step's result would be non-finite or beyond kMaxPlanMagnitude (a state set far out with
  /// set_state(), gains too large for the samples): the step is not taken, the planned state is
  /// held (time advances).
  kOutOfRange,
};

/// "ok", "reference starved", "invalid reference", "out of range" ("unknown" otherwise).
constexpr const char* to_string(PlannerStatus s) noexcept {
  switch (s) {
    case PlannerStatus::kOk:
      return "ok";
    case PlannerStatus::kReferenceStarved:
      return "reference starved";
    case PlannerStatus::kInvalidReference:
      return "invalid reference";
    case PlannerStatus::kOutOfRange:
      return "out of range";
  }
  return "unknown";
}

/// Largest magnitude of an entry of a reference sample (CoM relative to the anchor [m], Euler
/// angles [rad], wrench [N, N m]) and of the planned state. A sample beyond it is invalid, replaced
/// like a NaN one (kInvalidReference): finite references of 1e308 m overflowed the preview sums
/// into a NaN plan, and references a little smaller into a plan of 1e308 m, both with kOk. A step
/// whose result would leave it is not taken (kOutOfRange). 1e150 keeps finite every square the
/// later stages form (the wrench solvers' |w|^2 overflows beyond about 1e154); no robot's
/// reference comes within a hundred orders of magnitude of it.
inline constexpr double kMaxPlanMagnitude = 1e150;

struct PlannerOutput {
  PlannerStatus status = PlannerStatus::kOk;
  double time = 0.0;                 ///< time of the planned state [s]
  CentroidalPlanState planned;       ///< r^p at `time`
  Vector6d jerk = Vector6d::Zero();  ///< optimal input [c'''; alpha'''] of the step (eq. 5)
  /// Planned resultant wrench w-bar^p = [m c''; I alpha''] [N, N m] (eq. 2, 3b, 7b).
  Vector6d resultant_wrench = Vector6d::Zero();
  /// Gravity-inclusive contact wrench w^p of eq. (9): [f-bar + m g; n-bar], moment about the
  /// planned CoM [N, N m]. This is what the contacts must provide.
  Vector6d contact_wrench = Vector6d::Zero();
};

/// Moves the moment of wrench w = [f; n] from point `from` to point `to` (both [m], world):
/// n_to = n_from + (from - to) x f.
inline Vector6d shift_moment(const Vector6d& w, const Vector3d& from, const Vector3d& to) noexcept {
  Vector6d out = w;
  out.tail<3>() += (from - to).cross(w.head<3>());
  return out;
}

class CentroidalPlanner {
 public:
  using Params = CentroidalPlannerParams;
  using AxisController = PreviewController<3, 1, 2>;

  /// Validates params, computes the gains of the six axes and allocates the reference ring.
  /// Throws std::invalid_argument on invalid parameters.
  explicit CentroidalPlanner(const Params& params = {});

  /// Starts a new plan at time t0 [s] from `initial`; the reference ring is emptied, so the
  /// caller then pushes the horizon (see needs_reference()). The CoM becomes the anchor.
  /// Returns false and changes nothing if `initial` or t0 is not finite, or an entry of
  /// `initial` other than its CoM is beyond kMaxPlanMagnitude.
  bool reset(const CentroidalPlanState& initial, double t0 = 0.0) noexcept;

  /// True while the ring lacks a sample the next update() will look at.
  bool needs_reference() const noexcept { return next_index_ <= window_last_index(); }
  /// Time [s] of the sample push_reference() expects next.
  double next_reference_time() const noexcept { return t0_ + next_index_ * params_.horizon_dt; }
  /// Appends the sample for next_reference_time(). Returns false (and ignores the sample) when
  /// the ring is already full up to the horizon's end. A non-finite sample (or one with an entry
  /// beyond kMaxPlanMagnitude, relative to the anchor for the CoM) is replaced by the
  /// newest valid one (the current plan if there is none), false is returned and update() reports
  /// kInvalidReference until a valid sample is pushed after it, so one bad sample can neither
  /// poison the horizon nor stall the caller's push loop, and a source that keeps returning bad
  /// samples is flagged on every cycle, not only on those that pull a sample. noexcept, no
  /// allocation.
  bool push_reference(const CentroidalReference& ref) noexcept;

  /// One control period: jerk from eq. (5) per axis, exact integration over control_dt; the
  /// output is also kept in output(). Its input is the reference ring (push_reference()).
  /// noexcept, no allocation, bounded time (12 to 24 dot products of length N_h). Never returns
  /// a plan that is non-finite or beyond kMaxPlanMagnitude (kOutOfRange).
  const PlannerOutput& update() noexcept;
  /// The output of the last update() (a default PlannerOutput before the first).
  const PlannerOutput& output() const noexcept { return out_; }
  /// update() before 0.2 (the same period; the output returned as a copy).
  [[deprecated("use const PlannerOutput& update()")]] PlannerOutput step() noexcept {
    return update();
  }

  /// Replaces the planned state (e.g. with r^d integrated from the projected wrench, eq. 10).
  void set_state(const CentroidalPlanState& s) noexcept;
  /// The planned state r^p at time().
  CentroidalPlanState state() const noexcept;
  double time() const noexcept { return t0_ + static_cast<double>(k_) * params_.control_dt; }

  /// Recompute the gains for a new mass m [kg] or inertia diagonal [kg m^2] (e.g. the robot
  /// picked up a load). Not for the control loop (Riccati solves, about 100 us); the plan state
  /// and the reference ring are kept. Throws std::invalid_argument on an invalid value.
  void set_mass(double mass);
  void set_inertia(const Vector3d& inertia);

  const Params& params() const noexcept { return params_; }
  /// The preview controller of axis i: 0-2 CoM x, y, z; 3-5 roll, pitch, yaw. The three CoM
  /// axes share one (same mass, same weights). Throws std::out_of_range outside 0-5.
  const AxisController& axis_controller(int i) const {
    return axes_.at(static_cast<size_t>(i >= 0 && i < 3 ? 0 : (i >= 3 && i < 6 ? i - 2 : 99)));
  }

 private:
  static constexpr int kRows = 12;  // 0-5: positions (CoM rel. anchor, Euler), 6-11: wrench
  AxisController::Params axis_params(int axis) const;
  // The preview controller of `axis` for `inertia` (mass or I_*); throws naming the planner
  // fields and their values when the Riccati equation has no usable solution.
  AxisController make_axis(int axis, double inertia) const;
  void build_gains();
  void copy_gains(int slot);
  Eigen::Index grid_index() const noexcept;
  double grid_fraction() const noexcept;
  Eigen::Index window_last_index() const noexcept {
    return grid_index() + params_.horizon_steps + 1;
  }

  // Gains are stored per slot: 0 = the three CoM axes (the same system and weights, hence the
  // same gains: one Riccati solve and one gain row instead of three), 1-3 = roll, pitch, yaw.
  static constexpr int kSlots = 4;
  Params params_;
  std::vector<AxisController> axes_;  // one per slot
  using SlotGains = Eigen::Matrix<double, kSlots, Eigen::Dynamic, Eigen::RowMajor>;
  SlotGains fp_;  // position preview gains
  SlotGains fw_;  // wrench preview gains
  // Feed-forward sums of one kind (positions or wrenches) at grid index `grid`: d0(a) = F_a . the
  // window's samples g+1 .. g+N (the law at grid fraction 0), d1(a) = F_a . samples g+2 .. g+N+1
  // (fraction 1). The d1 of grid g is the d0 of grid g + 1: the same gains over the same samples.
  struct WindowSums {
    Eigen::Index grid = -2;  // -2: nothing cached (gains changed, reset)
    bool has0 = false;
    bool has1 = false;
    Vector6d d0 = Vector6d::Zero();
    Vector6d d1 = Vector6d::Zero();
  };
  // Feed-forward of the six axes at grid index g and fraction s from the ring rows
  // first_row .. first_row + 5 and the gains f, through `sums` (the sum of Eq. 5).
  Vector6d feedforward(WindowSums& sums, int first_row, const SlotGains& f, Eigen::Index g,
                       double s) noexcept;
  WindowSums position_sums_;
  WindowSums wrench_sums_;
  Eigen::Matrix<double, 6, 3> k_gain_;
  Eigen::Matrix3d a_ctrl_;  // triple integrator over control_dt
  Eigen::Vector3d b_ctrl_;
  ReferenceRing<kRows> ring_;
  Eigen::Matrix<double, 3, 6> x_;  // column a: [p, p', p''] of axis a, positions rel. anchor
  Vector3d anchor_ = Vector3d::Zero();
  double t0_ = 0.0;
  long k_ = 0;
  Eigen::Index next_index_ = 1;
  Eigen::Index last_nonzero_wrench_ = -1;  // newest sample index with a nonzero wrench
  bool invalid_since_step_ = false;        // a non-finite sample was replaced since update()
  bool newest_substituted_ = false;        // the newest sample in the ring is such a substitute
  PlannerOutput out_;                      // the last update()'s
  CentroidalReference hold_sample() const noexcept;
};

}  // namespace mcpc

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/preview/detail/centroidal_planner_impl.hpp"
#endif
