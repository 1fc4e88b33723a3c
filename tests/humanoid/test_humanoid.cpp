// The full-body closed loop on the mcpc humanoid in MuJoCo, the controller seeing only encoders,
// F/T sensors and the IMU (mcpc::sim::run_humanoid, what mcpc-sim runs): the paper's walks and
// multi-contact motions (Fig. 4A-E), a push, the state estimate against ground truth, the F/T
// compensation standing still and the loop's heap allocations.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <string>

#include "common/alloc_counter.hpp"
#include "common/keep_max.hpp"
#include "common/stand_motion.hpp"
#include "mcpc/motion/motion_file.hpp"
#include "mcpc/mujoco/humanoid_simulation.hpp"
#include "mcpc/mujoco/mujoco_robot.hpp"
#include "mcpc/mujoco/scene.hpp"
#include "mcpc/robot/robot_description.hpp"

namespace mcpc {
namespace {

std::string motion_path(const std::string& name) {
  return std::string(MCPC_SOURCE_DIR) + "/examples/motions/" + name + ".yaml";
}

// The issue's pass criteria for walking: no fall (nothing but the soles touch the environment),
// base tilt <= 5 deg, final CoM within 5 cm of the reference.
void expect_walks(const sim::HumanoidRunResult& r) {
  EXPECT_FALSE(r.fell) << r.name << ": " << r.fall_reason << " at " << r.fall_time << " s";
  EXPECT_LE(r.max_tilt_deg, 5.0) << r.name;
  EXPECT_LE(r.final_com_error, 0.05) << r.name;
  EXPECT_EQ(r.holding, 0) << r.name;
  std::printf("[ humanoid ] %s\n", sim::humanoid_summary_json(r).c_str());
}

// The figures the docs print for each motion run as mcpc-sim runs it (no push, fault or noise):
// README.md's table "The paper's motions" (max tilt, final |c - c^ref|; scripts/check_docs.py
// checks that the README prints these values) and docs/results.md's max |c - c^d| and F/T RMS
// per limb. The simulation is deterministic, so this binary gives these figures to the bit (the
// docs round them: 0.005 deg, 0.05 mm, 0.5 N); another compiler, flag set or CPU rounds
// differently, and what rounding can do to a run is bounded in test_invariance.cpp
// (expect_same_run: a discrete event of the physics or the controller shifted by a cycle,
// observed there: tilt <= 0.10 deg, CoM <= 0.8 mm, F/T RMS <= 6.9 N): 0.25 deg for the tilt,
// 3 mm for the CoM errors, 15 % + 10 N for an F/T RMS. A change that moves a figure by more
// changes the motion's result: the docs, this table and CHANGELOG.md then change with it.
struct MotionFigures {
  const char* motion;
  double max_tilt_deg;
  double final_com_mm;
  double max_com_mm;
  std::array<double, 4> wrench_rms;  // [N]: left foot, right foot, left hand, right hand
};
constexpr MotionFigures kDocumented[] = {
    // motion, max tilt [deg], final |c - c^ref| [mm], max |c - c^d| [mm], F/T RMS [N]
    {"walk_flat", 0.88, 0.8, 16.7, {88, 82, 0, 0}},
    {"walk_stairs", 1.11, 1.8, 22.3, {94, 151, 0, 0}},
    {"walk_ramp", 0.91, 4.7, 15.4, {87, 79, 0, 0}},
    {"scaffold_wall", 0.94, 16.6, 18.7, {107, 115, 15, 18}},
    {"handrail_stairs", 0.97, 1.5, 9.7, {96, 106, 43, 46}},
    {"ladder", 1.43, 2.7, 27.0, {114, 124, 110, 102}},
    {"hands_support_swing", 3.39, 4.4, 21.4, {46, 49, 110, 109}},
    {"moving_floors", 4.22, 18.2, 39.8, {242, 217, 69, 64}},
};

// docs/results.md's Sec. V-F table (means over the run [kg m^2/s]: |I_base w - I w|,
// |I_all qdot - I w| of the robot and of the IK's command, |I w - I alphadot|) and Sec. V-G
// (mean projection errors |w^p - w^p'| of the planned and of the desired resultant [N, N m]),
// from the same runs. Rounding moves these means more than the tilt: by up to 7 % (the base
// term) and 1.5 % (the others) between the equivalent runs of test_invariance.cpp, by up to
// 3.7 % (the command with the task, handrail_stairs) between a -march=native build and this one:
// 20 % for the base term, 10 % for the others. |I w - I alphadot| is second order in the base's
// small angles (it moved by 28 % with -march=native) and printed to one digit: within a factor 2.
// The projection errors (the NNLS regularization's bias) moved by up to 5 %: 20 %.
struct SecVFFigures {
  const char* motion;
  double base, all, commanded, euler;
};
constexpr SecVFFigures kSecVF[] = {
    {"walk_flat", 0.141, 2.51, 2.51, 0.0002},
    {"handrail_stairs", 0.139, 3.38, 3.37, 0.0004},
};
struct SecVGFigures {
  const char* motion;
  double planned_force, planned_moment, desired_force, desired_moment;
};
constexpr SecVGFigures kSecVG[] = {
    {"handrail_stairs", 5.8e-05, 5.3e-05, 6.5e-05, 6.1e-05},
    {"ladder", 0.00025, 0.00046, 0.00034, 0.00069},
};

void expect_within(double value, double documented, double relative, const std::string& what) {
  EXPECT_NEAR(value, documented, relative * documented) << what;
}

void expect_within_factor_2(double value, double documented, const std::string& what) {
  EXPECT_GE(value, 0.5 * documented) << what;
  EXPECT_LE(value, 2.0 * documented) << what;
}

void expect_documented_figures(const sim::HumanoidRunResult& r) {
  for (const SecVFFigures& f : kSecVF) {
    if (r.name != f.motion) continue;
    expect_within(r.momentum_base_error, f.base, 0.2, r.name + " |I_base w - I w|");
    expect_within(r.momentum_all_error, f.all, 0.1, r.name + " |I_all qdot - I w|");
    expect_within(r.momentum_commanded_error, f.commanded, 0.1, r.name + " IK command");
    expect_within_factor_2(r.momentum_euler_error, f.euler, r.name + " |I w - I alphadot|");
  }
  for (const SecVGFigures& f : kSecVG) {
    if (r.name != f.motion) continue;
    expect_within(r.planned_projection_force, f.planned_force, 0.2, r.name + " planned force");
    expect_within(r.planned_projection_moment, f.planned_moment, 0.2, r.name + " planned moment");
    expect_within(r.desired_projection_force, f.desired_force, 0.2, r.name + " desired force");
    expect_within(r.desired_projection_moment, f.desired_moment, 0.2, r.name + " desired moment");
  }
  const MotionFigures* f = nullptr;
  for (const MotionFigures& d : kDocumented) {
    if (r.name == d.motion) f = &d;
  }
  ASSERT_NE(f, nullptr) << r.name << " has no documented figures";
  EXPECT_NEAR(r.max_tilt_deg, f->max_tilt_deg, 0.25) << r.name;
  EXPECT_NEAR(1e3 * r.final_com_error, f->final_com_mm, 3.0) << r.name;
  EXPECT_NEAR(1e3 * r.max_com_error, f->max_com_mm, 3.0) << r.name;
  for (std::size_t l = 0; l < f->wrench_rms.size(); ++l) {
    EXPECT_NEAR(r.wrench_rms[l], f->wrench_rms[l], 0.15 * f->wrench_rms[l] + 10.0)
        << r.name << ", " << limb_name(static_cast<int>(l)) << " F/T RMS";
  }
}

sim::HumanoidRunResult run(const std::string& name, sim::HumanoidSimOptions opt = {}) {
  const motion::Motion m = motion::load_motion_file(motion_path(name));
  opt.controller = sim::humanoid_controller_params(m);
  return sim::run_humanoid(m, opt);
}

TEST(Humanoid, WalksOnFlatGround) {
  const sim::HumanoidRunResult r = run("walk_flat");
  expect_walks(r);
  expect_documented_figures(r);
  // State estimate against ground truth. The estimate is exact for rigid links and feet that
  // stay where they touched down; what is left is the sole rocking on its edge while loading
  // (half a sole length, 0.12 m, times a rotation below 1 deg: 2 mm) and the contact's
  // penetration (solref 5 ms at 1 kN: about 1 mm): 3 mm.
  EXPECT_LT(r.max_estimate_error, 0.003);
  // Every cycle's controller time (estimation + controller + IK) is a coarse guard only: the
  // machine is shared; BM_WholeBodyControllerUpdate has the median. Not under the sanitizers
  // (MCPC_SANITIZED, scripts/test_sanitizers.sh), which slow the code 5-20 times.
  if (std::getenv("MCPC_SANITIZED") == nullptr) {
    EXPECT_LT(r.update_p50, 100.0);
  }
}

TEST(Humanoid, WalksUpStairs) {
  const sim::HumanoidRunResult r = run("walk_stairs");
  expect_walks(r);
  expect_documented_figures(r);
}

TEST(Humanoid, WalksUpARamp) {
  const sim::HumanoidRunResult r = run("walk_ramp");
  expect_walks(r);
  expect_documented_figures(r);
}

// Uneven floors the controller does not know (SceneOptions::terrain, docs/mujoco.md): walk_flat
// on boards raised or lowered by up to 2 cm and tilted by up to 3 deg (seed 1). It walks by the
// issue's criteria; in the middle of every contact phase on a moved board the controller's limb
// target is still the motion's nominal contact while the true sole stands on the moved board.
TEST(Humanoid, WalksOnUnevenFloorsItDoesNotKnow) {
  const motion::Motion m = motion::load_motion_file(motion_path("walk_flat"));
  sim::HumanoidSimOptions opt;
  opt.terrain.seed = 1;
  opt.terrain.height = 0.02;
  opt.terrain.tilt_deg = 3.0;
  opt.controller = sim::humanoid_controller_params(m);
  const sim::HumanoidRunResult r = sim::run_humanoid(m, opt);
  expect_walks(r);
  sim::SceneOptions so;
  so.robot_mjcf = opt.model_dir + "/mcpc_humanoid_robot.xml";
  so.terrain = opt.terrain;
  const sim::Scene scene = sim::make_scene(m, so);
  ASSERT_FALSE(scene.terrain.empty());
  ASSERT_EQ(r.log_every, 1);
  double largest_move = 0.0;
  int checked = 0;
  for (const sim::SceneTerrainBoard& b : scene.terrain) {
    for (const std::array<int, 2>& lp : b.contacts) {
      const motion::LimbPhase& ph = m.sequence.phases(lp[0])[static_cast<std::size_t>(lp[1])];
      const motion::ContactSpec moved = b.apply(ph.contact);
      const double t = 0.5 * (ph.start + ph.end);
      const auto at = std::min_element(
          r.log.begin(), r.log.end(),
          [&](const auto& a, const auto& c) { return std::abs(a.t - t) < std::abs(c.t - t); });
      ASSERT_NE(at, r.log.end());
      const std::size_t li = static_cast<std::size_t>(lp[0]);
      // The controller plans with the nominal contact...
      EXPECT_LT((at->limb_target[li] - ph.contact.pose.position).norm(), 1e-12) << lp[0];
      // ...and the sole (its frame is the contact frame) stands on the moved board: on its
      // plane within what a level sole resting on the edge of a board tilted by the largest
      // tilt would leave, half its length times sin(3 deg) = 6.3 mm, and within the board's
      // margin (support_margin, 4 cm) of the moved contact.
      const double rocking = 0.12 * std::sin(opt.terrain.tilt_deg * M_PI / 180.0);
      const Vector3d n = moved.pose.rotation.col(2);
      EXPECT_LT(std::abs(n.dot(at->limb_true[li] - moved.pose.position)), rocking)
          << "limb " << lp[0] << " phase " << lp[1];
      EXPECT_LT((at->limb_true[li] - moved.pose.position).norm(), 0.04) << lp[0];
      mcpc::test::keep_max(largest_move,
                           std::abs(moved.pose.position.z() - ph.contact.pose.position.z()));
      ++checked;
    }
  }
  EXPECT_EQ(checked, 7);  // lf2, rf3, lf4, rf5, lf6 + lf8 on one board, rf7
  // Some board moved farther than twice the plane tolerance: standing on the nominal plane
  // there would fail.
  EXPECT_GT(largest_move, 2.0 * 0.12 * std::sin(opt.terrain.tilt_deg * M_PI / 180.0));
}

TEST(Humanoid, SurvivesAForwardPushStanding) {
  // 0.25 m/s forward while standing in double support (the motion's first second): the
  // capture point moves by v / omega = 0.25 / 3.2 = 8 cm, inside the 12 cm of sole ahead of the
  // ankle, so the stabilizer can take it without a step.
  sim::HumanoidSimOptions opt;
  opt.push_time = 0.3;
  opt.push = Vector3d(0.25, 0.0, 0.0);
  const sim::HumanoidRunResult r = run("walk_flat", opt);
  expect_walks(r);
}

// docs/results.md "Pushes, model error and sensor noise": the largest CoM velocity change the
// humanoid survives, by scripts/push_study.py (bisection to 1 cm/s with mcpc-sim; survived:
// performed, no fall and standing within 5 cm of the reference at the end), standing (two feet,
// 4 s, the push at 0.5 s) and walking (walk_flat, the push at 3.5 s in single support), with the
// centroidal feedback of eq. (11) on and off. Each threshold v, printed to 1 cm/s, is asserted
// from both sides: performed at v - 2 cm/s, not performed at v + 3 cm/s. The bisection's last
// bracket (0.94 cm/s) and the print's rounding put the boundary in [v - 0.5, v + 1.5) cm/s; the
// 1.5 cm/s beyond it is for rounding (a -march=native build and this one agree on every run).
struct PushThreshold {
  const char* what;
  bool standing;
  double dx, dy;  // direction
  bool feedback;
  double survived;  // [m/s]
};
constexpr PushThreshold kPushes[] = {
    {"standing forward", true, 1, 0, true, 0.43},
    {"standing backward", true, -1, 0, true, 0.42},
    {"standing sideways", true, 0, 1, true, 0.61},
    {"standing forward, no feedback", true, 1, 0, false, 0.05},
    {"standing backward, no feedback", true, -1, 0, false, 0.07},
    {"standing sideways, no feedback", true, 0, 1, false, 0.13},
    {"walking forward", false, 1, 0, true, 0.40},
    {"walking backward", false, -1, 0, true, 0.56},
    {"walking sideways", false, 0, 1, true, 0.37},
};
constexpr const char* kStandFourSeconds = R"(
name: stand
defaults: {mu: 0.6, margin: 0.01, size: [0.24, 0.14]}
reference: {rule: support_centre, vertical_offset: 0.95}
contacts:
  lf0: {position: [0, 0.1, 0]}
  rf0: {position: [0, -0.1, 0]}
limbs:
  left_foot:
    - {start: 0, end: 4, contact: lf0}
  right_foot:
    - {start: 0, end: 4, contact: rf0}
)";

sim::HumanoidOutcome pushed(const PushThreshold& p, double v) {
  const motion::Motion m = p.standing ? motion::load_motion_string(kStandFourSeconds, "stand")
                                      : motion::load_motion_file(motion_path("walk_flat"));
  sim::HumanoidSimOptions opt;
  opt.controller = sim::humanoid_controller_params(m);
  opt.controller.controller.feedback_enabled = p.feedback;
  opt.push_time = p.standing ? 0.5 : 3.5;
  opt.push = Vector3d(v * p.dx, v * p.dy, 0.0);
  return sim::humanoid_outcome(sim::run_humanoid(m, opt));
}

void expect_push_threshold(const PushThreshold& p) {
  EXPECT_EQ(pushed(p, p.survived - 0.02), sim::HumanoidOutcome::kPerformed) << p.what;
  const sim::HumanoidOutcome above = pushed(p, p.survived + 0.03);
  EXPECT_TRUE(above == sim::HumanoidOutcome::kFell || above == sim::HumanoidOutcome::kNotPerformed)
      << p.what << ": " << sim::to_string(above);
}

TEST(Humanoid, LargestPushesSurvivedStanding) {
  for (const PushThreshold& p : kPushes) {
    if (p.standing && p.feedback) expect_push_threshold(p);
  }
}

TEST(Humanoid, LargestPushesSurvivedStandingWithoutTheFeedback) {
  for (const PushThreshold& p : kPushes) {
    if (p.standing && !p.feedback) expect_push_threshold(p);
  }
}

TEST(Humanoid, LargestPushesSurvivedWalkingAndNoWalkWithoutTheFeedback) {
  for (const PushThreshold& p : kPushes) {
    if (!p.standing) expect_push_threshold(p);
  }
  // Without eq. (11) the robot does not walk at all, pushed or not (it falls sideways at 4.0 s).
  const motion::Motion m = motion::load_motion_file(motion_path("walk_flat"));
  sim::HumanoidSimOptions opt;
  opt.controller = sim::humanoid_controller_params(m);
  opt.controller.controller.feedback_enabled = false;
  const sim::HumanoidRunResult r = sim::run_humanoid(m, opt);
  EXPECT_TRUE(r.fell);
  EXPECT_NEAR(r.fall_time, 4.0, 0.1) << r.fall_reason;  // printed to 0.1 s
}

// docs/results.md's model error and noise table: the controller planning with the robot's mass
// off by -10 % and +10 %, and the realistic sensor noise set (seed 1). The mass runs within the
// rounding bounds of kDocumented (0.25 deg, 3 mm). The noise runs are more sensitive: the same
// seed gave 0.8 deg and 1.8 mm more tilt and CoM error with -march=native, and seeds 2-6 tilt
// by 1.66-2.86 deg and end 4.7-31.9 mm away (docs/results.md): each is asserted inside the range
// of seeds 1-6 widened by that 0.8 deg and 3 mm.
struct ModelErrorFigures {
  const char* motion;
  double minus_tilt, minus_mm, plus_tilt, plus_mm, noise_tilt, noise_mm;
};
constexpr ModelErrorFigures kModelError[] = {
    {"walk_flat", 0.84, 12.7, 0.95, 11.3, 1.92, 11.6},
    {"walk_stairs", 1.17, 14.0, 1.17, 10.3, 2.43, 15.9},
    {"walk_ramp", 0.87, 14.2, 0.98, 11.4, 2.15, 19.3},
};

void expect_model_error_figures(const ModelErrorFigures& f) {
  const motion::Motion m = motion::load_motion_file(motion_path(f.motion));
  for (const double error : {-0.1, 0.1}) {
    sim::HumanoidSimOptions opt;
    opt.controller = sim::humanoid_controller_params(m);
    opt.mass_error = error;
    const sim::HumanoidRunResult r = sim::run_humanoid(m, opt);
    EXPECT_EQ(sim::humanoid_outcome(r), sim::HumanoidOutcome::kPerformed) << f.motion << error;
    EXPECT_NEAR(r.max_tilt_deg, error < 0 ? f.minus_tilt : f.plus_tilt, 0.25) << f.motion << error;
    EXPECT_NEAR(1e3 * r.final_com_error, error < 0 ? f.minus_mm : f.plus_mm, 3.0)
        << f.motion << error;
  }
  sim::HumanoidSimOptions opt;
  opt.controller = sim::humanoid_controller_params(m);
  opt.sensor_noise = true;
  const sim::HumanoidRunResult r = sim::run_humanoid(m, opt);
  EXPECT_EQ(sim::humanoid_outcome(r), sim::HumanoidOutcome::kPerformed) << f.motion << " noise";
  EXPECT_GE(r.max_tilt_deg, 1.66 - 0.8) << f.motion;
  EXPECT_LE(r.max_tilt_deg, 2.86 + 0.8) << f.motion;
  EXPECT_LE(1e3 * r.final_com_error, 31.9 + 3.0) << f.motion;
  // And the noise is there: the IMU's attitude bias alone, (3, -3) mrad, tilts the estimate by
  // 4.2 mrad, 4.0 mm at the CoM's 0.95 m: more than 3 mm off. (Without noise walk_flat's
  // estimate stays within 0.5 mm, so there this tells noise from none; walk_ramp's reaches
  // 4.4 mm without it, docs/results.md.)
  EXPECT_GT(r.max_estimate_error, 0.003) << f.motion;
  // The draw against the documented one, for the log (asserted only as above).
  std::printf("[ humanoid ] %s with noise: tilt %.2f deg (documented %.2f), final %.1f mm (%.1f)\n",
              f.motion, r.max_tilt_deg, f.noise_tilt, 1e3 * r.final_com_error, f.noise_mm);
}

TEST(Humanoid, WalkFlatWithTheMassOffByTenPercentAndSensorNoise) {
  expect_model_error_figures(kModelError[0]);
}
TEST(Humanoid, WalkStairsWithTheMassOffByTenPercentAndSensorNoise) {
  expect_model_error_figures(kModelError[1]);
}
TEST(Humanoid, WalkRampWithTheMassOffByTenPercentAndSensorNoise) {
  expect_model_error_figures(kModelError[2]);
}

// Two feet side by side for 3 s: the standing tests.
constexpr const char* kStand = test::kStandMotion;

TEST(Humanoid, MeasuredFeetCarryTheWeightStandingStill) {
  // F/T compensation: standing still, the measured foot wrenches (payload weight removed) sum to
  // the robot's weight within 1 % (the CoM's acceleration is below 0.01 g after 2 s at rest).
  const motion::Motion m = motion::load_motion_string(kStand, "stand");
  sim::HumanoidSimOptions opt;
  opt.duration = 2.0;
  const sim::HumanoidRunResult r = sim::run_humanoid(m, opt);
  ASSERT_FALSE(r.log.empty());
  const sim::HumanoidSample& s = r.log.back();
  const double fz = s.limb_measured[0](2) + s.limb_measured[1](2);  // soles are horizontal
  const robot::DescribedRobot robot =
      robot::DescribedRobot::from_file(opt.model_dir + "/../robots/mcpc_humanoid.yaml");
  const double mg = robot.model().total_mass() * kGravity;
  EXPECT_NEAR(fz, mg, 0.01 * mg);
  // Without the compensation the sensors above the sole plates would carry m g less the plates'
  // weight (1.1 % of m g): the sum is nearer m g than that.
  const double payload = (robot.payload_mass(0) + robot.payload_mass(1)) * kGravity;
  EXPECT_GT(payload, 0.01 * mg);
  EXPECT_LT(std::abs(fz - mg), std::abs(fz - (mg - payload)));
}

// Fig. 4E on the humanoid: feet on two floors and hands on two walls, all four moving by 20 mm
// and 2 deg while the controller knows only their nominal poses; the damping control adapts the
// limbs. The issue's multi-contact criteria: no fall (hands and feet touch only their planned
// contacts), tilt <= 5 deg, final CoM within 5 cm of the reference.
TEST(Humanoid, BalancesOnMovingFloorsAndWallsKnowingOnlyTheirNominalPoses) {
  const sim::HumanoidRunResult r = run("moving_floors");
  expect_walks(r);
  expect_documented_figures(r);
  // Both hands pressed on their walls throughout: a normal force every cycle of the run would
  // need them in contact; the peak shows they carried load.
  EXPECT_GT(r.peak_normal_force[2], 20.0);
  EXPECT_GT(r.peak_normal_force[3], 20.0);
}

// Fig. 4B on the humanoid: four 150 mm steps, both hands on the rails and re-grasped after every
// stair but the last (8 grasps), the issue's multi-contact criteria.
TEST(Humanoid, ClimbsHandrailStairsHoldingTheRails) {
  const sim::HumanoidRunResult r = run("handrail_stairs");
  expect_walks(r);
  expect_documented_figures(r);
  EXPECT_EQ(r.grasps, 8);
  EXPECT_EQ(r.grasp_slips, 0);
  EXPECT_EQ(r.grasp_misses, 0);
  // The hands carried load (the grip force on a held bar) and were unloaded before each
  // release: the release ramp brings their share to 1/1000 of the feet's weight per unit force
  // (ContactWeightParams), so a release force well below the 800 N slip limit.
  EXPECT_GT(r.peak_normal_force[2], 20.0);
  EXPECT_GT(r.peak_normal_force[3], 20.0);
  EXPECT_LT(r.max_grasp_release_force, 200.0);
}

// Paper Sec. V-F: the angular momentum task makes the commanded motion follow eq. (6), L = I w.
// Walking with free arms, the swing legs give |I_all qdot - I w| of a few kg m^2/s (paper: 3.1);
// the task cancels it with the arms in the first IK step of each cycle, and the later pure task
// steps (minimum norm) put back only what they move to re-meet the limbs: a few percent. With
// all four limbs held on the handrails only the waist is free: the task halves the error. The
// figures with the task: docs/results.md's Sec. V-F table, within 10 % (kSecVF).
sim::HumanoidRunResult run_with_momentum_task(const std::string& name) {
  const motion::Motion m = motion::load_motion_file(motion_path(name));
  sim::HumanoidSimOptions opt;
  opt.controller = sim::humanoid_controller_params(m);
  opt.controller.angular_momentum_weight =
      WholeBodyControllerParams::angular_momentum_task_weight();
  return sim::run_humanoid(m, opt);
}

TEST(Humanoid, AngularMomentumTaskMakesTheCommandedMotionFollowEquation6) {
  const sim::HumanoidRunResult without = run("walk_flat");
  const sim::HumanoidRunResult with = run_with_momentum_task("walk_flat");
  EXPECT_FALSE(without.fell);
  EXPECT_FALSE(with.fell);
  EXPECT_GT(without.momentum_commanded_error, 1.0);
  EXPECT_LT(with.momentum_commanded_error, 0.05 * without.momentum_commanded_error)
      << "without " << without.momentum_commanded_error << " with "
      << with.momentum_commanded_error;
  // On the simulated robot the servos' tracking adds its own part; it still drops.
  EXPECT_LT(with.momentum_all_error, without.momentum_all_error);
  EXPECT_EQ(with.not_ok, 0);
  expect_within(with.momentum_all_error, 0.436, 0.1, "walk_flat with the task, robot");
  expect_within(with.momentum_commanded_error, 0.0093, 0.1, "walk_flat with the task, command");
}

TEST(Humanoid, AngularMomentumTaskOnTheHandrailsHalvesTheError) {
  const sim::HumanoidRunResult with = run_with_momentum_task("handrail_stairs");
  EXPECT_FALSE(with.fell) << with.fall_reason;
  EXPECT_EQ(with.grasp_slips + with.grasp_misses, 0);
  expect_within(with.momentum_all_error, 1.599, 0.1, "handrail_stairs with the task, robot");
  expect_within(with.momentum_commanded_error, 1.363, 0.1,
                "handrail_stairs with the task, command");
  // Half of the 3.37 kg m^2/s of the command without it (kSecVF).
  EXPECT_LT(with.momentum_commanded_error, 0.6 * 3.37);
}

// Fig. 4C on the humanoid: two rungs up a vertical ladder, toes on 75 mm rungs, hands hinged on
// the rungs, the paper's ladder gains (feedback K_P/K_D with orientation, hand K_d = 50000). The
// issue's criteria: no fall (no slip, no missed rung, hands touch only in C^d), tilt <= 5 deg,
// final CoM within 5 cm of the reference, and the feet touch only their planned rungs: a foot
// that touches while out of C^d does so in the last or first 0.15 s of a swing (where the
// minimum-jerk timing has covered 95 % of the path: landing early or leaving late) within 3 cm
// of that phase's contact pose, and nothing ever pushes a foot down (a toe under a rung).
// Limbs [first, last] touch only their planned contacts: a limb that touches while out of C^d
// does so within `slack` of one of its contact phases (landing early, leaving late) and within
// `reach` of that phase's contact pose; nothing ever pushes a foot down (a toe under a rung).
void expect_touches_only_planned_contacts(const motion::Motion& m, const sim::HumanoidRunResult& r,
                                          int first, int last, double slack, double reach) {
  for (int l = first; l <= last; ++l) {
    const auto& phases = m.sequence.phases(l);
    for (const sim::HumanoidSample& s : r.log) {
      const std::size_t li = static_cast<std::size_t>(l);
      const Vector3d& f = s.limb_force_true[li];
      if (is_foot(l)) {
        EXPECT_GE(f.z(), -1.0) << limb_name(l) << " pushed down at " << s.t;
      }
      if ((s.contact_mask >> l & 1u) != 0u || f.norm() < 1.0) continue;
      double best = 1e9;
      for (const motion::LimbPhase& ph : phases) {
        if (ph.kind != motion::PhaseKind::kContact) continue;
        if (s.t < ph.start - slack || s.t > ph.end + slack) continue;
        best = std::min(best, (s.limb_true[li] - ph.contact.pose.position).norm());
      }
      EXPECT_LE(best, reach) << limb_name(l) << " touched off its contacts at " << s.t;
    }
  }
}

TEST(Humanoid, ClimbsTheLadder) {
  const motion::Motion m = motion::load_motion_file(motion_path("ladder"));
  sim::HumanoidSimOptions opt;
  opt.controller = sim::humanoid_controller_params(m);
  const sim::HumanoidRunResult r = sim::run_humanoid(m, opt);
  expect_walks(r);
  expect_documented_figures(r);
  EXPECT_EQ(r.grasps, 6);  // every grasp phase took its rung
  EXPECT_EQ(r.grasp_slips, 0);
  EXPECT_EQ(r.grasp_misses, 0);
  // The hands take their rungs well inside the grip's 3 cm capture distance. With the grasp
  // target mapped from the estimated base into the IK's (grasp placement), what is left is the
  // swinging arm's own sag under its weight (about 7.5 kg, 0.25 m ahead of the shoulder, on
  // 1500 N m/rad servos: 12 mrad, 7 mm at the 0.55 m reach; the elbow and the wrist add about
  // 1 mm) and the estimate's error. Before the placement a hand stopped 30.0 mm from its rung,
  // the body 25 mm and 24 mrad behind the IK's, and any change of 0.01 deg or 3 % of the timing
  // made it miss (issue 28).
  EXPECT_LE(r.max_grasp_engage_distance, 0.008 + r.max_estimate_error);
  expect_touches_only_planned_contacts(m, r, 0, 1, 0.15, 0.03);
}

// Fig. 4A on the humanoid: seven steps up 25 deg scaffold boards, the left hand on the left wall
// (re-placed along it once), then the right hand on the right wall; hand K_d 1000. The issue's
// criteria (no fall, tilt <= 5 deg, final CoM within 5 cm, hands and feet touching only their
// planned contacts: out of C^d within 0.15 s of a phase, where the minimum-jerk timing has
// covered 95 % of the path, and within 3 cm of its pose). Both hands carried load on their
// walls.
TEST(Humanoid, StepsUpScaffoldBoardsWithHandsOnTheWalls) {
  const motion::Motion m = motion::load_motion_file(motion_path("scaffold_wall"));
  const sim::HumanoidRunResult r = run("scaffold_wall");
  expect_walks(r);
  expect_documented_figures(r);
  EXPECT_GT(r.peak_normal_force[2], 20.0);
  EXPECT_GT(r.peak_normal_force[3], 20.0);
  expect_touches_only_planned_contacts(m, r, 0, 3, 0.15, 0.03);
}

// Fig. 4D on the humanoid: both feet swung 0.25 m forward together, twice, while the two palms
// alone carry the robot on the paper's 500 mm supports (the CoM 0.6 m up in a deep crouch, the
// hands 0.125 m ahead of the feet; docs/mujoco.md), the hands re-placed in between; the ladder's
// hand K_d. The issue's criteria (no fall, tilt <= 5 deg, final CoM within 5 cm, hands and feet
// touching only their planned contacts, as for the ladder), and the palms carried the robot:
// from 0.1 s after the feet leave to 0.2 s before they land nothing touches the feet and the
// hands' vertical force averages m (g + dv_z / T) over that T = 0.3 s, within 10 % of m g for a
// CoM whose vertical velocity changes by less than 0.1 g T = 0.29 m/s.
TEST(Humanoid, SwingsBothFeetForwardOnTheHandsAlone) {
  const motion::Motion m = motion::load_motion_file(motion_path("hands_support_swing"));
  const sim::HumanoidRunResult r = run("hands_support_swing");
  expect_walks(r);
  expect_documented_figures(r);
  expect_touches_only_planned_contacts(m, r, 0, 3, 0.15, 0.03);
  const double mg = 105.0 * kGravity;
  int flights = 0;
  for (const motion::LimbPhase& ph : m.sequence.phases(0)) {
    if (ph.kind != motion::PhaseKind::kSwing) continue;
    ++flights;
    double sum = 0.0;
    int n = 0;
    for (const sim::HumanoidSample& s : r.log) {
      if (s.t < ph.start + 0.1 || s.t > ph.end - 0.2) continue;
      EXPECT_EQ(s.contact_mask & 3u, 0u) << s.t;  // both feet swing together
      EXPECT_LT(s.limb_force_true[0].norm() + s.limb_force_true[1].norm(), 1.0) << s.t;
      sum += s.limb_force_true[2].z() + s.limb_force_true[3].z();
      ++n;
    }
    ASSERT_GT(n, 100);
    EXPECT_NEAR(sum / n, mg, 0.1 * mg) << "swing at " << ph.start;
  }
  EXPECT_EQ(flights, 2);
}

TEST(Humanoid, ClosedLoopWithHandsOnMovingWallsAllocatesNothing) {
  const motion::Motion m = motion::load_motion_file(motion_path("moving_floors"));
  sim::HumanoidSimOptions opt;
  opt.controller = sim::humanoid_controller_params(m);
  sim::HumanoidLoop loop(m, opt);
  for (int k = 0; k < 10; ++k)
    loop.step();
  test::AllocationScope scope;
  for (int k = 0; k < 500; ++k)
    loop.step();
  EXPECT_EQ(scope.count(), 0u);
}

// Sensor faults while walking (issue: adversarial inputs): the controller keeps the humanoid up
// through each, and the status says what happened. An IMU NaN burst and dropped cycles (read()
// returning kNotReady: the same readings again) are rejected by the validator and bridged with
// the previous estimate (10 cycles here, max_bridged_readings = 10), then held; a frozen knee
// encoder is flagged once the walking command leaves it by max_joint_tracking_error (0.3 rad); an
// F/T reading above max_force (5000 N) is rejected for its cycle, one below is taken as an impact.
// The table of docs/results.md "Sensor faults", the fault at 2.0 s (walking: the right foot
// swinging, 1.5-2.2 s, single support). Counts of kDegraded / kHolding cycles are the validator's
// and the holding logic's, exact (the frozen knee's is the physics': below); the walking figures
// within the rounding bounds of kDocumented (0.25 deg, 3 mm).
struct FaultCase {
  const char* what;
  sim::SensorFault::Kind kind;
  double duration;  // [s]
  int index;        // limb (F/T spike) or HAL joint (frozen encoder)
  double magnitude;
  int degraded, holding;  // cycles, walking (standing: the same but the frozen knee's, 0)
  const char* message;    // part of the first kDegraded message
  double walk_tilt_deg;   // documented walking figures
  double walk_final_mm;   // < 0: not documented
};
using Fault = sim::SensorFault::Kind;
constexpr int kKnee = 3;  // l_knee_p in the HAL order (left leg first)
constexpr FaultCase kFaults[] = {
    {"F/T spike +1500 N", Fault::kFtSpike, 0.002, 0, 1500.0, 0, 0, "", 0.87, 0.8},
    {"F/T spike +6000 N", Fault::kFtSpike, 0.002, 0, 6000.0, 1, 0, "force too large: left_foot",
     0.88, 0.8},
    {"IMU NaN 20 ms", Fault::kImuNan, 0.02, 0, 0.0, 10, 0, "IMU", 0.87, 0.8},
    {"IMU NaN 50 ms", Fault::kImuNan, 0.05, 0, 0.0, 10, 15, "IMU", 0.87, 1.0},
    {"frozen knee 1 s", Fault::kFrozenEncoder, 1.0, kKnee, 0.0, 112, 0, "encoder", 1.21, 4.8},
    {"dropped cycles 20 ms", Fault::kDroppedCycles, 0.02, 0, 0.0, 10, 0, "stamp", 0.87, -1.0},
    {"dropped cycles 100 ms", Fault::kDroppedCycles, 0.1, 0, 0.0, 10, 41, "stamp", 1.14, -1.0},
};

const FaultCase& fault_case(const char* what) {
  for (const FaultCase& f : kFaults) {
    if (std::string(f.what) == what) return f;
  }
  std::abort();  // a name of the table above
}

sim::HumanoidRunResult run_with_fault(const FaultCase& f, const motion::Motion& m) {
  sim::HumanoidSimOptions opt;
  opt.fault.kind = f.kind;
  opt.fault.time = 2.0;
  opt.fault.duration = f.duration;
  opt.fault.index = f.index;
  opt.fault.magnitude = f.magnitude;
  opt.controller = sim::humanoid_controller_params(m);
  return sim::run_humanoid(m, opt);
}

// The frozen knee's kDegraded count is the number of cycles the walking command stays more than
// 0.3 rad from the frozen reading: one stretch (2.346-2.570 s, the left leg's swing), two
// crossings of the bound, each moved by at most two cycles when rounding shifts the gait's
// events by a cycle (the bound of kDocumented) and the stabilizer's response with them: 4.
constexpr int kFrozenCountTolerance = 4;

void expect_fault_figures(const FaultCase& f, const sim::HumanoidRunResult& r, bool walking) {
  EXPECT_FALSE(r.fell) << f.what << ": " << r.fall_reason << " at " << r.fall_time << " s";
  EXPECT_LE(r.final_com_error, 0.05) << f.what;
  const bool frozen = f.kind == Fault::kFrozenEncoder;
  const int degraded = walking || !frozen ? f.degraded : 0;  // standing, the knee does not move
  if (frozen && walking) {
    EXPECT_NEAR(r.fault_degraded, degraded, kFrozenCountTolerance) << f.what;
  } else {
    EXPECT_EQ(r.fault_degraded, degraded) << f.what;
  }
  EXPECT_EQ(r.fault_holding, f.holding) << f.what;
  EXPECT_EQ(r.holding, f.holding) << f.what;                          // and no other
  EXPECT_EQ(r.not_ok, r.fault_degraded + r.fault_holding) << f.what;  // nothing else
  if (degraded > 0) {
    EXPECT_NE(r.fault_message.find(f.message), std::string::npos)
        << f.what << ": " << r.fault_message;
  }
  if (walking) {
    EXPECT_NEAR(r.max_tilt_deg, f.walk_tilt_deg, 0.25) << f.what;
    if (f.walk_final_mm >= 0.0) {
      EXPECT_NEAR(1e3 * r.final_com_error, f.walk_final_mm, 3.0) << f.what;
    }
  } else {
    // Standing still in double support: docs/results.md "stands (0.1 deg)".
    EXPECT_NEAR(r.max_tilt_deg, 0.10, 0.25) << f.what;
  }
}

TEST(Humanoid, WalksThroughAnImuNanBurstAndDroppedCycles) {
  const motion::Motion m = motion::load_motion_file(motion_path("walk_flat"));
  for (const char* what : {"IMU NaN 20 ms", "dropped cycles 20 ms"}) {
    expect_fault_figures(fault_case(what), run_with_fault(fault_case(what), m), true);
  }
}

TEST(Humanoid, FlagsAFrozenKneeEncoderAndKeepsWalking) {
  const motion::Motion m = motion::load_motion_file(motion_path("walk_flat"));
  const FaultCase& f = fault_case("frozen knee 1 s");
  expect_fault_figures(f, run_with_fault(f, m), true);
}

TEST(Humanoid, WalksThroughFtSpikesAndLongerImuAndStampFaults) {
  const motion::Motion m = motion::load_motion_file(motion_path("walk_flat"));
  for (const char* what :
       {"F/T spike +1500 N", "F/T spike +6000 N", "IMU NaN 50 ms", "dropped cycles 100 ms"}) {
    expect_fault_figures(fault_case(what), run_with_fault(fault_case(what), m), true);
  }
}

TEST(Humanoid, StandsThroughEverySensorFault) {
  const motion::Motion m = motion::load_motion_string(kStand, "stand");
  for (const FaultCase& f : kFaults)
    expect_fault_figures(f, run_with_fault(f, m), false);
}

// Issue 30, item 4: a 0.25 rad bias on the left knee encoder (below max_joint_tracking_error, so
// no encoder check fires) tips the humanoid over on walk_flat; 256 cycles said kOk with the IMU
// tilted beyond 30 deg and the estimated CoM far below c^d. kOk promises that the cycle's own
// estimate is on the plan (docs/whole_body.md): no kOk cycle has |c^a - c^d| above
// max_com_divergence (0.2 m), and none the base tilted beyond the fall threshold of 30 deg (the
// attitude bound, 0.3 rad = 17 deg from R^d, leaves 13 deg for the IMU's agreement with the
// ground truth, exact here, and for R^d's own tilt).
TEST(Humanoid, NoOkCycleWhileABiasedEncoderTipsTheRobotOver) {
  sim::HumanoidSimOptions opt;
  opt.fault.kind = sim::SensorFault::Kind::kEncoderBias;
  opt.fault.time = 0.5;
  opt.fault.duration = 100.0;  // to the end of the run
  opt.fault.index = 3;         // l_knee_p in the HAL order
  opt.fault.magnitude = 0.25;
  const sim::HumanoidRunResult r = run("walk_flat", opt);
  ASSERT_EQ(r.log_every, 1);
  const double max_com = opt.controller.controller.max_com_divergence;
  int ok = 0, ok_far = 0, ok_tilted = 0, far = 0;
  for (const sim::HumanoidSample& s : r.log) {
    const bool diverged = (s.com_estimated - s.com_desired).norm() > max_com;
    far += diverged;
    if (s.status != WholeBodyStatus::kOk) continue;
    ++ok;
    ok_far += diverged;
    ok_tilted += s.tilt_deg > opt.fall_tilt_deg;
  }
  EXPECT_TRUE(r.fell || r.max_tilt_deg > opt.fall_tilt_deg) << r.fall_reason;  // the issue's run
  EXPECT_GT(far, 100);  // the estimate does leave the plan
  EXPECT_GT(ok, 100);   // and the cycles before it are kOk
  EXPECT_EQ(ok_far, 0);
  EXPECT_EQ(ok_tilted, 0);
  std::printf("[ humanoid ] biased knee: %d kOk cycles, %d with |c^a - c^d| > %g m\n", ok, far,
              max_com);
}

TEST(Humanoid, ClosedLoopAllocatesNothing) {
  // The robot loop as an integrator runs it (HAL read, C^d and targets, WholeBodyController,
  // HAL write, physics): no heap allocation per cycle, walking through contact switches.
  const motion::Motion m = motion::load_motion_file(motion_path("walk_flat"));
  sim::HumanoidSimOptions opt;
  opt.controller = sim::humanoid_controller_params(m);
  sim::HumanoidLoop loop(m, opt);
  for (int k = 0; k < 10; ++k)
    loop.step();  // first cycles (the planner pulls its horizon)
  test::AllocationScope scope;
  int not_ok = 0;
  for (int k = 0; k < 1500; ++k) {  // 3 s: the first step's lift-off and touchdown
    not_ok += loop.step().status == WholeBodyStatus::kOk ? 0 : 1;
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_EQ(not_ok, 0);
}

}  // namespace
}  // namespace mcpc
