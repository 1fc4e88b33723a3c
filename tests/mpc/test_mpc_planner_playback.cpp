// The MPC planner (include/mcpc/control/mpc_planner.hpp) without a robot: replanning when due,
// the zero-order-hold playback between solves, the planned wrench a nonnegative sum of the
// generators of C^d about the planned CoM in every period, and no allocation.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "common/alloc_counter.hpp"
#include "mcpc/control/mpc_planner.hpp"
#include "mcpc/motion/motion_file.hpp"

namespace {

using namespace mcpc;

motion::Motion walk() {
  return motion::load_motion_file(std::string(MCPC_SOURCE_DIR) +
                                  "/examples/motions/walk_flat.yaml");
}

MpcPlannerParams params(double rate) {
  MpcPlannerParams p;
  p.mpc = CentroidalMpcParams::from_planner(CentroidalPlannerParams{});
  p.rate = rate;
  return p;
}

// 50 Hz, the plan fed back as r^d (trajectory generation alone) over walk_flat's first 3 s:
//  * a solve at the first period, then every 10 periods (0.02 s) or at a change of C^d;
//  * between solves the state is the stored plan's: the next period starts where the last one
//    ended (r^d = r^p here), so the trajectory is continuous, its acceleration that of the
//    interval (constant over each of the MPC's 0.15 s intervals);
//  * every period's contact wrench is G(c^p) lambda_k for the interval k holding the period, with
//    lambda_k >= 0 the last solve's (to rounding, 1e-12 relative), and the resultant is it less
//    [m g; 0].
TEST(MpcPlanner, PlaysThePlanBackBetweenSolves) {
  const motion::Motion m = walk();
  sim::MotionInput input(m);
  MpcPlanner planner(m, input.references(), params(50.0));
  const double t0 = m.sequence.start_time(), dt = 0.002;
  const double h = planner.params().mpc.horizon_dt, mass = planner.params().mpc.mass;
  CentroidalPlanState r;
  r.com = input.references().reference(t0).com;
  r.euler = input.references().reference(t0).euler;
  unsigned mask = 0;
  int since = 0, expected_solves = 0, switches = 0;
  double t_solve = t0;
  Eigen::MatrixXd g(6, 512);
  std::size_t allocations = 0;
  for (int i = 0; i < 1500; ++i) {
    const double t = t0 + i * dt;
    input.update(t);
    const bool changed = i > 0 && input.contact_mask() != mask;
    switches += changed ? 1 : 0;
    const bool due = i == 0 || since >= 10 || changed;
    PlannerOutput out;
    {
      test::AllocationScope scope;
      out = planner.plan(t, dt, r);
      allocations += scope.count();
    }
    ASSERT_EQ(planner.solved_last(), due) << i;
    if (due) {
      ++expected_solves;
      since = 0;
      t_solve = t;
      ASSERT_EQ(planner.last_result().status, MpcStatus::kConverged) << i;
    }
    ++since;
    mask = input.contact_mask();
    ASSERT_EQ(out.status, PlannerStatus::kOk) << i;
    EXPECT_NEAR(out.time, t + dt, 1e-12);
    // The interval of the period and its lambda.
    const int k = static_cast<int>(std::floor((t - t_solve) / h + 1e-9));
    const Eigen::VectorXd lambda = planner.mpc().lambda(k);
    ASSERT_GE(lambda.minCoeff(), 0.0) << i;
    EXPECT_LE((out.planned.com_acc - planner.mpc().planned(k).com_acc).norm(), 1e-12) << i;
    // C^d of the interval's start: the MPC's columns.
    sim::MotionInput at(m);
    at.update(t_solve + k * h);
    const contact::ContactSet& set = at.contacts();
    ASSERT_EQ(set.num_generators(), lambda.size()) << i;
    int c = 0;
    for (int j = 0; j < set.size(); ++j) {
      const int n = set[j].num_generators();
      set[j].world_generators(out.planned.com, g.middleCols(c, n));
      c += n;
    }
    const Vector6d w = g.leftCols(c) * lambda;
    EXPECT_LE((w - out.contact_wrench).norm(), 1e-12 * out.contact_wrench.norm()) << i;
    Vector6d resultant = out.contact_wrench;
    resultant(2) -= mass * kGravity;
    EXPECT_LE((out.resultant_wrench - resultant).norm(), 1e-12 * out.contact_wrench.norm()) << i;
    // Continuity: the period starts where the last one ended (r = the previous r^p; a solve
    // starts its plan from r too), with the interval's acceleration held over it.
    EXPECT_LE(
        (out.planned.com - (r.com + dt * r.com_vel + 0.5 * dt * dt * out.planned.com_acc)).norm(),
        1e-9)
        << i;
    EXPECT_LE((out.planned.com_vel - (r.com_vel + dt * out.planned.com_acc)).norm(), 1e-9) << i;
    r = out.planned;
  }
  EXPECT_GE(switches, 2);  // the first 3 s cross contact changes
  EXPECT_EQ(planner.updates(), expected_solves);
  EXPECT_EQ(planner.failures(), 0);
  EXPECT_LE(planner.max_kkt_error(), kMpcKktTolerance);
  EXPECT_EQ(allocations, 0u);
}

// A solve that fails (a non-finite r^d) is counted and dropped: the previous plan plays on.
// Before any converged plan the planner holds r^d at rest on the static wrench and says so.
TEST(MpcPlanner, KeepsThePreviousPlanWhenASolveFails) {
  const motion::Motion m = walk();
  sim::MotionInput input(m);
  MpcPlanner planner(m, input.references(), params(0.0));
  const double t0 = m.sequence.start_time(), dt = 0.002;
  CentroidalPlanState bad;
  bad.com = input.references().reference(t0).com;
  bad.com_vel.x() = std::numeric_limits<double>::quiet_NaN();
  PlannerOutput out = planner.plan(t0, dt, bad);
  EXPECT_EQ(planner.last_result().status, MpcStatus::kInvalidInput);
  EXPECT_EQ(planner.failures(), 1);
  EXPECT_FALSE(planner.has_plan());
  EXPECT_EQ(out.status, PlannerStatus::kReferenceStarved);
  EXPECT_EQ(out.planned.com_vel, Vector3d::Zero());
  EXPECT_EQ(out.contact_wrench,
            (Vector6d() << 0, 0, planner.params().mpc.mass * kGravity, 0, 0, 0).finished());
  CentroidalPlanState good = bad;
  good.com_vel.setZero();
  out = planner.plan(t0 + dt, dt, good);
  ASSERT_TRUE(planner.has_plan());
  const PlannerOutput next = planner.plan(t0 + 2 * dt, dt, bad);  // fails: the plan plays on
  EXPECT_EQ(planner.failures(), 2);
  EXPECT_EQ(next.status, PlannerStatus::kOk);
  EXPECT_LE((next.planned.com -
             (out.planned.com + dt * out.planned.com_vel + 0.5 * dt * dt * out.planned.com_acc))
                .norm(),
            1e-12);
  EXPECT_TRUE(next.planned.com.allFinite());
}

}  // namespace
