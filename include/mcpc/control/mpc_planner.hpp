// The constrained centroidal MPC (mcpc/mpc/centroidal_mpc.hpp) in place of the preview planner:
// the MPC rows of the paper's Sec. V-G (its baseline [5]; issue 32, docs/mpc.md).
//
// Controller::update(input, plans) asks plan(t, dt, r^d) once per control period. When a replan
// is due (every period with rate = 0, the default; else 1 / rate after the last one, at every
// change of C^d and before the plan runs out) it fills the MPC's horizon from the motion (C^d at
// the interval starts t + k h, the motion's references at their ends t + (k + 1) h, h the MPC's
// interval) and solves it from r^d. Between solves the last converged plan is played back as
// the MPC models it (zero-order hold of the wrench over each interval: CoM and Euler angles
// quadratic, their rates linear in time), so the state handed to the controller at t + dt is
// the plan's, and the planned wrench is the plan's contact wrench of the interval holding
// [t, t + dt), G_k lambda_k, with its moment moved from the MPC's linearization point m_k to
// the planned CoM (the point the projection, eq. 9, takes it about). It is a sum of the cones'
// generators with lambda >= 0, so the projection returns it to the tolerance of the solvers.
// The controller integrates r^d from the projected wrench as it does for the preview plan; the
// next solve starts from that r^d.
//
// Moments (CentroidalMpc::set_moment_point): interval 0 about r^d's CoM moved on by its velocity
// over half the time until the next solve (dt with rate = 0), every later interval about the
// last converged plan's CoM in its middle where that plan reaches, else the MPC's default (the
// reference CoM). With the reference CoM throughout, the moment about the robot's CoM of the
// wrench the MPC planned was off by (m_k - c^p) x f, up to 20 N m on walk_flat, which tilted it
// by 13 deg (docs/mpc.md).
//
// A solve that does not converge (MpcStatus other than kConverged) is counted and its answer
// dropped: the previous converged plan is played on (its contacts are the old ones: the
// projection then does what it does for the preview plan). Before the first converged plan
// r^d is held at rest on the static wrench (PlannerStatus::kReferenceStarved).
//
// Same thread as the control loop: plan() costs one MPC solve in the periods that replan
// (0.2-0.4 ms warm at N = 20, docs/mpc.md), a playback otherwise. noexcept and allocation-free
// after construction.
#pragma once

#include "mcpc/config/abi.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "mcpc/config/params.hpp"
#include "mcpc/control/detail/timing.hpp"
#include "mcpc/control/motion_input.hpp"
#include "mcpc/motion/motion.hpp"
#include "mcpc/mpc/centroidal_mpc.hpp"
#include "mcpc/preview/reference_source.hpp"

namespace mcpc {

struct MpcPlannerParams {
  CentroidalMpcParams mpc;  ///< the MPC (CentroidalMpcParams::from_planner for the same weights)
  /// Replanning rate [Hz]: 0 = every control period (the default); else in (0, 1e4] with
  /// 1 / rate at most the MPC's horizon (horizon_steps x horizon_dt), so that a plan never has
  /// to be played beyond its end.
  double rate = 0.0;

  /// Throws std::invalid_argument naming the field and the value (mpc.* by the MPC itself).
  void validate() const {
    mpc.validate();
    const double horizon = mpc.horizon_steps * mpc.horizon_dt;
    if (!(rate == 0.0 || (rate > 0.0 && rate <= 1e4 && 1.0 / rate <= horizon))) {
      param::fail("MpcPlannerParams", "rate", rate,
                  "0 (every control period) or in (0, 1e4] with 1 / rate at most the horizon of " +
                      param::format_value(horizon) + " s",
                  "Hz");
    }
  }
};

class MpcPlanner final : public CentroidalPlanSource {
 public:
  /// Keeps references to `motion` and `references` (the motion's own references; both must
  /// outlive this). Allocates (the MPC, a MotionInput for the horizon's contacts, the plan).
  /// Throws std::invalid_argument on invalid parameters.
  MpcPlanner(const motion::Motion& motion, const CentroidalReferenceSource& references,
             const MpcPlannerParams& params)
      : params_((params.validate(), params)),
        references_(references),
        ahead_(motion),
        mpc_(params.mpc),
        starts_(static_cast<std::size_t>(params.mpc.horizon_steps) + 1),
        wrench_(static_cast<std::size_t>(params.mpc.horizon_steps)),
        point_(static_cast<std::size_t>(params.mpc.horizon_steps)) {}
  MpcPlanner(const MpcPlanner&) = delete;
  MpcPlanner& operator=(const MpcPlanner&) = delete;

  PlannerOutput plan(double t, double dt, const CentroidalPlanState& desired) noexcept override {
    const double h = params_.mpc.horizon_dt;
    const int n = mpc_.horizon_steps();
    solved_ = false;
    ahead_.update(t);
    const unsigned mask = ahead_.contact_mask();
    const bool due = !has_solved_ || params_.rate <= 0.0 || t >= next_replan_ - 1e-9 ||
                     mask != mask_ || !valid_ || t + dt > t0_ + n * h + 1e-9;
    if (due) {
      const detail::Clock::time_point a = detail::Clock::now();
      // Moments about the CoM the MPC expects over each interval (file comment): interval 0
      // about r^d moved on by its velocity over half the time until the next replan, the others
      // about the last converged plan's CoM in their middle (where it reaches that far).
      const double executed = params_.rate > 0.0 ? std::min(h, 1.0 / params_.rate) : dt;
      for (int k = 0; k < n; ++k) {
        ahead_.update(t + k * h);
        mpc_.set_sample(k, ahead_.contacts(), references_.reference(t + (k + 1) * h));
        Vector3d point;
        if (k == 0) {
          mpc_.set_moment_point(0, desired.com + 0.5 * executed * desired.com_vel);
        } else if (com_at(t + (k + 0.5) * h, point)) {
          mpc_.set_moment_point(k, point);
        }
      }
      last_ = mpc_.solve(desired, true);
      ++updates_;
      if (last_.status == MpcStatus::kConverged) {
        t0_ = t;
        starts_[0] = desired;
        for (int k = 0; k < n; ++k) {
          const std::size_t ki = static_cast<std::size_t>(k);
          starts_[ki + 1] = mpc_.planned(k);
          wrench_[ki] = mpc_.contact_wrench(k);
          point_[ki] = mpc_.moment_point(k);
        }
        max_kkt_error_ = std::max(max_kkt_error_, last_.kkt_error);
        valid_ = true;
      } else {
        ++failures_;
      }
      has_solved_ = true;
      mask_ = mask;
      next_replan_ = params_.rate > 0.0 ? t + 1.0 / params_.rate : t;
      solved_ = true;
      last_solve_us_ = detail::micros(a, detail::Clock::now());
    }
    PlannerOutput out;
    out.time = t + dt;
    const double mg = params_.mpc.mass * kGravity;
    if (!valid_) {  // no converged plan yet: r^d at rest on the static wrench
      out.status = PlannerStatus::kReferenceStarved;
      out.planned = desired;
      out.planned.com_vel.setZero();
      out.planned.com_acc.setZero();
      out.planned.euler_rate.setZero();
      out.planned.euler_acc.setZero();
      out.contact_wrench(2) = mg;
      return out;
    }
    // The interval holding [t, t + dt) (1e-9: t on an interval start, up to rounding).
    const int k = std::clamp(static_cast<int>(std::floor((t - t0_) / h + 1e-9)), 0, n - 1);
    const std::size_t ki = static_cast<std::size_t>(k);
    const CentroidalPlanState& s = starts_[ki];
    const CentroidalPlanState& e = starts_[ki + 1];  // its acceleration is interval k's
    const double tau = t + dt - t0_ - k * h;
    out.planned.com = s.com + tau * s.com_vel + 0.5 * tau * tau * e.com_acc;
    out.planned.com_vel = s.com_vel + tau * e.com_acc;
    out.planned.com_acc = e.com_acc;
    out.planned.euler = s.euler + tau * s.euler_rate + 0.5 * tau * tau * e.euler_acc;
    out.planned.euler_rate = s.euler_rate + tau * e.euler_acc;
    out.planned.euler_acc = e.euler_acc;
    out.contact_wrench = shift_moment(wrench_[ki], point_[ki], out.planned.com);
    out.resultant_wrench = out.contact_wrench;
    out.resultant_wrench(2) -= mg;
    return out;
  }

  /// MotionInput::set_environment_motion_known of the horizon's contacts (default: true).
  void set_environment_motion_known(bool known) noexcept {
    ahead_.set_environment_motion_known(known);
  }
  const CentroidalMpc& mpc() const noexcept { return mpc_; }
  const MpcResult& last_result() const noexcept { return last_; }
  bool solved_last() const noexcept { return solved_; }  ///< the last plan() solved the MPC
  double last_solve_us() const noexcept { return last_solve_us_; }  ///< its time [us]
  int updates() const noexcept { return updates_; }                 ///< solves so far
  int failures() const noexcept { return failures_; }  ///< solves that did not converge
  /// The largest MpcResult::kkt_error of the converged solves (relative, <= kMpcKktTolerance).
  double max_kkt_error() const noexcept { return max_kkt_error_; }
  bool has_plan() const noexcept { return valid_; }
  const MpcPlannerParams& params() const noexcept { return params_; }

 private:
  // The last converged plan's CoM at time `time` [s], if the plan reaches it.
  bool com_at(double time, Vector3d& com) const noexcept {
    const double h = params_.mpc.horizon_dt;
    const int n = mpc_.horizon_steps();
    if (!valid_ || !(time >= t0_) || time > t0_ + n * h) return false;
    const int k = std::min(n - 1, static_cast<int>(std::floor((time - t0_) / h)));
    const std::size_t ki = static_cast<std::size_t>(k);
    const double tau = time - t0_ - k * h;
    com = starts_[ki].com + tau * starts_[ki].com_vel + 0.5 * tau * tau * starts_[ki + 1].com_acc;
    return true;
  }

  MpcPlannerParams params_;
  const CentroidalReferenceSource& references_;
  sim::MotionInput ahead_;  // C^d along the horizon
  CentroidalMpc mpc_;
  // The last converged plan: the state at each interval start (starts_[k + 1] = planned(k),
  // whose acceleration is interval k's), the contact wrench of each interval and its moment point.
  std::vector<CentroidalPlanState> starts_;
  std::vector<Vector6d> wrench_;
  std::vector<Vector3d> point_;
  MpcResult last_;
  double t0_ = 0.0;
  double next_replan_ = 0.0;
  double last_solve_us_ = 0.0;
  double max_kkt_error_ = 0.0;
  unsigned mask_ = 0;
  bool has_solved_ = false;
  bool valid_ = false;
  bool solved_ = false;
  int updates_ = 0;
  int failures_ = 0;
};

}  // namespace mcpc
