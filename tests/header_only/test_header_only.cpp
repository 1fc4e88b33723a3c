// The header-only core (see CMakeLists.txt): both translation units include every core header;
// the planner runs in the other one, the contact wrench solver and the controller here.
#include <gtest/gtest.h>

#include "mcpc/mcpc.hpp"

namespace mcpc::test {
double planned_com_x(int steps);
}

namespace {

mcpc::contact::Contact sole(int limb, double y) {
  mcpc::contact::SurfaceContactParams p;
  p.limb = limb;
  p.vertices = {{-0.1, -0.07, 0}, {0.14, -0.07, 0}, {0.14, 0.07, 0}, {-0.1, 0.07, 0}};
  auto c = mcpc::contact::Contact::surface(p);
  c.set_pose(mcpc::Matrix3d::Identity(), {0.0, y, 0.0});
  return c;
}

// A 0.1 m CoM step: after 8 s (4000 cycles of 2 ms, many times the plan's slowest time
// constant, 1 / 2.45 rad/s) the planned CoM is on the reference.
TEST(HeaderOnly, PlannerReachesTheStep) { EXPECT_NEAR(mcpc::test::planned_com_x(4000), 0.1, 1e-4); }

// Two soles carry the weight of the default 105 kg robot at rest: the distributed wrench is in
// equilibrium with gravity (eq. 13 with w^d = [0; 0; m g; 0; 0; 0] about the CoM over the feet).
TEST(HeaderOnly, WrenchSolverBalancesTheWeight) {
  mcpc::contact::ContactSet feet(4);
  feet.add(sole(mcpc::to_index(mcpc::Limb::kLeftFoot), 0.1));
  feet.add(sole(mcpc::to_index(mcpc::Limb::kRightFoot), -0.1));
  mcpc::contact::ContactWrenchSolver solver;
  mcpc::Vector6d w = mcpc::Vector6d::Zero();
  w(2) = 105.0 * mcpc::kGravity;
  const auto& r = solver.solve(feet, w, mcpc::Vector3d(0.02, 0.0, 0.95));
  ASSERT_EQ(r.status, mcpc::contact::WrenchStatus::kConverged);
  EXPECT_LT((r.resultant - w).norm(), 1e-6 * w.norm());
}

}  // namespace
