// The constrained centroidal MPC (mcpc/mpc/centroidal_mpc.hpp) at a low rate feeding the preview
// planner's references: the hierarchical scheme of the paper's future work (Sec. VI; issue 32).
//
// Every 1 / rate seconds, and whenever the contact set C^d changes, update() fills the MPC's
// horizon from the motion (C^d at the interval starts, the motion's references at their ends)
// and solves it from the planner's state r^p. reference(t) then returns the MPC's plan at t (CoM,
// Euler angles, and the resultant wrench [m c''; I alpha''] of its interval: zero-order hold) for
// t inside the last converged plan, the motion's own reference otherwise (before the first plan,
// after a failed solve, beyond the plan's end). The preview planner pulls each sample once, when
// it becomes visible (2 s ahead), so its horizon holds the plans of the last 2 s.
//
// Same thread as the control loop: update() costs one MPC solve (about 0.2 ms warm at N = 20 on
// the ladder set, docs/mpc.md) in the cycles that replan, nothing otherwise. noexcept and
// allocation-free after construction.
#pragma once

#include "mcpc/config/abi.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "mcpc/config/params.hpp"
#include "mcpc/control/motion_input.hpp"
#include "mcpc/motion/motion.hpp"
#include "mcpc/mpc/centroidal_mpc.hpp"
#include "mcpc/preview/reference_source.hpp"

namespace mcpc {

struct MpcReferenceParams {
  CentroidalMpcParams mpc;  ///< the MPC (CentroidalMpcParams::from_planner for the same weights)
  double rate = 20.0;       ///< replanning rate [Hz], in (0, 1e4]

  /// Throws std::invalid_argument naming the field and the value (mpc.* by the MPC itself).
  void validate() const {
    param::in_open_closed("MpcReferenceParams", "rate", rate, 0.0, 1e4, "Hz");
    mpc.validate();
  }
};

class MpcReferenceSource final : public CentroidalReferenceSource {
 public:
  /// Keeps references to `motion` and `base` (the motion's own references; both must outlive
  /// this). Allocates (the MPC, a MotionInput for the horizon's contacts). Throws
  /// std::invalid_argument on invalid parameters.
  MpcReferenceSource(const motion::Motion& motion, const CentroidalReferenceSource& base,
                     const MpcReferenceParams& params)
      : params_((params.validate(), params)),
        base_(base),
        ahead_(motion),
        mpc_(params.mpc),
        starts_(static_cast<std::size_t>(params.mpc.horizon_steps) + 1) {}
  MpcReferenceSource(const MpcReferenceSource&) = delete;
  MpcReferenceSource& operator=(const MpcReferenceSource&) = delete;

  /// Replans at time t [s] from the planner's state `from` when a replan is due (1 / rate after
  /// the last one, or `contact_mask` differs from the last replan's, or force). Returns whether
  /// it solved. noexcept, allocation-free.
  bool update(double t, const CentroidalPlanState& from, unsigned contact_mask,
              bool force = false) noexcept {
    if (!force && has_replanned_ && t < next_replan_ - 1e-12 && contact_mask == mask_) {
      return false;
    }
    const double dt = params_.mpc.horizon_dt;
    for (int k = 0; k < mpc_.horizon_steps(); ++k) {
      ahead_.update(t + k * dt);
      mpc_.set_sample(k, ahead_.contacts(), base_.reference(t + (k + 1) * dt));
    }
    last_ = mpc_.solve(from, true);
    ++updates_;
    if (last_.status == MpcStatus::kConverged) {
      t0_ = t;
      starts_[0] = from;
      for (int k = 0; k < mpc_.horizon_steps(); ++k)
        starts_[static_cast<std::size_t>(k) + 1] = mpc_.planned(k);
      valid_ = true;
    } else {
      valid_ = false;  // the motion's references until the next converged plan
      ++failures_;
    }
    has_replanned_ = true;
    mask_ = contact_mask;
    next_replan_ = t + 1.0 / params_.rate;
    return true;
  }

  CentroidalReference reference(double t) const noexcept override {
    const double dt = params_.mpc.horizon_dt;
    const int n = mpc_.horizon_steps();
    if (!valid_ || !(t >= t0_) || t > t0_ + n * dt) return base_.reference(t);
    const int k = std::min(n - 1, static_cast<int>(std::floor((t - t0_) / dt)));
    const CentroidalPlanState& s = starts_[static_cast<std::size_t>(k)];
    const CentroidalPlanState& pk = mpc_.planned(k);
    const double tau = t - t0_ - k * dt;
    CentroidalReference r;
    r.com = s.com + tau * s.com_vel + 0.5 * tau * tau * pk.com_acc;
    r.euler = s.euler + tau * s.euler_rate + 0.5 * tau * tau * pk.euler_acc;
    r.wrench << params_.mpc.mass * pk.com_acc, params_.mpc.inertia.cwiseProduct(pk.euler_acc);
    return r;
  }

  /// MotionInput::set_environment_motion_known of the horizon's contacts (default: true).
  void set_environment_motion_known(bool known) noexcept {
    ahead_.set_environment_motion_known(known);
  }
  const CentroidalMpc& mpc() const noexcept { return mpc_; }
  const MpcResult& last_result() const noexcept { return last_; }
  int updates() const noexcept { return updates_; }    ///< solves so far
  int failures() const noexcept { return failures_; }  ///< solves that did not converge
  bool has_plan() const noexcept { return valid_; }
  const MpcReferenceParams& params() const noexcept { return params_; }

 private:
  MpcReferenceParams params_;
  const CentroidalReferenceSource& base_;
  sim::MotionInput ahead_;  // C^d along the horizon
  CentroidalMpc mpc_;
  std::vector<CentroidalPlanState> starts_;  // the plan's state at each interval start
  MpcResult last_;
  double t0_ = 0.0;
  double next_replan_ = 0.0;
  unsigned mask_ = 0;
  bool has_replanned_ = false;
  bool valid_ = false;
  int updates_ = 0;
  int failures_ = 0;
};

}  // namespace mcpc
