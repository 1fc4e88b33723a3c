// Centroidal closed-loop test bench: the Controller drives a CentroidalPlant through contact
// phases. Used by the controller tests and benchmarks (and the same loop as the examples).
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "mcpc/contact/nnls.hpp"
#include "mcpc/controller.hpp"
#include "mcpc/sim/centroidal_plant.hpp"

namespace mcpc::test {

/// A phase of a scenario: from `start` [s] on, these contacts and this CoM reference.
struct BenchPhase {
  double start = 0.0;
  contact::ContactSet contacts{8};
  Vector3d com_ref = Vector3d::Zero();
};

/// Piecewise-constant CoM reference switched with the phases (the paper's rule, Sec. V-B).
class PhaseReference final : public CentroidalReferenceSource {
 public:
  explicit PhaseReference(const std::vector<BenchPhase>& phases) : phases_(phases) {}
  CentroidalReference reference(double t) const noexcept override {
    CentroidalReference r;
    r.com = phases_.front().com_ref;
    for (const BenchPhase& p : phases_) {
      if (t >= p.start) r.com = p.com_ref;
    }
    return r;
  }

 private:
  const std::vector<BenchPhase>& phases_;
};

struct BenchOptions {
  double duration = 4.0;             ///< [s]
  double push_time = -1.0;           ///< [s]; < 0: no push
  Vector3d push = Vector3d::Zero();  ///< CoM velocity change [m/s]
  bool check_cones = true;           ///< check every applied wrench against its cone
};

struct BenchResult {
  bool all_ok = true;  ///< every update() returned kOk
  int steps = 0;
  double final_com_error = 0.0;        ///< |c^a - c^ref| at the end [m] (true state)
  double max_com_error = 0.0;          ///< max |c^a - c^ref| over the last phase's last second
  double final_tilt = 0.0;             ///< |log(R^a)| at the end [rad]
  double max_cone_distance = 0.0;      ///< worst distance of an applied wrench to its cone
  double max_cone_distance_rel = 0.0;  ///< the same relative to the wrench norm
  std::vector<double> update_us;       ///< total time of every update() [us]
};

/// Controller parameters of the bench: the paper's defaults, plus what a force-driven rigid-body
/// plant needs that a joint-position-controlled robot gets from its IK: orientation feedback
/// (Table III has K_PA = K_DA = 0; the bench uses the ladder set's 1000 / 333, Sec. V) and, for
/// model errors, the CoM integral term.
inline ControllerParams bench_params(bool with_integral = true) {
  ControllerParams p;
  const CentroidalFeedbackParams ladder = CentroidalFeedbackParams::ladder();
  p.feedback.kp.tail<3>() = ladder.kp.tail<3>();
  p.feedback.kd.tail<3>() = ladder.kd.tail<3>();
  if (with_integral) p.com_integral_gain = Vector3d::Constant(2000.0);
  return p;
}

/// Runs the loop: estimator = plant.measured_state(), F/T = plant.measured_wrench(), limb
/// commands = the controller's w_i^d applied at the contact frames.
inline BenchResult run_bench(Controller& controller, CentroidalPlant& plant,
                             const std::vector<BenchPhase>& phases, const BenchOptions& opt) {
  BenchResult res;
  const double dt = controller.params().planner.control_dt;
  CentroidalState init = CentroidalState::from_euler(phases.front().com_ref, Vector3d::Zero(),
                                                     Vector3d::Zero(), Vector3d::Zero());
  plant.reset(init);
  controller.reset(init);
  PhaseReference refs(phases);
  contact::NnlsSolver cone_solver(contact::NnlsParams{6, 256, 0});
  ControllerInput in;
  const int steps = static_cast<int>(std::lround(opt.duration / dt));
  res.update_us.reserve(static_cast<std::size_t>(steps));
  bool pushed = false;
  for (int k = 0; k < steps; ++k) {
    const double t = k * dt;
    std::size_t phase = 0;
    for (std::size_t i = 0; i < phases.size(); ++i) {
      if (t >= phases[i].start) phase = i;
    }
    const contact::ContactSet& set = phases[phase].contacts;
    if (opt.push_time >= 0.0 && !pushed && t >= opt.push_time) {
      plant.apply_velocity_change(opt.push);
      pushed = true;
    }
    in.actual = plant.measured_state();
    in.contacts = &set;
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const contact::Contact* c = set.find(l);
      auto& li = in.limbs[static_cast<std::size_t>(l)];
      if (c != nullptr) {
        li.desired_position = c->position();
        li.desired_rotation = c->rotation();
      }
      li.measured_wrench = plant.measured_wrench(l);
    }
    const ControllerOutput& out = controller.update(in, refs);
    res.all_ok = res.all_ok && out.status == ControllerStatus::kOk;
    res.update_us.push_back(out.times.total);
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const contact::Contact* c = set.find(l);
      LimbWrenchCommand cmd;
      if (c != nullptr) {
        cmd.active = true;
        cmd.point = c->position();
        cmd.rotation = c->rotation();
        cmd.wrench = out.limbs[static_cast<std::size_t>(l)].desired_wrench_world;
      }
      plant.set_limb_command(l, cmd);
    }
    plant.step(dt);
    if (opt.check_cones) {
      for (int l = 0; l < kNumStandardLimbs; ++l) {
        const contact::Contact* c = set.find(l);
        if (c == nullptr) continue;
        // Applied wrench: world axes, moment about the contact origin -> contact frame.
        const Vector6d local = c->world_to_local(plant.applied_wrench(l));
        const double d = c->cone_distance(local, cone_solver);
        res.max_cone_distance = std::max(res.max_cone_distance, d);
        res.max_cone_distance_rel =
            std::max(res.max_cone_distance_rel, d / std::max(1.0, local.norm()));
      }
    }
    const CentroidalState s = plant.true_state();
    const double err = (s.com - phases[phase].com_ref).norm();
    if (phase + 1 == phases.size() && t >= opt.duration - 1.0) {
      res.max_com_error = std::max(res.max_com_error, err);
    }
    res.final_com_error = err;
    res.final_tilt = so3::log(s.rotation).norm();
    ++res.steps;
  }
  return res;
}

}  // namespace mcpc::test
