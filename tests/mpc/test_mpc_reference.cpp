// The MPC feeding the preview planner's references (include/mcpc/control/mpc_reference.hpp):
// the plan where there is one, the motion's references elsewhere, replanning when due,
// allocation-free.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "common/alloc_counter.hpp"
#include "mcpc/control/mpc_reference.hpp"
#include "mcpc/motion/motion_file.hpp"

namespace {

using namespace mcpc;

motion::Motion walk() {
  return motion::load_motion_file(std::string(MCPC_SOURCE_DIR) +
                                  "/examples/motions/walk_flat.yaml");
}

MpcReferenceParams params() {
  MpcReferenceParams p;
  p.mpc = CentroidalMpcParams::from_planner(CentroidalPlannerParams{});
  p.rate = 20.0;
  return p;
}

bool same(const CentroidalReference& a, const CentroidalReference& b) {
  return a.com == b.com && a.euler == b.euler && a.wrench == b.wrench;
}

TEST(MpcReferenceSource, PlanInsideAndTheMotionOutside) {
  const motion::Motion m = walk();
  sim::MotionInput input(m);
  const CentroidalReferenceSource& base = input.references();
  MpcReferenceSource src(m, base, params());
  const double t0 = m.sequence.start_time();
  EXPECT_FALSE(src.has_plan());
  EXPECT_TRUE(same(src.reference(t0 + 0.3), base.reference(t0 + 0.3)));  // no plan yet
  const CentroidalReference r0 = base.reference(t0);
  CentroidalPlanState s0;
  s0.com = r0.com;
  s0.euler = r0.euler;
  input.update(t0);
  ASSERT_TRUE(src.update(t0, s0, input.contact_mask(), true));
  ASSERT_EQ(src.last_result().status, MpcStatus::kConverged);
  ASSERT_TRUE(src.has_plan());
  const CentroidalMpc& mpc = src.mpc();
  const double dt = mpc.params().horizon_dt;
  EXPECT_LE((src.reference(t0).com - s0.com).norm(), 1e-12);
  for (int k = 0; k < mpc.horizon_steps(); ++k) {
    SCOPED_TRACE(k);
    // At the end of interval k: the plan's state there (to the rounding of t0 + (k + 1) dt).
    const CentroidalReference r = src.reference(t0 + (k + 1) * dt);
    EXPECT_LE((r.com - mpc.planned(k).com).norm(), 1e-9);
    EXPECT_LE((r.euler - mpc.planned(k).euler).norm(), 1e-9);
    // Inside interval k: its zero-order-hold wrench, [m c''; I alpha''].
    const CentroidalReference mid = src.reference(t0 + (k + 0.5) * dt);
    const Vector6d w = mpc.resultant_wrench(k);
    EXPECT_LE((mid.wrench - w).norm(), 1e-9 * (1.0 + w.norm()));
  }
  // Each interval has the columns of C^d at its start (walk_flat: single and double support
  // within the 3 s horizon).
  sim::MotionInput probe(m);
  int changes = 0;
  for (int k = 0; k < mpc.horizon_steps(); ++k) {
    probe.update(t0 + k * dt);
    EXPECT_EQ(mpc.generators(k).cols(), probe.contacts().num_generators()) << k;
    if (k > 0 && mpc.generators(k).cols() != mpc.generators(k - 1).cols()) ++changes;
  }
  EXPECT_GE(changes, 2);  // the horizon does cross contact switches
  const double beyond = t0 + mpc.horizon_steps() * dt + 0.1;
  EXPECT_TRUE(same(src.reference(beyond), base.reference(beyond)));
  EXPECT_TRUE(same(src.reference(t0 - 0.1), base.reference(t0 - 0.1)));
}

TEST(MpcReferenceSource, ReplansWhenDueOrWhenTheContactsChange) {
  const motion::Motion m = walk();
  sim::MotionInput input(m);
  MpcReferenceSource src(m, input.references(), params());
  const double t0 = m.sequence.start_time();
  CentroidalPlanState s;
  s.com = input.references().reference(t0).com;
  input.update(t0);
  const unsigned mask = input.contact_mask();
  EXPECT_TRUE(src.update(t0, s, mask));              // the first
  EXPECT_FALSE(src.update(t0 + 0.02, s, mask));      // 1 / 20 Hz not elapsed
  EXPECT_TRUE(src.update(t0 + 0.02, s, mask ^ 1u));  // C^d changed
  EXPECT_FALSE(src.update(t0 + 0.05, s, mask ^ 1u));
  EXPECT_TRUE(src.update(t0 + 0.0701, s, mask ^ 1u));  // 0.05 s after the last
  EXPECT_EQ(src.updates(), 3);
  EXPECT_EQ(src.failures(), 0);
}

// A replan and the references pulled from it allocate nothing; a failed solve (a non-finite
// state) falls back to the motion's references.
TEST(MpcReferenceSource, AllocationFreeAndFallsBackOnFailure) {
  const motion::Motion m = walk();
  sim::MotionInput input(m);
  MpcReferenceSource src(m, input.references(), params());
  const double t0 = m.sequence.start_time();
  CentroidalPlanState s;
  s.com = input.references().reference(t0).com;
  input.update(t0);
  bool solved = false;
  double sum = 0.0;
  std::size_t count = 0;
  {
    test::AllocationScope scope;
    solved = src.update(t0 + 1.0, s, input.contact_mask(), true);
    for (int i = 0; i < 100; ++i)
      sum += src.reference(t0 + 1.0 + 0.02 * i).com.z();
    count = scope.count();
  }
  EXPECT_TRUE(solved);
  EXPECT_TRUE(std::isfinite(sum));
  EXPECT_EQ(count, 0u);
  CentroidalPlanState bad = s;
  bad.com_vel.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(src.update(t0 + 2.0, bad, input.contact_mask(), true));
  EXPECT_EQ(src.last_result().status, MpcStatus::kInvalidInput);
  EXPECT_FALSE(src.has_plan());
  EXPECT_EQ(src.failures(), 1);
  EXPECT_TRUE(same(src.reference(t0 + 2.5), input.references().reference(t0 + 2.5)));
}

TEST(MpcReferenceSource, BadParametersNameTheField) {
  const motion::Motion m = walk();
  sim::MotionInput input(m);
  MpcReferenceParams p = params();
  p.rate = 0.0;
  try {
    MpcReferenceSource src(m, input.references(), p);
    ADD_FAILURE() << "rate 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("MpcReferenceParams.rate = 0: must be in (0, 10000] [Hz]"),
              std::string::npos)
        << e.what();
  }
  p = params();
  p.mpc.horizon_steps = 0;
  try {
    MpcReferenceSource src(m, input.references(), p);
    ADD_FAILURE() << "horizon_steps 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("horizon_steps = 0"), std::string::npos) << e.what();
  }
}

}  // namespace
