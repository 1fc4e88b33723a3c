#pragma once
#include "mcpc/preview/centroidal_planner.hpp"

#include <charconv>
#include <cmath>
#include <stdexcept>
#include <string>

#include "mcpc/config/params.hpp"
#include "mcpc/math/lti.hpp"

namespace mcpc {

namespace detail {

// Shortest text that reads back as the same double ("1e-60", "0.0005").
MCPC_INLINE std::string shortest(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof(buf), v);
  return std::string(buf, r.ptr);
}

// Every entry finite and within kMaxPlanMagnitude (maxCoeff alone may skip a NaN).
template <typename Derived>
bool within_plan_range(const Eigen::MatrixBase<Derived>& m) noexcept {
  return m.allFinite() && m.cwiseAbs().maxCoeff() <= kMaxPlanMagnitude;
}

// Grid positions closer than this (in horizon periods) to an integer count as on the grid, so
// that 0.002 s / 0.005 s rounding does not produce fractions of 1e-16.
constexpr double kGridEps = 1e-9;

}  // namespace detail
using namespace detail;

MCPC_COLD MCPC_INLINE void CentroidalPlannerParams::validate() const {
  constexpr const char* kOwner = "CentroidalPlannerParams";
  param::positive(kOwner, "mass", mass, "kg");
  param::positive(kOwner, "inertia.x", inertia.x(), "kg m^2");
  param::positive(kOwner, "inertia.y", inertia.y(), "kg m^2");
  param::positive(kOwner, "inertia.z", inertia.z(), "kg m^2");
  // Without a position weight the cost does not see the position and velocity at all: those
  // modes are unobservable at lambda = 1 and the Riccati equation has no stabilizing solution
  // (the plan would never converge to the reference).
  param::require(q_linear_position > 0.0 && std::isfinite(q_linear_position), kOwner,
                 "q_linear_position", q_linear_position,
                 "finite and > 0 (without a CoM position weight the plan never converges to the "
                 "reference)");
  param::non_negative(kOwner, "q_linear_wrench", q_linear_wrench);
  param::positive(kOwner, "r_linear", r_linear);
  param::require(q_angular_position > 0.0 && std::isfinite(q_angular_position), kOwner,
                 "q_angular_position", q_angular_position,
                 "finite and > 0 (without an orientation weight the plan never converges to the "
                 "reference)");
  param::non_negative(kOwner, "q_angular_wrench", q_angular_wrench);
  param::positive(kOwner, "r_angular", r_angular);
  param::positive(kOwner, "horizon_dt", horizon_dt, "s");
  param::positive(kOwner, "control_dt", control_dt, "s");
  // The gains are optimal for a jerk held over horizon_dt; held longer, the same feedback
  // overshoots (Table I's linear axis: closed-loop spectral radius 0.9914 at control_dt =
  // horizon_dt, 1.017 at 2 horizon_dt) and destabilizes the plan. Below horizon_dt every sample
  // is interpolated.
  if (!(control_dt <= horizon_dt)) {
    param::fail(kOwner, "control_dt", control_dt,
                "<= horizon_dt = " + param::format_value(horizon_dt), "s");
  }
  param::int_in(kOwner, "horizon_steps", horizon_steps, 1, 100000);
  param::int_at_least(kOwner, "dare.max_iterations", dare.max_iterations, 1);
  // Doubling stopped at a relative change tol leaves an error of about tol^2, which must stay
  // below the 1e-6 residual a solution is accepted with.
  param::in_open_closed(kOwner, "dare.tolerance", dare.tolerance, 0.0, kDareMaxTolerance);
}

MCPC_INLINE CentroidalPlanner::CentroidalPlanner(const Params& params)
    : params_((params.validate(), params)), ring_(params.horizon_steps + 1) {
  fp_.resize(kSlots, params_.horizon_steps);  // every entry is written by build_gains()
  fw_.resize(kSlots, params_.horizon_steps);
  const auto ctrl = discretize_zoh(triple_integrator(1.0), params_.control_dt);
  a_ctrl_ = ctrl.a;
  b_ctrl_ = ctrl.b;
  build_gains();
  reset(CentroidalPlanState{});
}

MCPC_INLINE CentroidalPlanner::AxisController::Params CentroidalPlanner::axis_params(
    int axis) const {
  const bool linear = axis < 3;
  AxisController::Params p;
  p.q = Eigen::Vector2d(linear ? params_.q_linear_position : params_.q_angular_position,
                        linear ? params_.q_linear_wrench : params_.q_angular_wrench)
            .asDiagonal();
  p.r << (linear ? params_.r_linear : params_.r_angular);
  p.dt = params_.horizon_dt;
  p.horizon = params_.horizon_steps;
  p.dare = params_.dare;
  return p;
}

MCPC_INLINE CentroidalPlanner::AxisController CentroidalPlanner::make_axis(int axis,
                                                                           double inertia) const {
  // The Riccati solver only knows matrices; name the planner fields that made them.
  try {
    return AxisController(triple_integrator(inertia), axis_params(axis));
  } catch (const std::invalid_argument& e) {
    std::string os =
        "CentroidalPlannerParams: no usable preview gains for axis " + std::to_string(axis) + " (";
    if (axis < 3) {
      os += "mass = " + shortest(inertia) +
            ", q_linear_position = " + shortest(params_.q_linear_position) +
            ", q_linear_wrench = " + shortest(params_.q_linear_wrench) +
            ", r_linear = " + shortest(params_.r_linear);
    } else {
      os += std::string("inertia.") + "xyz"[axis - 3] + " = " + shortest(inertia) +
            ", q_angular_position = " + shortest(params_.q_angular_position) +
            ", q_angular_wrench = " + shortest(params_.q_angular_wrench) +
            ", r_angular = " + shortest(params_.r_angular);
    }
    os += ", horizon_dt = " + shortest(params_.horizon_dt) + "): " + e.what();
    throw std::invalid_argument(os);
  }
}

MCPC_INLINE void CentroidalPlanner::build_gains() {
  axes_.clear();
  axes_.reserve(kSlots);
  // Slot 0 serves the CoM axes x, y, z (axis 0's parameters are theirs), slots 1-3 the angles.
  for (int slot = 0; slot < kSlots; ++slot) {
    axes_.push_back(
        make_axis(slot == 0 ? 0 : slot + 2, slot == 0 ? params_.mass : params_.inertia(slot - 1)));
    copy_gains(slot);
  }
}

MCPC_INLINE void CentroidalPlanner::copy_gains(int slot) {
  const AxisController& c = axes_[static_cast<size_t>(slot)];
  if (slot == 0) {
    for (int a = 0; a < 3; ++a)
      k_gain_.row(a) = c.feedback_gain();
  } else {
    k_gain_.row(slot + 2) = c.feedback_gain();
  }
  const auto& f = c.preview_gains();  // [F_1 ... F_N], each 1 x 2 = [position, wrench]
  for (int i = 0; i < params_.horizon_steps; ++i) {
    fp_(slot, i) = f(0, 2 * i);
    fw_(slot, i) = f(0, 2 * i + 1);
  }
  // Sums formed with the old gains must not be carried on.
  position_sums_ = WindowSums{};
  wrench_sums_ = WindowSums{};
}

MCPC_INLINE void CentroidalPlanner::set_mass(double mass) {
  param::positive("CentroidalPlannerParams", "mass", mass, "kg");
  // The three CoM axes share one controller: a failure leaves the planner as it was.
  AxisController next = make_axis(0, mass);
  params_.mass = mass;
  axes_[0] = std::move(next);
  copy_gains(0);
}

MCPC_INLINE void CentroidalPlanner::set_inertia(const Vector3d& inertia) {
  param::all_positive("CentroidalPlannerParams", "inertia", inertia, "kg m^2");
  // All three axes or none: a failing axis leaves the planner as it was.
  std::vector<AxisController> next;
  next.reserve(3);
  for (int a = 3; a < 6; ++a)
    next.push_back(make_axis(a, inertia(a - 3)));
  params_.inertia = inertia;
  for (int slot = 1; slot < kSlots; ++slot) {
    axes_[static_cast<size_t>(slot)] = std::move(next[static_cast<size_t>(slot - 1)]);
    copy_gains(slot);
  }
}

MCPC_INLINE bool CentroidalPlanner::reset(const CentroidalPlanState& initial, double t0) noexcept {
  if (!std::isfinite(t0) || !initial.com.allFinite() || !within_plan_range(initial.com_vel) ||
      !within_plan_range(initial.com_acc) || !within_plan_range(initial.euler) ||
      !within_plan_range(initial.euler_rate) || !within_plan_range(initial.euler_acc)) {
    return false;
  }
  anchor_ = initial.com;
  t0_ = t0;
  k_ = 0;
  position_sums_ = WindowSums{};
  wrench_sums_ = WindowSums{};
  next_index_ = 1;
  last_nonzero_wrench_ = -1;
  invalid_since_step_ = false;
  newest_substituted_ = false;
  ring_.clear();
  set_state(initial);
  return true;
}

MCPC_INLINE void CentroidalPlanner::set_state(const CentroidalPlanState& s) noexcept {
  x_.block<1, 3>(0, 0) = (s.com - anchor_).transpose();
  x_.block<1, 3>(1, 0) = s.com_vel.transpose();
  x_.block<1, 3>(2, 0) = s.com_acc.transpose();
  x_.block<1, 3>(0, 3) = s.euler.transpose();
  x_.block<1, 3>(1, 3) = s.euler_rate.transpose();
  x_.block<1, 3>(2, 3) = s.euler_acc.transpose();
}

MCPC_INLINE CentroidalPlanState CentroidalPlanner::state() const noexcept {
  CentroidalPlanState s;
  s.com = anchor_ + x_.block<1, 3>(0, 0).transpose();
  s.com_vel = x_.block<1, 3>(1, 0).transpose();
  s.com_acc = x_.block<1, 3>(2, 0).transpose();
  s.euler = x_.block<1, 3>(0, 3).transpose();
  s.euler_rate = x_.block<1, 3>(1, 3).transpose();
  s.euler_acc = x_.block<1, 3>(2, 3).transpose();
  return s;
}

MCPC_INLINE Eigen::Index CentroidalPlanner::grid_index() const noexcept {
  const double pos = static_cast<double>(k_) * params_.control_dt / params_.horizon_dt;
  return static_cast<Eigen::Index>(std::floor(pos + kGridEps));
}

MCPC_INLINE double CentroidalPlanner::grid_fraction() const noexcept {
  const double pos = static_cast<double>(k_) * params_.control_dt / params_.horizon_dt;
  const double s = pos - static_cast<double>(grid_index());
  return s < kGridEps ? 0.0 : s;
}

MCPC_INLINE CentroidalReference CentroidalPlanner::hold_sample() const noexcept {
  CentroidalReference hold;
  if (ring_.size() > 0) {
    const auto s = ring_.newest();
    hold.com = anchor_ + s.segment<3>(0);
    hold.euler = s.segment<3>(3);
    hold.wrench = s.segment<6>(6);
  } else {
    const CentroidalPlanState now = state();
    hold.com = now.com;
    hold.euler = now.euler;
  }
  return hold;
}

MCPC_INLINE bool CentroidalPlanner::push_reference(const CentroidalReference& in) noexcept {
  if (next_index_ > window_last_index()) return false;
  const bool finite = within_plan_range(in.com - anchor_) && within_plan_range(in.euler) &&
                      within_plan_range(in.wrench);
  const CentroidalReference ref = finite ? in : hold_sample();
  invalid_since_step_ = invalid_since_step_ || !finite;
  newest_substituted_ = !finite;
  Eigen::Matrix<double, kRows, 1> s;
  s.segment<3>(0) = ref.com - anchor_;
  s.segment<3>(3) = ref.euler;
  s.segment<6>(6) = ref.wrench;
  if (!ref.wrench.isZero(0.0)) last_nonzero_wrench_ = next_index_;
  ring_.push(s);
  ++next_index_;
  return finite;
}

MCPC_INLINE Vector6d CentroidalPlanner::feedforward(WindowSums& sums, int first_row,
                                                    const SlotGains& f, Eigen::Index g,
                                                    double s) noexcept {
  // The sum of Eq. (5) off the grid: the reference at t + i dtau lies a fraction s past sample
  // g + i, so
  // the feed-forward is (1 - s) d0 + s d1 (the law interpolated between the two grid samples).
  if (!params_.reuse_feedforward) sums.grid = -2;
  if (sums.grid != g) {
    const bool carry = sums.grid == g - 1 && sums.has1;  // the window moved by one sample
    if (carry) sums.d0 = sums.d1;
    sums.has0 = carry;
    sums.has1 = false;
    sums.grid = g;
  }
  using Row = Eigen::Map<const Eigen::Matrix<double, 1, Eigen::Dynamic>>;
  const int n = params_.horizon_steps;
  auto slot = [](int a) { return a < 3 ? 0 : a - 2; };  // the CoM axes share slot 0
  if (!sums.has0) {
    for (int a = 0; a < 6; ++a)
      sums.d0(a) = Row(f.row(slot(a)).data(), n).dot(Row(ring_.row(first_row + a), n));
    sums.has0 = true;
  }
  if (s == 0.0) return sums.d0;
  if (!sums.has1) {
    for (int a = 0; a < 6; ++a)
      sums.d1(a) = Row(f.row(slot(a)).data(), n).dot(Row(ring_.row(first_row + a) + 1, n));
    sums.has1 = true;
  }
  return (1.0 - s) * sums.d0 + s * sums.d1;
}

MCPC_INLINE const PlannerOutput& CentroidalPlanner::update() noexcept {
  PlannerOutput& out = out_;  // every field is written below
  out.status = PlannerStatus::kOk;
  if (needs_reference()) {
    // Hold the newest sample (or the current plan if there is none) rather than read stale data.
    out.status = PlannerStatus::kReferenceStarved;
    const CentroidalReference hold = hold_sample();
    while (needs_reference())
      push_reference(hold);
  }
  // With control_dt < horizon_dt most cycles pull no sample: flagging only the cycles that
  // pushed a bad one called 60 of 100 cycles of an always-NaN source kOk.
  if (invalid_since_step_ || newest_substituted_) out.status = PlannerStatus::kInvalidReference;
  invalid_since_step_ = false;
  // The ring now holds samples g+1 .. g+N+1; sample g+i is column i-1.
  const Eigen::Index g = grid_index();
  const double s = grid_fraction();
  const bool use_wrench = last_nonzero_wrench_ >= g + 1;
  Vector6d u = feedforward(position_sums_, 0, fp_, g, s);
  if (use_wrench) u += feedforward(wrench_sums_, 6, fw_, g, s);
  for (int a = 0; a < 6; ++a)  // state feedback, k_gain_ has a row per axis
    u(a) -= k_gain_.row(a).dot(x_.col(a));
  Eigen::Matrix<double, 3, 6> next;
  for (int a = 0; a < 6; ++a)
    next.col(a) = mat3_vec(a_ctrl_, x_.col(a).data()) + b_ctrl_ * u(a);
  ++k_;
  // A step whose state or wrench would leave kMaxPlanMagnitude (or not be finite) is not taken.
  const Vector3d wrench_lin = params_.mass * next.block<1, 3>(2, 0).transpose();
  const Vector3d wrench_ang = params_.inertia.cwiseProduct(next.block<1, 3>(2, 3).transpose());
  const bool in_range = within_plan_range(u) && within_plan_range(next) &&
                        within_plan_range(wrench_lin) && within_plan_range(wrench_ang);
  if (in_range) {
    x_ = next;
    out.jerk = u;
  } else {
    out.status = PlannerStatus::kOutOfRange;
    out.jerk.setZero();
  }

  out.time = time();
  out.planned = state();
  out.resultant_wrench.head<3>() = params_.mass * out.planned.com_acc;
  out.resultant_wrench.tail<3>() = params_.inertia.cwiseProduct(out.planned.euler_acc);
  out.contact_wrench = out.resultant_wrench;
  out.contact_wrench.head<3>() += params_.mass * gravity_up();
  return out;
}

}  // namespace mcpc
