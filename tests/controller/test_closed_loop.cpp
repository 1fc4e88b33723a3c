// Closed-loop tests of the pipeline on the centroidal plant (sim::run_scenario).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "common/closed_loop_noise.hpp"
#include "controller/bench_scenes.hpp"
#include "mcpc/contact/nnls.hpp"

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

// What is left of the plan 4 s after the motion's last CoM reference step (the right foot lifts at
// t = 4 s: the support centre moves 0.1 m in y) when the run ends at 8 s: the slowest pair of
// plan poles decays as e^(-1.735 t) (|lambda| = 0.99136 per 5 ms, docs/preview.md), so at most
// 0.1 m e^(-1.735 * 4) = 9.7e-5 m.
const double kPlanResidual = 0.1 * std::exp(-1.735 * 4.0);

// The regularization's bias: the fit of a feasible wrench misses by at most eps m g (eps = 1e-6,
// test_controller), a force that the CoM PD balances with an offset eps m g / K_PL and that, at
// the contacts up to 1 m from the CoM, makes a moment the orientation PD balances with a tilt
// eps m g (1 m) / K_PA.
double bias_tilt(double mass, double kpa) { return 1e-6 * mass * mcpc::kGravity * 1.0 / kpa; }

}  // namespace

// Three contact phases with a 0.05 m/s push at t = 1 s on the ideal plant (approximate model
// exact), the paper's PD only: the push is long gone at the end, what is left is the plan's
// residual (kPlanResidual) and the regularization's bias (1e-6 m, 1e-6 rad); every applied
// wrench is inside its cone. Measured: 3.8e-5 m, 6.8e-7 rad.
TEST(ClosedLoop, ThreePhasesWithPushIdealPlant) {
  const ScenarioResult r = three_phase_run(CentroidalPlantParams{}, true, false);
  const auto p = mcpc::test::bench_params(false);
  EXPECT_EQ(r.not_ok, 0);
  EXPECT_LT(r.final_reference_error, kPlanResidual + 1e-6);
  EXPECT_LT(final_tilt(r), bias_tilt(105.0, p.feedback.kp(3)));
  EXPECT_LT(r.max_cone_distance_rel, kConeTolRel);
  RecordProperty("final_com_error_m", std::to_string(r.final_reference_error));
}

// The same with realistic errors: +10 % mass and inertia, 20 ms wrench lag, estimator and F/T
// noise. The PD alone would leave a static sag of 0.1 m g / K_PL = 5 cm; the CoM integral term
// removes it (time constant ~0.6 s, 8 s: nothing left). What remains is the estimator noise fed
// back: its stationary spread per axis (noise_driven_std: 1 mm / 5 mm/s through K_P = 2000,
// K_D = 666, K_I = 2000 and the lag, 0.13 mm; orientation 5 mrad / 0.02 rad/s through the angular
// gains 1000 / 333, 0.47 mrad) bounds one sample's error: 4 times the rms over the axes, which a
// Gaussian error exceeds with a probability below 1e-9. Measured: 0.37 mm.
TEST(ClosedLoop, ThreePhasesWithPushRealisticPlant) {
  const CentroidalPlantParams plant = CentroidalPlantParams::realistic(7);
  const ScenarioResult r = three_phase_run(plant, true, true);
  const auto p = mcpc::test::bench_params(true);
  const double dt = p.planner.control_dt;
  const double m = (1.0 + plant.mass_error) * plant.mass;
  const double sigma_c = mcpc::test::noise_driven_std(
      m, p.feedback.kp(0), p.feedback.kd(0), p.com_integral_gain(0), plant.wrench_lag, dt,
      plant.com_position_noise, plant.com_velocity_noise);
  double tilt_var = 0.0;
  for (int i = 0; i < 2; ++i) {
    const double s = mcpc::test::noise_driven_std((1.0 + plant.inertia_error) * plant.inertia(i, i),
                                                  p.feedback.kp(3 + i), p.feedback.kd(3 + i), 0.0,
                                                  plant.wrench_lag, dt, plant.orientation_noise,
                                                  plant.angular_velocity_noise);
    tilt_var += s * s;
  }
  EXPECT_EQ(r.not_ok, 0);
  EXPECT_LT(r.final_reference_error, kPlanResidual + 4.0 * std::sqrt(3.0) * sigma_c);
  EXPECT_LT(final_tilt(r), 4.0 * std::sqrt(tilt_var));
  EXPECT_LT(r.max_cone_distance_rel, kConeTolRel);
  RecordProperty("final_com_error_m", std::to_string(r.final_reference_error));
}

// Issue 30, item 7: max_cone_distance_rel is a measurement that can fail. On moving_floors the
// floors and walls turn (2 deg amplitude, periods 2-3 s: at most 2 deg x 2 pi / 2 s = 0.11 rad/s)
// while the plant's wrench lag (tau = 0.05 s) applies a weighted mean of commands issued in the
// contacts' earlier orientations, on average tau ago: the applied wrench is outside the current
// cone by about omega tau |w| = 0.0055 |w| at most. Measured 0.0040, far above the 1e-9 the ideal
// plant leaves (kConeTolRel). And the per-wrench figure itself: 0 inside, |w| / max(1, |w|) for a
// pull (the cone's nearest point is 0), NaN for a non-finite wrench, which the run's maximum keeps.
TEST(ClosedLoop, ConeDistanceSeesWrenchesOutsideTheCones) {
  const mcpc::motion::Motion m = mcpc::motion::load_motion_file(
      std::string(MCPC_SOURCE_DIR) + "/examples/motions/moving_floors.yaml");
  ScenarioOptions opt = mcpc::sim::paper_scenario_options(m);
  opt.plant.wrench_lag = 0.05;
  const ScenarioResult r = mcpc::sim::run_scenario(m, opt);
  const double omega_max = 2.0 * M_PI / 180.0 * 2.0 * M_PI / 2.0;
  EXPECT_GT(r.max_cone_distance_rel, 1e3 * kConeTolRel);
  EXPECT_LT(r.max_cone_distance_rel, omega_max * opt.plant.wrench_lag);

  mcpc::contact::SurfaceContactParams sp;
  sp.vertices = {{0.1, 0.05, 0}, {-0.1, 0.05, 0}, {-0.1, -0.05, 0}, {0.1, -0.05, 0}};
  const mcpc::contact::Contact foot = mcpc::contact::Contact::surface(sp);
  mcpc::contact::NnlsSolver solver(mcpc::contact::NnlsParams{6, 256, 0});
  mcpc::Vector6d w = mcpc::Vector6d::Zero();
  w(2) = 500.0;
  EXPECT_LT(mcpc::sim::relative_cone_distance(foot, w, solver), 1e-12);
  w(2) = -500.0;
  EXPECT_NEAR(mcpc::sim::relative_cone_distance(foot, w, solver), 1.0, 1e-12);
  w(2) = -0.5;
  EXPECT_NEAR(mcpc::sim::relative_cone_distance(foot, w, solver), 0.5, 1e-12);
  w(2) = std::numeric_limits<double>::infinity();  // inf / inf was NaN, and max() dropped it
  EXPECT_TRUE(std::isnan(mcpc::sim::relative_cone_distance(foot, w, solver)));
  w(2) = std::nan("");
  EXPECT_TRUE(std::isnan(mcpc::sim::relative_cone_distance(foot, w, solver)));
}

// Without the feedback the plan runs open loop: the push is never corrected.
TEST(ClosedLoop, WithoutFeedbackThePushIsNotCorrected) {
  const ScenarioResult r = three_phase_run(CentroidalPlantParams{}, false, false);
  EXPECT_GT(r.final_reference_error, 0.05);
}

// The integral term is what removes the mass-error sag: without it the PD of eq. (11) settles
// where K_PL e = (m_true - m) g, e = 0.1 m g / K_PL = 5.148 cm below the reference. The vertical
// loop (poles -2.9 +- 3.0i /s) has settled long before the end; the regularization's bias adds at
// most eps m_true g / K_PL = 5.7e-7 m, the plan's residual in y (< kPlanResidual) enters the norm
// quadratically (< kPlanResidual^2 / e = 2e-7 m). Measured: 0.0514853 m against 0.0514849 m.
TEST(ClosedLoop, MassErrorSagWithoutIntegral) {
  CentroidalPlantParams plant;
  plant.mass_error = 0.1;
  const ScenarioResult r = three_phase_run(plant, true, false);
  const double kp = mcpc::test::bench_params(false).feedback.kp(2);
  const double sag = plant.mass_error * plant.mass * mcpc::kGravity / kp;
  const double bias = 1e-6 * (1.0 + plant.mass_error) * plant.mass * mcpc::kGravity / kp;
  EXPECT_NEAR(r.final_reference_error, sag, bias + kPlanResidual * kPlanResidual / sag);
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
// toes beyond that), none without. Bound: a push the support polygon alone can absorb must be
// recovered. The capture point c + v / omega (omega = sqrt(g / 0.95 m)) stays over the soles,
// whose toes are 0.12 m ahead of the CoM, for v <= 0.12 omega = 0.386 m/s: on the sweep's 0.05
// grid the largest recovered push is at least 0.35 m/s.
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
  const double omega = std::sqrt(mcpc::kGravity / 0.95);
  EXPECT_GE(largest_fb, 0.05 * std::floor(0.12 * omega / 0.05) - 1e-9);
  EXPECT_LT(largest_open, largest_fb);
}
