// The real-time worst case of WholeBodyController::update on every full-body motion (issue 31,
// "Real-time worst case of the whole body"): its IK's work per cycle is bounded, the worst cycle's
// work is within 3 times the median cycle's, and a cycle cut short says so. Deterministic: work is
// counted (IK steps and linear solves, WholeBodyOutput::ik), not timed, so a loaded machine cannot
// fail it or make it pass; mcpc_latency_cli times the same bound (mcpc-latency --max-ratio 3).
// Full body on the humanoid in MuJoCo (sim::HumanoidLoop, as mcpc-sim and mcpc-latency run it).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "mcpc/motion/motion_file.hpp"
#include "mcpc/mujoco/humanoid_simulation.hpp"

namespace mcpc {
namespace {

int median(std::vector<int> v) {
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// A cycle's IK costs a fixed part (kinematics and errors at the last iterate, the controller and
// estimator around it) plus a per step and b per linear solve, a, b > 0 whatever the machine.
// Let m_s, m_l be the median steps and solves; when at least half the cycles take >= m_s steps
// AND >= m_l solves, the median cycle costs at least c + a m_s + b m_l, and every cycle at most
// c + a S + b L (S, L the largest counts). Then for every a, b, c >= 0
//   worst / median <= (c + a S + b L) / (c + a m_s + b m_l) <= max(S / m_s, L / m_l),
// which is what is asserted <= 3: the cost ratio whatever each unit costs on the machine.
class WorstCase : public testing::TestWithParam<const char*> {};

TEST_P(WorstCase, IkWorkPerCycleIsWithinThreeTimesTheMedian) {
  const std::string name = GetParam();
  const motion::Motion m = motion::load_motion_file(std::string(MCPC_SOURCE_DIR) +
                                                    "/examples/motions/" + name + ".yaml");
  sim::HumanoidSimOptions opt;
  opt.controller = sim::humanoid_controller_params(m);
  sim::HumanoidLoop loop(m, opt);
  const WholeBodyControllerParams& p = loop.params();
  const double dt = p.controller.planner.control_dt;
  const int cycles =
      static_cast<int>(std::ceil((m.sequence.end_time() + 1.0 - loop.start_time()) / dt));
  std::vector<int> steps, solves;
  int converged_outside = 0, dishonest = 0, capped = 0;
  for (int k = 0; k < cycles; ++k) {
    const WholeBodyOutput& o = loop.step();
    ASSERT_NE(o.status, WholeBodyStatus::kHolding) << name << " cycle " << k << ": " << o.message;
    steps.push_back(o.ik.iterations);
    solves.push_back(o.ik.solves);
    if (o.ik.status == robot::IkStatus::kConverged) {
      // "converged" only with every task within its tolerance at the command sent.
      if (!(o.ik.max_position_error <= p.ik.position_tolerance) ||
          !(o.ik.max_orientation_error <= p.ik.orientation_tolerance)) {
        ++converged_outside;
      }
    } else if (o.status == WholeBodyStatus::kOk) {
      ++dishonest;  // an IK that did not converge makes the cycle kDegraded
    }
    if (o.ik.status == robot::IkStatus::kIterationLimit) ++capped;
  }
  const int max_steps = *std::max_element(steps.begin(), steps.end());
  const int max_solves = *std::max_element(solves.begin(), solves.end());
  const int med_steps = median(steps), med_solves = median(solves);
  int both = 0;
  for (std::size_t k = 0; k < steps.size(); ++k)
    both += steps[k] >= med_steps && solves[k] >= med_solves ? 1 : 0;
  const double ratio = std::max(static_cast<double>(max_steps) / med_steps,
                                static_cast<double>(max_solves) / med_solves);
  std::printf(
      "[ worst case ] %s: %d cycles, IK steps median %d max %d, solves median %d max %d, "
      "bound %.2f x the median, %d cycles at the cap\n",
      name.c_str(), cycles, med_steps, max_steps, med_solves, max_solves, ratio, capped);
  EXPECT_LE(max_steps, p.ik_max_iterations) << name;
  EXPECT_LE(max_solves, p.ik_max_solves) << name;
  ASSERT_GE(med_steps, 1) << name;
  ASSERT_GE(med_solves, 1) << name;
  EXPECT_GE(2 * both, cycles) << name << ": the medians are not taken by the same cycles";
  EXPECT_LE(ratio, 3.0) << name;
  EXPECT_EQ(converged_outside, 0) << name;
  EXPECT_EQ(dishonest, 0) << name;
}

INSTANTIATE_TEST_SUITE_P(FullBodyMotions, WorstCase,
                         testing::Values("walk_flat", "walk_ramp", "walk_stairs", "handrail_stairs",
                                         "moving_floors", "scaffold_wall", "ladder",
                                         "hands_support_swing"));

}  // namespace
}  // namespace mcpc
