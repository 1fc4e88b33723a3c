// Every paper scenario (examples/motions/*.yaml) runs through the pipeline on the centroidal
// closed-loop plant to the end, with the options the examples use (sim::paper_scenario_options:
// what each file declares).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "common/keep_max.hpp"
#include "mcpc/motion/motion_file.hpp"
#include "mcpc/sim/scenario_simulation.hpp"

namespace {

struct Case {
  const char* name;
  /// max |c^a - c^d| over the run on the ideal plant [m], as the README's table quotes it (to
  /// 0.1 mm): the run must give the quoted figure, [quoted - half a digit, quoted + half a
  /// digit). Only the discrete feedback loop separates c^a from c^d there (0.3-0.6 mm). Fig. 4
  /// (D) too, with the humanoid's geometry (hands 0.125 m ahead of the feet, palms 13 cm deep
  /// along x: the CoM stays over them while both feet swing); with the earlier one (hands 0.3 m
  /// ahead, 10 cm deep) the plan was not feasible while the palms alone carried the robot and
  /// the free rigid-body plant pitched 0.82 rad: 37 mm.
  double tracking_quoted;
  double tracking_digit;  ///< the last digit of the quoted figure [m]
  bool walking_zmp;       ///< flat-ground walking: check the ZMPs against the support polygon
  /// Largest projection residual |w^p - G lambda| / |w^p| of the run (eq. 9), as
  /// docs/controller.md quotes it to 0.001; 0 where it says "below 1e-3".
  double projection_quoted;
};

class Scenario : public ::testing::TestWithParam<Case> {};

TEST_P(Scenario, RunsToTheEndInsideTheCones) {
  const Case& c = GetParam();
  const mcpc::motion::Motion m = mcpc::motion::load_motion_file(
      std::string(MCPC_SOURCE_DIR) + "/examples/motions/" + c.name + ".yaml");
  const mcpc::sim::ScenarioResult r =
      mcpc::sim::run_scenario(m, mcpc::sim::paper_scenario_options(m));
  EXPECT_EQ(r.not_ok, 0) << "cycles with a degraded or invalid status";
  EXPECT_EQ(r.sensor_faults, 0) << "HAL readings that failed validation";
  if (!m.centroidal_only) {
    EXPECT_GE(r.max_tracking_error, c.tracking_quoted - 0.5 * c.tracking_digit);
    EXPECT_LT(r.max_tracking_error, c.tracking_quoted + 0.5 * c.tracking_digit);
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
    // projection) stays inside the soles themselves, as in the paper's Fig. 3 (B). On flat
    // ground a foot is always down, so every sample has both margins: a margin that is NaN
    // (min() skips it) or never computed would hide a ZMP anywhere.
    int with_feet = 0, finite = 0;
    for (const auto& s : r.log) {
      with_feet += (s.contact_mask & 3u) != 0u;
      finite += std::isfinite(s.zmp_projected_margin) && std::isfinite(s.zmp_planned_margin);
    }
    EXPECT_EQ(with_feet, static_cast<int>(r.log.size()));
    EXPECT_EQ(finite, with_feet);
    EXPECT_GT(r.min_zmp_projected_margin, -1e-9);
    EXPECT_LT(r.min_zmp_projected_margin, 0.05);  // computed: finite, not the initial +inf
    EXPECT_GT(r.min_zmp_planned_margin, 0.0);
  }
  // What the contacts could not produce of the plan: w^p - w^p' = w-bar^p - w-bar^p' (the m g of
  // both cancels), relative to w^p (default W = I).
  double projection = 0.0;
  const double mg = mcpc::CentroidalPlannerParams{}.mass * mcpc::kGravity;
  for (const auto& s : r.log) {
    mcpc::Vector6d wp = s.planned_wrench;
    wp(2) += mg;
    mcpc::test::keep_max(projection, (s.planned_wrench - s.projected_wrench).norm() / wp.norm());
  }
  if (c.projection_quoted > 0.0) {
    EXPECT_GE(projection, c.projection_quoted - 0.0005);
    EXPECT_LT(projection, c.projection_quoted + 0.0005);
  } else {
    EXPECT_LT(projection, 1e-3);
  }
  RecordProperty("max_tracking_error_mm", std::to_string(1e3 * r.max_tracking_error));
  RecordProperty("median_total_us", std::to_string(r.median_times.total));
}

INSTANTIATE_TEST_SUITE_P(Paper, Scenario,
                         ::testing::Values(Case{"walk_flat", 0.4e-3, 0.1e-3, true, 0.005},
                                           Case{"walk_stairs", 0.5e-3, 0.1e-3, false, 0.0},
                                           Case{"walk_ramp", 0.4e-3, 0.1e-3, false, 0.005},
                                           Case{"scaffold_wall", 0.4e-3, 0.1e-3, false, 0.0},
                                           Case{"handrail_stairs", 0.6e-3, 0.1e-3, false, 0.0},
                                           Case{"ladder", 0.3e-3, 0.1e-3, false, 0.0},
                                           Case{"hands_support_swing", 0.4e-3, 0.1e-3, false, 0.0},
                                           Case{"moving_floors", 0.0, 0.1e-3, false, 0.0},
                                           Case{"cartwheel", 0.0, 0.0, false, 0.137}),
                         [](const auto& info) { return std::string(info.param.name); });

// Fig. 4 (D): the plan is feasible while the palms alone carry the robot (the CoM passes over
// them), so the free rigid-body plant stays level: it pitches only by what the discrete loop
// leaves (0.17 mrad), where the earlier geometry (hands 0.3 m ahead of the feet, the CoM still on
// its way to them when the feet left) pitched it 0.82 rad.
TEST(Scenario, HandsSupportSwingPitch) {
  const mcpc::motion::Motion m = mcpc::motion::load_motion_file(
      std::string(MCPC_SOURCE_DIR) + "/examples/motions/hands_support_swing.yaml");
  const mcpc::sim::ScenarioResult r =
      mcpc::sim::run_scenario(m, mcpc::sim::paper_scenario_options(m));
  double peak = 0.0;
  for (const auto& s : r.log)
    mcpc::test::keep_max(peak, std::abs(s.euler_actual.y()));
  EXPECT_LT(peak, 1e-3);
}

// The cartwheel (Fig. 8, centroidal generation only) turns the base a full revolution: the roll
// reference goes 0 -> -360 deg over 1.0-3.4 s. The plan lags and overshoots it (the angular
// axis's slowest poles, 2.17 /s, weighted by Table I's q_angular_wrench) by the 0.41 rad the
// README quotes, and 1 s after the motion's end (2.2 s after the reference stops) the roll is
// 0.6 deg short of -360 deg: a full turn, not a wrapped angle.
TEST(Scenario, CartwheelTurnsOneRevolution) {
  const mcpc::motion::Motion m = mcpc::motion::load_motion_file(std::string(MCPC_SOURCE_DIR) +
                                                                "/examples/motions/cartwheel.yaml");
  const mcpc::sim::ScenarioResult r =
      mcpc::sim::run_scenario(m, mcpc::sim::paper_scenario_options(m));
  double peak = 0.0;
  for (const auto& s : r.log)
    mcpc::test::keep_max(peak, (s.euler_planned - s.euler_ref).norm());
  EXPECT_GE(peak, 0.405);
  EXPECT_LT(peak, 0.415);
  const auto& last = r.log.back();
  EXPECT_NEAR(last.euler_ref.x(), -2.0 * M_PI, 1e-12);
  const double short_deg = (last.euler_planned.x() - last.euler_ref.x()) * 180.0 / M_PI;
  EXPECT_GE(short_deg, 0.55);
  EXPECT_LT(short_deg, 0.65);
  EXPECT_LT(last.euler_planned.tail<2>().norm(), 1e-6);  // pitch and yaw stay at their zero
}

}  // namespace
