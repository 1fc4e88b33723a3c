// Every paper scenario (examples/motions/*.yaml) runs through the pipeline on the centroidal
// closed-loop plant to the end, with the options the examples use (sim::paper_scenario_options).
#include <gtest/gtest.h>

#include <string>

#include "mcpc/motion/motion_file.hpp"
#include "mcpc/sim/scenario_simulation.hpp"

namespace {

struct Case {
  const char* name;
  /// Bound on |c^a - c^d| over the whole run [m] on the ideal plant, where only the discrete
  /// feedback loop separates them: 2 mm (measured 0.3-0.6 mm). Fig. 4 (D) is the exception:
  /// while both feet swing, two 12 x 10 cm palms carry the robot, the plan is not feasible (the
  /// projection changes it by ~30 N) and the free rigid-body plant pitches up to ~0.7 rad before
  /// the feet land again; the measured peak is 37 mm, bounded here by 5 cm.
  double tracking_bound;
  bool walking_zmp;  ///< flat-ground walking: check the ZMPs against the support polygon
};

class Scenario : public ::testing::TestWithParam<Case> {};

TEST_P(Scenario, RunsToTheEndInsideTheCones) {
  const Case& c = GetParam();
  const mcpc::motion::Motion m = mcpc::motion::load_motion_file(
      std::string(MCPC_SOURCE_DIR) + "/examples/motions/" + c.name + ".yaml");
  const mcpc::sim::ScenarioResult r =
      mcpc::sim::run_scenario(m, mcpc::sim::paper_scenario_options(c.name));
  const double dt = mcpc::CentroidalPlannerParams{}.control_dt;
  EXPECT_GE(r.steps * dt, m.sequence.end_time() - m.sequence.start_time());
  EXPECT_EQ(r.not_ok, 0) << "cycles with a degraded or invalid status";
  EXPECT_EQ(r.sensor_faults, 0) << "HAL readings that failed validation";
  if (!m.centroidal_only) {
    EXPECT_LT(r.max_tracking_error, c.tracking_bound);
  }
  // 1 s after the motion's end the CoM is on the reference to 1 cm (the slowest closed-loop
  // plan mode, 2.45 rad/s, leaves ~e^-2.45 of the last CoM step; measured 0.01-2.3 mm).
  EXPECT_LT(r.final_reference_error, 0.01);
  if (!m.centroidal_only) {
    // Applied wrenches are NNLS solutions (lambda >= 0): inside the cones up to rounding.
    EXPECT_LT(r.max_cone_distance_rel, 1e-9);
  }
  if (c.walking_zmp) {
    // The projected plan's ZMP is a convex combination of the margin-shrunk sole vertices (flat
    // ground, lambda >= 0): inside that polygon up to rounding. The raw plan (before the
    // projection) stays inside the soles themselves, as in the paper's Fig. 3 (B).
    EXPECT_GT(r.min_zmp_projected_margin, -1e-9);
    EXPECT_GT(r.min_zmp_planned_margin, 0.0);
  }
  RecordProperty("max_tracking_error_mm", std::to_string(1e3 * r.max_tracking_error));
  RecordProperty("median_total_us", std::to_string(r.median_times.total));
}

INSTANTIATE_TEST_SUITE_P(
    Paper, Scenario,
    ::testing::Values(Case{"walk_flat", 0.002, true}, Case{"walk_stairs", 0.002, false},
                      Case{"walk_ramp", 0.002, false}, Case{"scaffold_wall", 0.002, false},
                      Case{"handrail_stairs", 0.002, false}, Case{"ladder", 0.002, false},
                      Case{"hands_support_swing", 0.05, false}, Case{"moving_floors", 0.002, false},
                      Case{"cartwheel", 0.002, false}),
    [](const auto& info) { return std::string(info.param.name); });

}  // namespace
