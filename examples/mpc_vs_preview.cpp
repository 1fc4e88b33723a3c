// Sec. V-G at the centroidal level: the preview planner + projection (eq. 5, 9-10) against the
// constrained centroidal MPC (include/mcpc/mpc/centroidal_mpc.hpp) on the same motion: the same
// references, the same contact sequence C^d, the planner's mass, inertia and weights.
//
//   mpc_vs_preview [--rate HZ] [--steps N] [--horizon S] MOTION.yaml...
//   (default: examples/motions/handrail_stairs.yaml, ladder.yaml, walk_flat.yaml, cartwheel.yaml)
//
// Trajectory generation only (no plant, no robot, no feedback), three rows per motion:
// * preview: the Controller's planner and projection with r^a = r^d (what sim::run_scenario does
//   with trajectory_only, the cartwheel's mode);
// * mpc: the MPC alone, replanned every 1 / rate s (and at every change of C^d) from its own
//   plan's state, the plan played back at the control period (zero-order-hold wrench);
// * mpc+prev: the hierarchical scheme of the paper's future work: the preview row, with the
//   MPC's plan (CoM, Euler angles, resultant wrench) as the planner's references, replanned the
//   same way from the planner's state r^p.
// Per planner, over the motion's duration: the mean projection error of the planned resultant
// wrench onto the cones of C^d(t) (force / moment, and the mean relative residual), the mean
// |c''| and |L| = |I alpha'| of the plan, the final |c - c^ref|, and the time per update (p50 /
// max) with the total against the motion's duration. The paper's Sec. V-G figures are printed
// beside them where it gives them; the time per update of mpc+prev is the MPC's. Not the
// paper's V-G table itself: that one is measured on the robot with feedback (mcpc-sim), which
// the MPC is not wired into yet (docs/mpc.md).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>
#include <vector>

#include "mcpc/contact/wrench_distribution.hpp"
#include "mcpc/control/controller.hpp"
#include "mcpc/control/motion_input.hpp"
#include "mcpc/motion/motion_file.hpp"
#include "mcpc/mpc/centroidal_mpc.hpp"
#include "mcpc/sim/scenario_simulation.hpp"

namespace {

using namespace mcpc;
using Clock = std::chrono::steady_clock;

struct Row {
  double err_f = 0.0, err_n = 0.0, rel = 0.0, max_rel = 0.0;  // projection of the planned wrench
  double acc = 0.0, momentum = 0.0;                           // mean |c''|, |I alpha'|
  double final_ref = 0.0;                                     // |c - c^ref| at the end [m]
  double p50_us = 0.0, max_us = 0.0, total_s = 0.0;           // time per update, total
  int updates = 0, cycles = 0, not_converged = 0;
};

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1))];
}

// Plan state at time t of interval k (starting state s, zero-order-hold acceleration a).
CentroidalPlanState advance(const CentroidalPlanState& s, const Vector3d& acc, const Vector3d& aacc,
                            double tau) {
  CentroidalPlanState o = s;
  o.com = s.com + tau * s.com_vel + 0.5 * tau * tau * acc;
  o.com_vel = s.com_vel + tau * acc;
  o.com_acc = acc;
  o.euler = s.euler + tau * s.euler_rate + 0.5 * tau * tau * aacc;
  o.euler_rate = s.euler_rate + tau * aacc;
  o.euler_acc = aacc;
  return o;
}

// The MPC's plan as the preview planner's references (the paper's future work: the MPC at a
// low rate, the preview control at the control rate): CoM, Euler angles and the resultant wrench
// of the plan, zero-order hold within an interval; outside the plan the motion's own references.
class MpcReferences final : public CentroidalReferenceSource {
 public:
  MpcReferences(const CentroidalReferenceSource& base, const CentroidalMpc& mpc, double mass,
                const Vector3d& inertia)
      : base_(base),
        mpc_(mpc),
        mass_(mass),
        inertia_(inertia),
        starts_(static_cast<std::size_t>(mpc.horizon_steps()) + 1) {}
  // After a converged mpc.solve() from `from` at time t.
  void take(double t, const CentroidalPlanState& from) {
    t0_ = t;
    starts_[0] = from;
    for (int k = 0; k < mpc_.horizon_steps(); ++k)
      starts_[static_cast<std::size_t>(k) + 1] = mpc_.planned(k);
    valid_ = true;
  }
  void drop() { valid_ = false; }
  CentroidalReference reference(double t) const noexcept override {
    const double dt = mpc_.params().horizon_dt;
    const int n = mpc_.horizon_steps();
    if (!valid_ || t < t0_ || t > t0_ + n * dt) return base_.reference(t);
    const int k = std::min(n - 1, static_cast<int>(std::floor((t - t0_) / dt)));
    const CentroidalPlanState& pk = mpc_.planned(k);
    const CentroidalPlanState s =
        advance(starts_[static_cast<std::size_t>(k)], pk.com_acc, pk.euler_acc, t - t0_ - k * dt);
    CentroidalReference r;
    r.com = s.com;
    r.euler = s.euler;
    r.wrench << mass_ * s.com_acc, inertia_.cwiseProduct(s.euler_acc);
    return r;
  }

 private:
  const CentroidalReferenceSource& base_;
  const CentroidalMpc& mpc_;
  double mass_;
  Vector3d inertia_;
  std::vector<CentroidalPlanState> starts_;
  double t0_ = 0.0;
  bool valid_ = false;
};

// Fills the MPC's horizon from time t (C^d at the interval starts, the motion's references at
// their ends) and solves from `from`; returns the time it took [us].
double replan(CentroidalMpc& mpc, sim::MotionInput& ahead, const CentroidalReferenceSource& refs,
              double t, const CentroidalPlanState& from, MpcStatus* status) {
  const Clock::time_point a = Clock::now();
  const double dt = mpc.params().horizon_dt;
  for (int k = 0; k < mpc.horizon_steps(); ++k) {
    ahead.update(t + k * dt);
    mpc.set_sample(k, ahead.contacts(), refs.reference(t + (k + 1) * dt));
  }
  *status = mpc.solve(from, true).status;
  return 1e-3 * static_cast<double>(
                    std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - a).count());
}

// The preview planner + projection (eq. 5, 9-10) through the Controller, trajectory generation
// only (r^a = r^d, as sim::run_scenario does for the cartwheel). hierarchical: its references
// come from the MPC, replanned every 1 / rate s (and at every change of C^d) from the planner's
// state r^p.
Row pipeline_row(const motion::Motion& m, const sim::ScenarioOptions& opt, bool hierarchical,
                 const CentroidalMpcParams& mp, double rate) {
  const CentroidalPlannerParams& pp = opt.controller.planner;
  const motion::ContactSequence& seq = m.sequence;
  sim::MotionInput now(m), ahead(m);
  const CentroidalReferenceSource& base = now.references();
  CentroidalMpc mpc(mp);
  MpcReferences from_mpc(base, mpc, pp.mass, pp.inertia);
  Controller controller(opt.controller);
  const double dt = pp.control_dt;
  const double t0 = seq.start_time();
  const double t_end = seq.end_time();
  const CentroidalReference r0 = base.reference(t0);
  const Vector3d zero = Vector3d::Zero();
  CentroidalState tracked = CentroidalState::from_euler(r0.com, zero, r0.euler, zero);
  Row row;
  std::vector<double> times, mpc_times;
  unsigned mask = ~0u;
  double next_replan = t0;
  auto plan_mpc = [&](double t, const CentroidalPlanState& from) {
    MpcStatus st = MpcStatus::kInvalidInput;
    const double us = replan(mpc, ahead, base, t, from, &st);
    mpc_times.push_back(us);
    if (st == MpcStatus::kConverged) {
      from_mpc.take(t, from);
    } else {
      from_mpc.drop();  // the motion's references until the next converged plan
      ++row.not_converged;
    }
    next_replan = t + 1.0 / rate;
  };
  const CentroidalReferenceSource& refs =
      hierarchical ? static_cast<const CentroidalReferenceSource&>(from_mpc) : base;
  if (hierarchical) {
    CentroidalPlanState s0;
    s0.com = r0.com;
    s0.euler = r0.euler;
    plan_mpc(t0, s0);  // before the reset pulls the first 2 s of samples
  }
  controller.reset(tracked, refs, t0);
  ControllerInput in;
  in.contacts = &now.contacts();
  for (long c = 0;; ++c) {
    const double t = t0 + static_cast<double>(c) * dt;
    if (t > t_end + 1e-9) break;
    now.update(t);
    if (hierarchical && c > 0 && (t >= next_replan - 1e-12 || now.contact_mask() != mask)) {
      plan_mpc(t, controller.planner().state());
    }
    mask = now.contact_mask();
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const motion::LimbTarget target = seq.limb_target(l, t);
      ControllerLimbInput& li = in.limbs[static_cast<std::size_t>(l)];
      li.desired_position = target.sample.pose.position;
      li.desired_rotation = target.sample.pose.rotation;
      li.measured_wrench = Vector6d::Zero();
    }
    in.actual = tracked;
    const ControllerOutput& out = controller.update(in, refs);
    tracked = out.desired;
    if (out.status != ControllerStatus::kOk) ++row.not_converged;
    const Vector6d d = out.planned_wrench - out.projected_wrench;
    row.err_f += d.head<3>().norm();
    row.err_n += d.tail<3>().norm();
    Vector6d wp = out.planned_wrench;
    wp(2) += pp.mass * kGravity;
    const double rel = d.norm() / std::max(wp.norm(), 1e-12);
    row.rel += rel;
    row.max_rel = std::max(row.max_rel, rel);
    row.acc += out.planned.com_acc.norm();
    row.momentum += pp.inertia.cwiseProduct(out.planned.euler_rate).norm();
    row.final_ref = (out.planned.com - base.reference(out.time).com).norm();
    const double us = out.times.reference + out.times.preview + out.times.projection;
    times.push_back(us);
    row.total_s += 1e-6 * us;
    ++row.cycles;
  }
  for (const double us : mpc_times)
    row.total_s += 1e-6 * us;
  const double n = std::max(row.cycles, 1);
  row.err_f /= n;
  row.err_n /= n;
  row.rel /= n;
  row.acc /= n;
  row.momentum /= n;
  const std::vector<double>& shown = hierarchical ? mpc_times : times;
  row.updates = static_cast<int>(shown.size());
  row.p50_us = percentile(shown, 0.5);
  row.max_us = shown.empty() ? 0.0 : *std::max_element(shown.begin(), shown.end());
  return row;
}

// The MPC alone: replanned every 1 / rate s (and at every change of C^d) from its own plan, the
// plan played back at the control period.
Row mpc_row(const motion::Motion& m, const sim::ScenarioOptions& opt, const CentroidalMpcParams& p,
            double rate) {
  const CentroidalPlannerParams& pp = opt.controller.planner;
  const int steps = p.horizon_steps;
  CentroidalMpc mpc(p);
  sim::MotionInput now(m), ahead(m);  // C^d at the current time, and along the horizon
  const CentroidalReferenceSource& refs = now.references();
  contact::ContactWrenchSolver projector;
  const double dt = pp.control_dt;
  const double t0 = m.sequence.start_time();
  const double t_end = m.sequence.end_time();
  // The plan: interval starts s_k (s_0 the state at the replan) and accelerations.
  std::vector<CentroidalPlanState> starts(static_cast<std::size_t>(steps) + 1);
  CentroidalPlanState state;
  const CentroidalReference r0 = refs.reference(t0);
  state.com = r0.com;
  state.euler = r0.euler;
  double plan_t0 = 0.0;
  bool have_plan = false;
  unsigned mask = ~0u;
  double next_replan = t0;
  Row row;
  std::vector<double> times;
  for (long c = 0;; ++c) {
    const double t = t0 + static_cast<double>(c) * dt;
    if (t > t_end + 1e-9) break;
    now.update(t);
    const contact::ContactSet& cd = now.contacts();
    if (!have_plan || t >= next_replan - 1e-12 || now.contact_mask() != mask) {
      const Clock::time_point a = Clock::now();
      for (int k = 0; k < steps; ++k) {
        ahead.update(t + k * p.horizon_dt);
        mpc.set_sample(k, ahead.contacts(), refs.reference(t + (k + 1) * p.horizon_dt));
      }
      const MpcResult res = mpc.solve(state, true);
      const double us =
          1e-3 *
          static_cast<double>(
              std::chrono::duration_cast<std::chrono::nanoseconds>(Clock::now() - a).count());
      times.push_back(us);
      row.total_s += 1e-6 * us;
      ++row.updates;
      if (res.status != MpcStatus::kConverged) ++row.not_converged;
      starts[0] = state;
      for (int k = 0; k < steps; ++k)
        starts[static_cast<std::size_t>(k) + 1] = mpc.planned(k);
      plan_t0 = t;
      have_plan = true;
      mask = now.contact_mask();
      next_replan = t + 1.0 / rate;
    }
    const int k = std::min(steps - 1, static_cast<int>(std::floor((t - plan_t0) / p.horizon_dt)));
    const double tau = t - plan_t0 - k * p.horizon_dt;
    const CentroidalPlanState& pk = mpc.planned(k);
    state = advance(starts[static_cast<std::size_t>(k)], pk.com_acc, pk.euler_acc, tau);
    // The planned wrench about the planned CoM (as the preview's w^p), projected on C^d(t).
    const Vector6d wp = shift_moment(mpc.contact_wrench(k), mpc.moment_point(k), state.com);
    const contact::WrenchResult& sol = projector.solve(cd, wp, state.com);
    const Vector6d d = wp - sol.resultant;
    row.err_f += d.head<3>().norm();
    row.err_n += d.tail<3>().norm();
    row.rel += sol.relative_residual;
    row.max_rel = std::max(row.max_rel, sol.relative_residual);
    row.acc += state.com_acc.norm();
    row.momentum += pp.inertia.cwiseProduct(state.euler_rate).norm();
    row.final_ref = (state.com - refs.reference(t).com).norm();
    ++row.cycles;
  }
  const double n = std::max(row.cycles, 1);
  row.err_f /= n;
  row.err_n /= n;
  row.rel /= n;
  row.acc /= n;
  row.momentum /= n;
  row.p50_us = percentile(times, 0.5);
  row.max_us = times.empty() ? 0.0 : *std::max_element(times.begin(), times.end());
  return row;
}

void print(const char* who, const Row& r, double duration) {
  std::printf(
      "  %-9s %7.3f N %7.3f Nm %6.2f%% (max %6.2f%%) %7.3f m/s2 %7.3f Nms %7.1f mm %9.1f us "
      "%9.1f us %7.3f s / %.1f s  (%d updates, %d not converged)\n",
      who, r.err_f, r.err_n, 100.0 * r.rel, 100.0 * r.max_rel, r.acc, r.momentum, 1e3 * r.final_ref,
      r.p50_us, r.max_us, r.total_s, duration, r.updates, r.not_converged);
}

}  // namespace

int main(int argc, char** argv) {
  double rate = 20.0, horizon = 3.0;
  int steps = 20;
  std::vector<std::string> files;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--rate" && i + 1 < argc) {
      rate = std::atof(argv[++i]);
    } else if (a == "--steps" && i + 1 < argc) {
      steps = std::atoi(argv[++i]);
    } else if (a == "--horizon" && i + 1 < argc) {
      horizon = std::atof(argv[++i]);
    } else if (a == "--help" || a == "-h") {
      std::printf("usage: mpc_vs_preview [--rate HZ] [--steps N] [--horizon S] MOTION.yaml...\n");
      return 0;
    } else {
      files.push_back(a);
    }
  }
  if (!(rate > 0.0) || steps < 1 || !(horizon > 0.0)) {
    std::fprintf(stderr, "mpc_vs_preview: --rate, --steps and --horizon must be positive\n");
    return 2;
  }
  if (files.empty()) {
    for (const char* name : {"handrail_stairs", "ladder", "walk_flat", "cartwheel"})
      files.push_back(std::string(MCPC_SOURCE_DIR) + "/examples/motions/" + name + ".yaml");
  }
  std::printf(
      "MPC: %d intervals over %.2f s, replanned at %.1f Hz and at every change of C^d\n"
      "columns: planned-wrench projection error (force, moment, mean and max relative), mean "
      "|c''|, mean |I alpha'|, final |c - c^ref|, time per update p50 and max, total time / "
      "motion duration\n",
      steps, horizon, rate);
  try {
    for (const std::string& f : files) {
      const motion::Motion m = motion::load_motion_file(f);
      const sim::ScenarioOptions opt = sim::paper_scenario_options(m);
      const double duration = m.sequence.end_time() - m.sequence.start_time();
      std::printf("%s\n", f.substr(f.find_last_of('/') + 1).c_str());
      CentroidalMpcParams mp = CentroidalMpcParams::from_planner(opt.controller.planner);
      mp.horizon_steps = steps;
      mp.horizon_dt = horizon / steps;
      mp.max_iterations = 200;
      print("preview", pipeline_row(m, opt, false, mp, rate), duration);
      print("mpc", mpc_row(m, opt, mp, rate), duration);
      print("mpc+prev", pipeline_row(m, opt, true, mp, rate), duration);
      if (f.find("handrail_stairs") != std::string::npos) {
        std::printf("  paper V-G (robot, with feedback): preview 2.2 N / 4.4 Nm, MPC 0 / 0\n");
      } else if (f.find("ladder") != std::string::npos) {
        std::printf("  paper V-G (robot, with feedback): preview 0 / 0, MPC 0 / 0\n");
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mpc_vs_preview: %s\n", e.what());
    return 2;
  }
  return 0;
}
