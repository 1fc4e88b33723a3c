// Closed-loop tests of the pipeline on the centroidal plant (sim::run_scenario).
#include <gtest/gtest.h>

#include <cstdio>

#include "controller/bench_scenes.hpp"

using mcpc::CentroidalPlantParams;
using mcpc::Vector3d;
using mcpc::sim::ScenarioOptions;
using mcpc::sim::ScenarioResult;

namespace {

// The applied wrenches are the NNLS solutions G_i lambda_i (lambda >= 0), or convex combinations
// of them through the plant's first-order lag, so they lie in their cones up to the rounding of
// the cone-distance solve: 1e-9 of the wrench magnitude.
constexpr double kConeTolRel = 1e-9;

ScenarioResult three_phase_run(const CentroidalPlantParams& plant, bool feedback, bool integral) {
  ScenarioOptions opt;
  opt.controller = mcpc::test::bench_params(integral);
  opt.controller.feedback_enabled = feedback;
  opt.plant = plant;
  opt.push_time = 1.0;
  opt.push = Vector3d(0.05, 0.0, 0.0);
  return mcpc::sim::run_scenario(mcpc::test::three_phases(), opt);
}

double final_tilt(const ScenarioResult& r) { return r.log.back().euler_actual.head<2>().norm(); }

}  // namespace

// Three contact phases with a 0.05 m/s push at t = 1 s on the ideal plant (approximate model
// exact), the paper's PD only: converges, final CoM error < 1 cm, every applied wrench inside its
// cone.
TEST(ClosedLoop, ThreePhasesWithPushIdealPlant) {
  const ScenarioResult r = three_phase_run(CentroidalPlantParams{}, true, false);
  EXPECT_EQ(r.not_ok, 0);
  EXPECT_LT(r.final_reference_error, 0.01);
  EXPECT_LT(final_tilt(r), 0.01);
  EXPECT_LT(r.max_cone_distance_rel, kConeTolRel);
  RecordProperty("final_com_error_m", std::to_string(r.final_reference_error));
}

// The same with realistic errors: +10 % mass and inertia, 20 ms wrench lag, estimator and F/T
// noise. The PD alone would leave a static sag of 0.1 m g / K_PL = 5 cm; the CoM integral term
// removes it.
TEST(ClosedLoop, ThreePhasesWithPushRealisticPlant) {
  const ScenarioResult r = three_phase_run(CentroidalPlantParams::realistic(7), true, true);
  EXPECT_EQ(r.not_ok, 0);
  EXPECT_LT(r.final_reference_error, 0.01);
  EXPECT_LT(final_tilt(r), 0.02);
  EXPECT_LT(r.max_cone_distance_rel, kConeTolRel);
  RecordProperty("final_com_error_m", std::to_string(r.final_reference_error));
}

// Without the feedback the plan runs open loop: the push is never corrected.
TEST(ClosedLoop, WithoutFeedbackThePushIsNotCorrected) {
  const ScenarioResult r = three_phase_run(CentroidalPlantParams{}, false, false);
  EXPECT_GT(r.final_reference_error, 0.05);
}

// The integral term is what removes the mass-error sag: without it the PD leaves ~5 cm.
TEST(ClosedLoop, MassErrorSagWithoutIntegral) {
  CentroidalPlantParams plant;
  plant.mass_error = 0.1;
  const ScenarioResult r = three_phase_run(plant, true, false);
  EXPECT_NEAR(r.final_reference_error, 0.1 * 105.0 * mcpc::kGravity / 2000.0, 0.01);
}

namespace {
bool recovers(double push, bool feedback) {
  ScenarioOptions opt;
  opt.controller = mcpc::test::bench_params(false);
  opt.controller.feedback_enabled = feedback;
  opt.push_time = 0.5;
  opt.push = Vector3d(push, 0.0, 0.0);
  const ScenarioResult r = mcpc::sim::run_scenario(mcpc::test::standing(4.0), opt);
  return r.final_reference_error < 0.01 && final_tilt(r) < 0.05;
}
}  // namespace

// Standing on two feet, forward pushes of increasing size: the largest recovered one, with and
// without the centroidal feedback. Measured: 0.40 m/s with feedback (the CoP saturates at the
// toes beyond that), none without. The test guards 0.3 m/s, six times the 0.05 m/s push.
TEST(ClosedLoop, PushRecoverySweep) {
  double largest_fb = 0.0, largest_open = 0.0;
  for (double push = 0.05; push <= 1.5001; push += 0.05) {
    if (recovers(push, true)) largest_fb = push;
    if (recovers(push, false)) largest_open = push;
  }
  std::printf("largest recovered forward push: %.2f m/s with feedback, %.2f m/s without\n",
              largest_fb, largest_open);
  RecordProperty("largest_push_with_feedback", std::to_string(largest_fb));
  RecordProperty("largest_push_without_feedback", std::to_string(largest_open));
  EXPECT_GE(largest_fb, 0.3);
  EXPECT_LT(largest_open, largest_fb);
}
