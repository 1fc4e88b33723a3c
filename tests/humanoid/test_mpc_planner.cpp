// The constrained centroidal MPC in place of the preview planner on the humanoid in MuJoCo
// (include/mcpc/control/mpc_planner.hpp, mcpc-sim --planner mpc; Sec. V-G, docs/mpc.md): the
// closed loop walks without a fall, and every cycle's planned wrench is a nonnegative sum of the
// contacts' generators, so that its projection (eq. 9) moves it by no more than the projection's
// regularization allows.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "common/alloc_counter.hpp"
#include "mcpc/contact/nnls.hpp"
#include "mcpc/control/mpc_planner.hpp"
#include "mcpc/motion/motion_file.hpp"
#include "mcpc/mujoco/humanoid_simulation.hpp"
#include "mcpc/mujoco/mujoco_robot.hpp"

namespace mcpc {
namespace {

std::string motion_path(const std::string& name) {
  return std::string(MCPC_SOURCE_DIR) + "/examples/motions/" + name + ".yaml";
}

sim::HumanoidSimOptions mpc_options(const motion::Motion& m) {
  sim::HumanoidSimOptions opt;
  opt.controller = sim::humanoid_controller_params(m);
  opt.planner = sim::CentroidalPlannerKind::kMpc;  // every control period
  return opt;
}

// walk_flat's first 3.2 s (stand, the first step's lift-off, swing and touchdown, the second
// lift-off), the MPC solved every cycle from r^d. Per cycle, with lambda_0 the MPC's interval-0
// coefficients and G the generators of C^d about the planned CoM c^p (as the projection builds
// them):
//  * the planned contact wrench w^p is G lambda_0, lambda_0 >= 0, to rounding (1e-9 |w^p|): it
//    is feasible by construction;
//  * the projection minimizes |sqrt(W) (w^p - G lambda)|^2 + eps sum_i w_i |lambda_i|^2 (W its
//    wrench weights, w_i the contact weights); lambda_0 is a candidate, so its residual r obeys
//    |sqrt(W) r|^2 <= eps sum_i w_i |lambda_0,i|^2 + the optimality gap its KKT certificate allows
//    (nnls.hpp: 2 tol s (s + s*) with s, s* <= |sqrt(W) w^p| + sum_j n_j lambda_j; bounded here
//    by 4 tol S^2, S the larger of the two sums). That is "zero to the solvers' tolerance".
// And the loop allocates nothing, no cycle is anything but kOk, and the robot stays upright.
TEST(HumanoidMpcPlanner, WalksAndPlansWrenchesInTheCones) {
  const motion::Motion m = motion::load_motion_file(motion_path("walk_flat"));
  const sim::HumanoidSimOptions opt = mpc_options(m);
  sim::HumanoidLoop loop(m, opt);
  ASSERT_NE(loop.mpc_planner(), nullptr);
  ASSERT_EQ(loop.mpc(), nullptr);
  const MpcPlanner& planner = *loop.mpc_planner();
  const contact::ContactWrenchSolverParams& pp = loop.params().controller.projection;
  const double eps = pp.regularization;
  const Vector6d sqrt_w = pp.wrench_weight.cwiseSqrt();
  const double mg = loop.params().controller.planner.mass * kGravity;
  Eigen::MatrixXd g(6, 1024);
  double worst_cone = 0.0, worst_ratio = 0.0, max_tilt = 0.0;
  int not_ok = 0, cycles = 0, solves = 0;
  std::size_t allocations = 0;
  const int steps = 1600;
  for (int k = 0; k < steps; ++k) {
    std::size_t before = 0;
    {
      test::AllocationScope scope;
      const WholeBodyOutput& o = loop.step();
      before = scope.count();
      not_ok += o.status == WholeBodyStatus::kOk ? 0 : 1;
    }
    if (k >= 10) allocations += before;  // after the first cycles, as ClosedLoopAllocatesNothing
    const auto& gt = loop.robot().ground_truth();
    max_tilt = std::max(max_tilt, std::acos(std::clamp(gt.base_rotation(2, 2), -1.0, 1.0)) * 180.0 /
                                      3.14159265358979323846);
    ASSERT_TRUE(planner.solved_last()) << k;
    ASSERT_EQ(planner.last_result().status, MpcStatus::kConverged) << k;
    ++solves;
    const ControllerOutput& co = loop.controller().controller_output();
    const contact::ContactSet& set = loop.contacts();
    const Eigen::VectorXd lambda = planner.mpc().lambda(0);
    ASSERT_EQ(lambda.size(), set.num_generators()) << k;
    ASSERT_GE(lambda.minCoeff(), 0.0) << k;
    int c = 0;
    double weighted = 0.0;
    for (int i = 0; i < set.size(); ++i) {
      const int n = set[i].num_generators();
      set[i].world_generators(co.planned.com, g.middleCols(c, n));
      weighted += set[i].weight() * lambda.segment(c, n).squaredNorm();
      c += n;
    }
    Vector6d wp = co.planned_wrench;
    wp(2) += mg;
    const Vector6d cone = g.leftCols(c) * lambda - wp;
    worst_cone = std::max(worst_cone, cone.norm() / wp.norm());
    ASSERT_LE(cone.norm(), 1e-9 * wp.norm()) << k;
    const contact::WrenchResult& proj = loop.controller().controller().projection();
    double s_proj = sqrt_w.cwiseProduct(wp).norm(), s_mpc = s_proj;
    c = 0;
    for (int i = 0; i < set.size(); ++i) {
      for (int j = 0; j < set[i].num_generators(); ++j, ++c) {
        const double nj = std::sqrt(sqrt_w.cwiseProduct(g.col(c)).squaredNorm() + eps);
        s_proj += nj * proj.lambda(c);
        s_mpc += nj * lambda(c);
      }
    }
    const double s = std::max(s_proj, s_mpc);
    const Vector6d r = co.planned_wrench - co.projected_wrench;
    const double lhs = sqrt_w.cwiseProduct(r).squaredNorm();
    const double bound = eps * weighted + 4.0 * contact::kNnlsKktTolerance * s * s;
    worst_ratio = std::max(worst_ratio, lhs / bound);
    ASSERT_LE(lhs, bound) << k << ": |sqrt(W) r| " << std::sqrt(lhs) << ", bound "
                          << std::sqrt(bound);
    ++cycles;
  }
  EXPECT_EQ(cycles, steps);
  EXPECT_EQ(solves, planner.updates());
  EXPECT_EQ(planner.failures(), 0);
  EXPECT_LE(planner.max_kkt_error(), kMpcKktTolerance);
  EXPECT_EQ(not_ok, 0);
  EXPECT_EQ(allocations, 0u);
  // Upright: walk_flat's criterion of test_humanoid.cpp (5 deg; the preview: 0.88 deg).
  EXPECT_LE(max_tilt, 5.0);
  std::printf(
      "[ mpc planner ] %d cycles: |G lambda_0 - w^p| / |w^p| <= %.2e, |sqrt(W) r|^2 / bound <= "
      "%.2e, max tilt %.2f deg\n",
      cycles, worst_cone, worst_ratio, max_tilt);
}

// The same through run_humanoid (what mcpc-sim --planner mpc runs), at 50 Hz: no fall over the
// first 3.5 s, the summary's planner and MPC figures, and the planned projection error at the
// regularization's level (the mean of |w^p - w^p'| at most the mean bound above allows:
// sqrt(eps) |lambda_0| ~ 1e-3 x 200 N; measured 5e-4 N at 500 Hz).
TEST(HumanoidMpcPlanner, RunsAtALowerRateWithoutAFall) {
  const motion::Motion m = motion::load_motion_file(motion_path("walk_flat"));
  sim::HumanoidSimOptions opt = mpc_options(m);
  opt.mpc_rate = 50.0;
  opt.duration = 3.5;
  const sim::HumanoidRunResult r = sim::run_humanoid(m, opt);
  EXPECT_FALSE(r.fell) << r.fall_reason << " at " << r.fall_time << " s";
  EXPECT_TRUE(r.reached_end);
  EXPECT_LE(r.max_tilt_deg, 5.0);
  EXPECT_EQ(r.planner, sim::CentroidalPlannerKind::kMpc);
  EXPECT_EQ(r.mpc_failures, 0);
  // 50 Hz over 3.5 s: a solve at least every 0.02 s (175), and at most one more per change of
  // C^d (each restarts the period) and one for the rounding of the period to cycles.
  sim::MotionInput probe(m);
  int changes = 0;
  unsigned mask = 0;
  const double t0 = m.sequence.start_time(), dt = opt.controller.controller.planner.control_dt;
  for (int k = 0; k < static_cast<int>(std::lround(opt.duration / dt)); ++k) {
    probe.update(t0 + k * dt);
    if (k > 0 && probe.contact_mask() != mask) ++changes;
    mask = probe.contact_mask();
  }
  EXPECT_GE(changes, 2);
  EXPECT_GE(r.mpc_updates, 175);
  EXPECT_LE(r.mpc_updates, 175 + changes + 1);
  EXPECT_LE(r.mpc_max_kkt_error, kMpcKktTolerance);
  EXPECT_LE(r.planned_projection_force, 0.2);
  EXPECT_LE(r.planned_projection_moment, 0.2);
  const std::string j = sim::humanoid_summary_json(r);
  EXPECT_NE(j.find("\"planner\": \"mpc\""), std::string::npos) << j;
  std::printf("[ mpc planner 50 Hz ] %s\n", j.c_str());
}

std::string rejection(const MpcPlannerParams& p) {
  try {
    p.validate();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "accepted";
}

TEST(HumanoidMpcPlanner, BadParametersNameTheField) {
  MpcPlannerParams p;
  EXPECT_EQ(rejection(p), "accepted");
  p.rate = 1.0 / 3.0;  // one replan per horizon: the longest allowed
  EXPECT_EQ(rejection(p), "accepted");
  p.rate = -1.0;
  EXPECT_EQ(rejection(p).rfind("MpcPlannerParams.rate = -1", 0), 0u) << rejection(p);
  p.rate = 0.2;  // 5 s between replans, beyond the 3 s horizon
  EXPECT_EQ(rejection(p).rfind("MpcPlannerParams.rate = 0.2", 0), 0u) << rejection(p);
  p.rate = std::nan("");
  EXPECT_EQ(rejection(p).rfind("MpcPlannerParams.rate = nan", 0), 0u) << rejection(p);
  p = MpcPlannerParams{};
  p.mpc.horizon_steps = 0;
  EXPECT_NE(rejection(p).find("horizon_steps = 0"), std::string::npos) << rejection(p);
  const motion::Motion m = motion::load_motion_file(motion_path("walk_flat"));
  sim::MotionInput input(m);
  EXPECT_THROW(MpcPlanner(m, input.references(), p), std::invalid_argument);
  // The simulation's options: planner and the MPC planner's rate.
  sim::HumanoidSimOptions o;
  o.planner = sim::CentroidalPlannerKind::kMpc;
  o.mpc_rate = 0.2;
  try {
    o.validate();
    ADD_FAILURE() << "mpc_rate 0.2 accepted with a 3 s horizon";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("HumanoidSimOptions.mpc_rate = 0.2", 0), 0u) << e.what();
  }
  o.mpc_rate = 0.0;
  o.planner = static_cast<sim::CentroidalPlannerKind>(7);
  try {
    o.validate();
    ADD_FAILURE() << "planner 7 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("HumanoidSimOptions.planner = 7", 0), 0u) << e.what();
  }
  EXPECT_STREQ(sim::to_string(sim::CentroidalPlannerKind::kPreview), "preview");
  EXPECT_STREQ(sim::to_string(sim::CentroidalPlannerKind::kMpc), "mpc");
}

}  // namespace
}  // namespace mcpc
