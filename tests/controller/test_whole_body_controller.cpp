// WholeBodyController without a simulator: sensor readings synthesized from a known configuration
// and known contact wrenches, so that the F/T compensation, the base-position anchor and the
// statuses can be checked against exact values. The closed loop on the humanoid in MuJoCo is in
// tests/mujoco/.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <utility>

#include "common/alloc_counter.hpp"
#include "common/keep_max.hpp"
#include "controller/synthetic_humanoid.hpp"
#include "mcpc/contact/contact.hpp"
#include "mcpc/control/whole_body_controller.hpp"
#include "mcpc/math/so3.hpp"
#include "robot/humanoid.hpp"

namespace mcpc {
namespace {

using test::humanoid_layout;
using test::kEnd;
using test::sole_contact;
using test::synthesize;

class Hold final : public CentroidalReferenceSource {
 public:
  explicit Hold(const Vector3d& c) : c_(c) {}
  CentroidalReference reference(double) const noexcept override {
    CentroidalReference r;
    r.com = c_;
    return r;
  }

 private:
  Vector3d c_;
};

struct Standing {
  const robot::RobotModel& m = test::humanoid();
  robot::Configuration q = test::crouch(m);
  contact::ContactSet set{8};
  WholeBodyInput in;
  std::array<Vector6d, 4> env{};
  Standing() {
    robot::Kinematics kin(m);
    kin.update(q);
    in.contacts = &set;
    for (int l = 0; l < 2; ++l) {
      const robot::Pose p = kin.frame_pose(m.frame_index(kEnd[l]));
      set.add(sole_contact(l, p));
      in.limbs[static_cast<std::size_t>(l)] = {true, p.position, p.rotation};
    }
    env.fill(Vector6d::Zero());
    env[0](2) = env[1](2) = 0.5 * m.total_mass() * kGravity;
  }
};

TEST(WholeBodyController, CompensatesTheSensorFrameAndThePayloadWeight) {
  // Any tilt of the robot and any wrench: the measured limb wrench is the environment's wrench
  // in the limb-end frame, exactly (the only approximation, the payload's acceleration, is zero).
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const robot::RobotModel& m = test::humanoid();
  Standing st;
  WholeBodyController wbc(m, humanoid_layout());
  for (int trial = 0; trial < 20; ++trial) {
    robot::Configuration q = test::random_configuration(m, rng, 0.05);
    std::array<Vector6d, 4> env;
    for (auto& w : env)
      w << 300 * u(rng), 300 * u(rng), 600 * u(rng), 30 * u(rng), 30 * u(rng), 10 * u(rng);
    const SensorReadings s = synthesize(m, q, env, 0.0);
    ASSERT_TRUE(wbc.reset(s, st.in, 0.0)) << wbc.output().message;
    robot::Kinematics kin(m);
    kin.update(q);
    for (int l = 0; l < 4; ++l) {
      const robot::Pose end = kin.frame_pose(m.frame_index(kEnd[l]));
      Vector6d local;
      local << end.rotation.transpose() * env[l].head<3>(),
          end.rotation.transpose() * env[l].tail<3>();
      const Vector6d& got = wbc.output().measured_wrench[static_cast<std::size_t>(l)];
      // Rounding of |w| ~ 1e3 through a few rotations.
      EXPECT_LT((got - local).norm(), 1e-9 * (1.0 + env[l].norm())) << "limb " << l;
      const Vector6d& world = wbc.output().measured_wrench_world[static_cast<std::size_t>(l)];
      EXPECT_LT((world - env[l]).norm(), 1e-9 * (1.0 + env[l].norm())) << "limb " << l;
    }
  }
}

TEST(WholeBodyController, StandingEstimateIsTheTrueState) {
  Standing st;
  WholeBodyController wbc(st.m, humanoid_layout());
  const SensorReadings s = synthesize(st.m, st.q, st.env, 0.0);
  ASSERT_TRUE(wbc.reset(s, st.in, 0.0));
  robot::Kinematics kin(st.m);
  kin.update(st.q);
  EXPECT_LT((wbc.output().actual.com - kin.com()).norm(), 1e-12);
  EXPECT_LT((wbc.estimated_configuration().base_position - st.q.base_position).norm(), 1e-12);
  // The measured feet carry the weight: m g within rounding.
  const double fz =
      wbc.output().measured_wrench_world[0](2) + wbc.output().measured_wrench_world[1](2);
  EXPECT_NEAR(fz, st.m.total_mass() * kGravity, 1e-9);
}

TEST(WholeBodyController, AnchorMovesContinuouslyWhenTheLoadShifts) {
  // The right foot stands 2 cm off its planned contact (a landing error). As the load moves from
  // the left foot to the right one over 200 cycles, the base estimate moves from the left foot's
  // view to the right foot's view without a jump: every cycle changes it by about 2 cm / 200.
  Standing st;
  const double error = 0.02;
  st.in.limbs[1].position.x() += error;  // planned, not actual
  st.set.set_pose(1, st.in.limbs[1].rotation, st.in.limbs[1].position);
  WholeBodyController wbc(st.m, humanoid_layout());
  const double mg = st.m.total_mass() * kGravity;
  std::array<Vector6d, 4> env = st.env;
  env[0](2) = mg;
  env[1](2) = 0.0;
  ASSERT_TRUE(wbc.reset(synthesize(st.m, st.q, env, 0.0), st.in, 0.0));
  const Hold hold(wbc.output().actual.com);
  double previous = wbc.estimated_configuration().base_position.x();
  const double start = previous;
  double largest_step = 0.0;
  const int n = 200;
  for (int k = 1; k <= n; ++k) {
    env[1](2) = mg * k / n;
    env[0](2) = mg - env[1](2);
    const WholeBodyOutput& o = wbc.update(synthesize(st.m, st.q, env, 0.002 * k), st.in, hold);
    ASSERT_NE(o.status, WholeBodyStatus::kHolding) << o.message;
    const double x = wbc.estimated_configuration().base_position.x();
    mcpc::test::keep_max(largest_step, std::abs(x - previous));
    previous = x;
  }
  // Both feet touched at reset, so the right foot votes at its planned position: the estimate
  // ends 2 cm ahead. No step is larger than the load change per cycle times the error (with
  // the rounding of the vote), i.e. no jump.
  EXPECT_NEAR(previous - start, error, 1e-6);
  EXPECT_LT(largest_step, 1.5 * error / n);
}

TEST(WholeBodyController, TouchdownTakesTheMeasuredFoothold) {
  // A foot that enters C^d lands 1.5 cm from its plan: at touchdown its foothold is where the
  // estimate sees it, so loading it does not move the estimate (no jump, no bias).
  Standing st;
  WholeBodyController wbc(st.m, humanoid_layout());
  const double mg = st.m.total_mass() * kGravity;
  std::array<Vector6d, 4> env = st.env;
  env[0](2) = mg;
  env[1](2) = 0.0;
  // Start on the left foot alone.
  contact::ContactSet left(8);
  left.add(st.set[0]);
  WholeBodyInput in = st.in;
  in.contacts = &left;
  in.limbs[1].active = true;  // swinging
  ASSERT_TRUE(wbc.reset(synthesize(st.m, st.q, env, 0.0), in, 0.0));
  const double start = wbc.estimated_configuration().base_position.x();
  const Hold hold(wbc.output().actual.com);
  // The right foot's contact begins, planned 1.5 cm ahead of where the foot is.
  WholeBodyInput both = st.in;
  both.limbs[1].position.x() += 0.015;
  contact::ContactSet set(8);
  set.add(st.set[0]);
  set.add(sole_contact(1, {both.limbs[1].rotation, both.limbs[1].position}));
  both.contacts = &set;
  for (int k = 1; k <= 100; ++k) {
    env[1](2) = mg * k / 100;
    env[0](2) = mg - env[1](2);
    wbc.update(synthesize(st.m, st.q, env, 0.002 * k), both, hold);
  }
  EXPECT_NEAR(wbc.estimated_configuration().base_position.x(), start, 1e-9);
}

// Standing, with the right foot swinging (out of C^d, its target where it is) and the left one
// carrying the robot; `commanded_sole_z` is the height of the commanded right sole.
struct RightFootSwinging : Standing {
  const double mg = m.total_mass() * kGravity;
  contact::ContactSet left{8};
  WholeBodyInput swing = in;
  Vector3d foot = Vector3d::Zero();
  int sole = m.frame_index(kEnd[1]);
  RightFootSwinging() {
    left.add(set[0]);
    swing.contacts = &left;
    swing.limbs[1].active = true;
    foot = swing.limbs[1].position;
    env[0](2) = mg;
    env[1].setZero();
  }
  double commanded_sole_z(const WholeBodyController& w) const {
    robot::Kinematics kin(m);
    kin.update(w.commanded_configuration());
    return kin.frame_pose(sole).position.z();
  }
};

TEST(WholeBodyController, AFootThatTouchesBeforeItsPhaseIsNotDrivenIntoTheFloor) {
  // The right foot swings (out of C^d) above a floor higher than planned: its target descends
  // 2 cm below where the foot is while the foot measures 300 N. Unloaded for 0.12 s before
  // (more than the 0.1 s that arm the detection), the touch holds the commanded foot within
  // early_touchdown_depth of the touch plane; with the detection off it follows the target.
  RightFootSwinging st;
  const double mg = st.mg;
  WholeBodyInput& in = st.swing;
  const Vector3d foot = st.foot;
  // (detection on, cycles unloaded before the force, the force / m g): held; off: followed; a
  // force 0.04 s after the lift-off (a scuff of the sole leaving the floor) is no touchdown:
  // followed; 0.1 m g, above touchdown_force_fraction but below early_touchdown_force_fraction
  // (what a swinging foot's payload inertia reads), is no touchdown either: followed; with
  // early_touchdown_force_fraction at 0.01, 0.02 m g (20.6 N) is still below 5 times the foot's
  // 0.6 kg payload weight (29.4 N): followed.
  struct Case {
    bool detect;
    int unloaded;
    double force_fraction;
    double early_fraction;
  };
  const double touch = 300.0 / mg;
  const double early = WholeBodyControllerParams{}.early_touchdown_force_fraction;
  for (const auto& [detect, unloaded, force_fraction, early_fraction] :
       {Case{true, 60, touch, early}, Case{false, 60, touch, early}, Case{true, 20, touch, early},
        Case{true, 60, 0.1, early}, Case{true, 60, 0.02, 0.01}}) {
    WholeBodyControllerParams p;
    p.early_touchdown_force_fraction = early_fraction;
    if (!detect) p.early_touchdown_depth = std::numeric_limits<double>::infinity();
    double payload = 0.0;
    for (const std::string& f : p.limbs[1].payload)
      payload += st.m.frame(st.m.frame_index(f)).mass;
    ASSERT_GT(payload, 0.0);
    WholeBodyController wbc(st.m, humanoid_layout(), p);
    std::array<Vector6d, 4> env = st.env;
    ASSERT_TRUE(wbc.reset(synthesize(st.m, st.q, env, 0.0), in, 0.0));
    const Hold hold(wbc.output().actual.com);
    int k = 1;
    for (; k <= unloaded; ++k)
      wbc.update(synthesize(st.m, st.q, env, 0.002 * k), in, hold);
    env[1](2) = force_fraction * mg;
    env[0](2) = mg - env[1](2);
    WholeBodyInput down = in;
    for (const int end = k + 200; k < end; ++k) {
      const double s = std::min(1.0, (k - unloaded) / 100.0);
      down.limbs[1].position = foot - Vector3d(0.0, 0.0, 0.02 * s);
      const WholeBodyOutput& o = wbc.update(synthesize(st.m, st.q, env, 0.002 * k), down, hold);
      ASSERT_NE(o.status, WholeBodyStatus::kHolding) << o.message;
    }
    // The IK meets a reachable sole target to well below 1 mm after 100 cycles at rest.
    const bool held = detect && unloaded >= 50 &&
                      force_fraction * mg > std::max(early_fraction * mg, 5.0 * payload * kGravity);
    const double expected = foot.z() - (held ? p.early_touchdown_depth : 0.02);
    EXPECT_NEAR(st.commanded_sole_z(wbc), expected, 5e-4)
        << detect << " " << unloaded << " " << force_fraction;
  }
}

TEST(WholeBodyController, AStrikeFromTheSideIsNoTouchdown) {
  // A swinging toe that strikes a stair's nose on the way up is pushed back and down (Atlas v3
  // on walk_stairs: 2.1 kN back, 1.3 kN down). Armed (unloaded 0.12 s) and then measuring
  // 600 N back and 300 N down, 670 N in all (above the early-touchdown force), the foot has not
  // landed: nothing supports it along its target's normal. Its target descends 2 cm and the
  // commanded sole follows it, where a landing would hold it early_touchdown_depth below the
  // touch.
  RightFootSwinging st;
  const double mg = st.mg;
  WholeBodyInput& in = st.swing;
  const Vector3d foot = st.foot;
  WholeBodyController wbc(st.m, humanoid_layout());
  ASSERT_GT(670.0, wbc.params().early_touchdown_force_fraction * mg);
  std::array<Vector6d, 4> env = st.env;
  ASSERT_TRUE(wbc.reset(synthesize(st.m, st.q, env, 0.0), in, 0.0));
  const Hold hold(wbc.output().actual.com);
  int k = 1;
  for (; k <= 60; ++k)
    wbc.update(synthesize(st.m, st.q, env, 0.002 * k), in, hold);
  env[1](0) = -600.0;
  env[1](2) = -300.0;
  env[0](2) = mg + 300.0;
  env[0](0) = 600.0;
  WholeBodyInput down = in;
  for (const int end = k + 200; k < end; ++k) {
    const double s = std::min(1.0, (k - 60) / 100.0);
    down.limbs[1].position = foot - Vector3d(0.0, 0.0, 0.02 * s);
    const WholeBodyOutput& o = wbc.update(synthesize(st.m, st.q, env, 0.002 * k), down, hold);
    ASSERT_NE(o.status, WholeBodyStatus::kHolding) << o.message;
  }
  // The IK meets a reachable sole target to well below 1 mm after 100 cycles at rest.
  EXPECT_NEAR(st.commanded_sole_z(wbc), foot.z() - 0.02, 5e-4);
}

TEST(WholeBodyController, AnEarlyTouchEndsWhenTheFootGoesOnUnloaded) {
  // The servos follow the command exactly (the sensors are made from the commanded robot). The
  // swinging right foot, armed, touches something at z0 with 300 N (an early touch: its target
  // may not pass z0 by more than early_touchdown_depth), then rises 3 cm unloaded (it struck
  // something on its way, or the touch was a scuff) and its target goes down to z0 - 2 cm,
  // where nothing is. That touch is over: the commanded sole reaches z0 - 2 cm. Were it still
  // taken, the sole would stop 5 mm below z0 (15 mm short), and the foot would vote in the base
  // anchor at a point it left.
  RightFootSwinging st;
  const double mg = st.mg;
  WholeBodyInput& in = st.swing;
  const Vector3d foot = st.foot;
  WholeBodyController wbc(st.m, humanoid_layout());
  std::array<Vector6d, 4> env = st.env;
  ASSERT_TRUE(wbc.reset(synthesize(st.m, st.q, env, 0.0), in, 0.0));
  const Hold hold(wbc.output().actual.com);
  int k = 1;
  auto run = [&](int cycles, auto target_z) {
    for (int i = 0; i < cycles; ++i, ++k) {
      in.limbs[1].position = foot + Vector3d(0.0, 0.0, target_z(i));
      const WholeBodyOutput& o =
          wbc.update(synthesize(st.m, wbc.commanded_configuration(), env, 0.002 * k), in, hold);
      ASSERT_NE(o.status, WholeBodyStatus::kHolding) << o.message;
    }
  };
  run(60, [](int) { return 0.0; });  // armed
  env[1](2) = 300.0;
  env[0](2) = mg - 300.0;
  run(30, [](int) { return 0.0; });  // touched at z0
  env[1](2) = 0.0;
  env[0](2) = mg;
  run(150, [](int i) { return 0.03 * std::min(1.0, i / 100.0); });         // up 3 cm, unloaded
  run(200, [](int i) { return 0.03 - 0.05 * std::min(1.0, i / 100.0); });  // down to z0 - 2 cm
  EXPECT_NEAR(st.commanded_sole_z(wbc), foot.z() - 0.02, 5e-4);
}

TEST(WholeBodyController, AHandTargetThatAppearsStartsWhereTheHandIs) {
  // A free hand gets a target 10 cm and 0.5 rad from where it is (an approach starting at a rest
  // pose the arm is not in): the IK target starts at the commanded hand and reaches the input
  // target as a first-order lag of activation_time_constant (0.15 s). Its fastest rate is
  // 0.1 m / 0.15 s = 0.67 m/s, 1.3 mm per 2 ms cycle; the arm at its joint velocity limits
  // (about 0.012 rad per cycle at a 0.5 m lever: 6 mm) was the motion without the lag.
  Standing st;
  WholeBodyController wbc(st.m, humanoid_layout());
  ASSERT_TRUE(wbc.reset(synthesize(st.m, st.q, st.env, 0.0), st.in, 0.0));
  const Hold hold(wbc.output().actual.com);
  const int palm = st.m.frame_index("l_palm");
  robot::Kinematics kin(st.m);
  kin.update(wbc.commanded_configuration());
  const robot::Pose start = kin.frame_pose(palm);
  WholeBodyInput in = st.in;
  in.limbs[2].active = true;
  in.limbs[2].position = start.position + Vector3d(0.06, 0.0, 0.08);
  in.limbs[2].rotation = so3::exp(Vector3d(0.0, 0.5, 0.0)) * start.rotation;
  const double tau = wbc.params().activation_time_constant;
  Vector3d prev = start.position;
  double max_step = 0.0;
  const int cycles = static_cast<int>(std::ceil(6.0 * tau / 0.002));
  for (int k = 1; k <= cycles; ++k) {
    wbc.update(synthesize(st.m, st.q, st.env, 0.002 * k), in, hold);
    kin.update(wbc.commanded_configuration());
    const Vector3d p = kin.frame_pose(palm).position;
    mcpc::test::keep_max(max_step, (p - prev).norm());
    prev = p;
  }
  EXPECT_LT(max_step, 0.1 * 0.002 / tau * 1.05);
  // After 6 tau the offset is e^-6 = 0.25 % of 0.1 m: 0.25 mm.
  kin.update(wbc.commanded_configuration());
  const robot::Pose end = kin.frame_pose(palm);
  EXPECT_LT((end.position - in.limbs[2].position).norm(), 3e-4);
  EXPECT_LT(so3::log(end.rotation * in.limbs[2].rotation.transpose()).norm(), 0.5 * 0.0025 + 1e-4);
}

TEST(WholeBodyController, AFreeRotationIsLeftToTheLimbWhenItTakesIt) {
  // A hand target turned 0.6 rad about its own z (a palm on a wall whose rotation about the
  // normal the motion leaves free) and moved 4 cm. A limb that takes free rotations
  // (WholeBodyLimbFrames::free_rotation) ends with its palm on the target and its z axis along
  // the target's, and its rotation about z where its posture keeps it: the turn stays within a
  // few percent of the 0.6 rad (the posture task pulls toward the start), nowhere near the
  // target. The same target for a limb that does not take it is reached in full. Activation lag
  // 0.15 s: after 2 s it has decayed to e^-13.
  for (const bool takes : {true, false}) {
    Standing st;
    WholeBodyControllerParams p;
    p.limbs[2].free_rotation = takes;
    WholeBodyController wbc(st.m, humanoid_layout(), p);
    ASSERT_TRUE(wbc.reset(synthesize(st.m, st.q, st.env, 0.0), st.in, 0.0));
    const Hold hold(wbc.output().actual.com);
    const int palm = st.m.frame_index("l_palm");
    robot::Kinematics kin(st.m);
    kin.update(wbc.commanded_configuration());
    const robot::Pose start = kin.frame_pose(palm);
    WholeBodyInput in = st.in;
    in.limbs[2].active = true;
    in.limbs[2].free_rotation = true;
    in.limbs[2].position = start.position + Vector3d(0.0, 0.0, 0.04);
    in.limbs[2].rotation = start.rotation * so3::exp(Vector3d(0.0, 0.0, 0.6));
    for (int k = 1; k <= 1000; ++k)
      wbc.update(synthesize(st.m, st.q, st.env, 0.002 * k), in, hold);
    kin.update(wbc.commanded_configuration());
    const robot::Pose end = kin.frame_pose(palm);
    EXPECT_LT((end.position - in.limbs[2].position).norm(), 1e-6) << takes;
    const Matrix3d rel = in.limbs[2].rotation.transpose() * end.rotation;
    if (takes) {
      EXPECT_LT(std::acos(std::min(1.0, rel(2, 2))), 1e-6);  // the normals agree
      const double turn = std::atan2(rel(1, 0), rel(0, 0));  // about z, from the target
      EXPECT_LT(std::abs(turn + 0.6), 0.1) << turn;
    } else {
      EXPECT_LT(so3::log(rel).norm(), 1e-6);
    }
  }
}

// The leg servos give under load: the real ankles pitch `delta` = 0.02 rad beyond their
// command, so the real robot stands on its soles pitched forward of the IK's, and a hand placed
// by the IK lands where the real base carries the IK's point: T_real T_cmd^-1 x (centimetres
// for a hand 1.2 m above the ankles; the body's own shift by the feedback changes the figure,
// the test computes it from its ground truth). With a grasp target the IK aims on the measured
// base (grasp placement): the real hand ends on the target to the IK's tolerance (after 2 s the
// lags of 0.1-0.15 s have decayed to e^-13) and the commanded one off it by that offset. With
// max_grasp_placement = 0, or a surface target (the palm's), the commanded hand is on the
// target and the real one misses by exactly the offset.
TEST(WholeBodyController, AGraspTargetIsReachedOnTheMeasuredBase) {
  Standing st;
  const robot::RobotModel& m = st.m;
  const double delta = 0.02;
  const int ankles[2] = {m.joint_index("l_ankle_p"), m.joint_index("r_ankle_p")};
  const int sole = m.frame_index("l_sole");
  robot::Kinematics kin(m);
  kin.update(st.q);
  const robot::Pose sole0 = kin.frame_pose(sole);
  // The real robot for a commanded one: ankles deflected, base placed so the left sole stays
  // where it stands (both legs deflect alike, so the right one stays too).
  auto real = [&](const robot::Configuration& cmd) {
    robot::Configuration q = cmd;
    for (int j : ankles)
      q.joints(j) += delta;
    q.base_position.setZero();
    q.base_rotation.setIdentity();
    kin.update(q);
    const robot::Pose s = kin.frame_pose(sole);  // in the base frame
    q.base_rotation = sole0.rotation * s.rotation.transpose();
    q.base_position = sole0.position - q.base_rotation * s.position;
    return q;
  };
  for (const bool placement : {true, false}) {
    for (const bool is_grasp : {true, false}) {
      WholeBodyControllerParams p;
      if (!placement) p.max_grasp_placement = 0.0;
      WholeBodyController wbc(m, humanoid_layout(), p);
      robot::Configuration q = real(st.q);
      ASSERT_TRUE(wbc.reset(synthesize(m, q, st.env, 0.0), st.in, 0.0, st.q.joints));
      const Hold hold(wbc.output().actual.com);
      const int frame = m.frame_index(is_grasp ? "l_grasp" : "l_palm");
      kin.update(st.q);
      const robot::Pose start = kin.frame_pose(frame);
      WholeBodyInput in = st.in;
      in.limbs[2] = {true, start.position + Vector3d(0.05, 0.0, 0.05), start.rotation, is_grasp};
      for (int k = 1; k <= 1000; ++k) {
        wbc.update(synthesize(m, q, st.env, 0.002 * k), in, hold);
        q = real(wbc.commanded_configuration());
      }
      const robot::Configuration& cmd = wbc.commanded_configuration();
      const Vector3d x = in.limbs[2].position;
      const Vector3d offset =
          q.base_position +
          q.base_rotation * (cmd.base_rotation.transpose() * (x - cmd.base_position)) - x;
      ASSERT_GT(offset.norm(), 0.005);  // the deflection matters
      kin.update(q);
      const Vector3d real_miss = kin.frame_pose(frame).position - x;
      kin.update(cmd);
      const Vector3d commanded_miss = kin.frame_pose(frame).position - x;
      const std::string what = std::string("placement ") + (placement ? "on" : "off") +
                               (is_grasp ? ", grasp" : ", surface");
      if (placement && is_grasp) {
        EXPECT_LT(real_miss.norm(), 1e-3) << what;
        EXPECT_LT((commanded_miss + offset).norm(), 1e-3) << what;
      } else {
        EXPECT_LT(commanded_miss.norm(), 1e-3) << what;
        EXPECT_LT((real_miss - offset).norm(), 1e-3) << what;
      }
    }
  }
}

TEST(WholeBodyController, BridgesRejectedReadingsThenHolds) {
  Standing st;
  WholeBodyControllerParams p;
  p.max_bridged_readings = 5;
  WholeBodyController wbc(st.m, humanoid_layout(), p);
  ASSERT_TRUE(wbc.reset(synthesize(st.m, st.q, st.env, 0.0), st.in, 0.0));
  const Hold hold(wbc.output().actual.com);
  double t = 0.0;
  for (int k = 0; k < 20; ++k) {
    t += 0.002;
    ASSERT_EQ(wbc.update(synthesize(st.m, st.q, st.env, t), st.in, hold).status,
              WholeBodyStatus::kOk)
        << wbc.output().message;
  }
  const JointCommands before = wbc.output().command;
  JointCommands bridged = before;
  for (int k = 1; k <= 8; ++k) {  // a burst of NaN from the IMU
    t += 0.002;
    SensorReadings s = synthesize(st.m, st.q, st.env, t);
    s.imu.orientation.w() = std::nan("");
    const WholeBodyOutput& o = wbc.update(s, st.in, hold);
    if (k <= 5) {
      EXPECT_EQ(o.status, WholeBodyStatus::kDegraded) << k;
      EXPECT_EQ(o.bridged_readings, k);
    } else {
      EXPECT_EQ(o.status, WholeBodyStatus::kHolding) << k;
      EXPECT_NE(std::string(o.message).find("IMU"), std::string::npos) << o.message;
    }
    EXPECT_FALSE(o.sensors.ok());
    for (int j = 0; j < st.m.num_joints(); ++j) {
      // Standing still, the command hardly moves while bridged (1 mrad) and, held, stays the
      // last bridged one exactly.
      EXPECT_NEAR(o.command.positions[j], before.positions[j], 1e-3) << j;
      if (k > 5) {
        EXPECT_EQ(o.command.positions[j], bridged.positions[j]) << j << " at " << k;
      }
    }
    if (k <= 5) bridged = o.command;
  }
  t += 0.002;
  EXPECT_EQ(wbc.update(synthesize(st.m, st.q, st.env, t), st.in, hold).status,
            WholeBodyStatus::kOk);
}

// Issue 30, item 2: one reading whose stamp is far in the future but finite (1e300, +10 s, just
// past max_stamp_gap) is bridged like any rejected reading, and the good readings after it are
// kOk again at once: the bad stamp never becomes the reference (it did, and every later reading
// was "not increasing" for good: kHolding, which only a new controller left).
TEST(WholeBodyController, AFutureStampDoesNotLockTheController) {
  Standing st;
  for (const double ahead : {1e300, 10.0, 0.0501}) {
    WholeBodyController wbc(st.m, humanoid_layout());
    ASSERT_TRUE(wbc.reset(synthesize(st.m, st.q, st.env, 0.0), st.in, 0.0));
    const Hold hold(wbc.output().actual.com);
    double t = 0.0;
    for (int k = 0; k < 5; ++k) {
      t += 0.002;
      ASSERT_EQ(wbc.update(synthesize(st.m, st.q, st.env, t), st.in, hold).status,
                WholeBodyStatus::kOk);
    }
    const WholeBodyOutput& bad = wbc.update(synthesize(st.m, st.q, st.env, t + ahead), st.in, hold);
    EXPECT_EQ(bad.status, WholeBodyStatus::kDegraded) << ahead;
    EXPECT_EQ(bad.sensors.fault, SensorFault::kStampGapTooLarge) << ahead;
    for (int k = 0; k < 20; ++k) {
      t += 0.002;
      const WholeBodyOutput& o = wbc.update(synthesize(st.m, st.q, st.env, t), st.in, hold);
      ASSERT_EQ(o.status, WholeBodyStatus::kOk) << ahead << " cycle " << k << ": " << o.message;
    }
  }
}

// reset() starts a new time base: after a driver clock restart (0 after 0.998) the reset on the
// first reading of the new clock succeeds and the loop runs kOk from there; the same after a bad
// stamp, and reset() on a reading the first update() gets again.
TEST(WholeBodyController, ResetStartsANewTimeBase) {
  Standing st;
  WholeBodyController wbc(st.m, humanoid_layout());
  ASSERT_TRUE(wbc.reset(synthesize(st.m, st.q, st.env, 0.0), st.in, 0.0));
  const Hold hold(wbc.output().actual.com);
  for (int k = 1; k <= 499; ++k) {
    ASSERT_EQ(wbc.update(synthesize(st.m, st.q, st.env, 0.002 * k), st.in, hold).status,
              WholeBodyStatus::kOk);
  }
  const SensorReadings restart = synthesize(st.m, st.q, st.env, 0.0);  // the clock restarted
  ASSERT_TRUE(wbc.reset(restart, st.in, 0.0)) << wbc.output().message;
  EXPECT_EQ(wbc.update(restart, st.in, hold).status, WholeBodyStatus::kOk) << wbc.output().message;
  for (int k = 1; k <= 20; ++k) {
    const WholeBodyOutput& o = wbc.update(synthesize(st.m, st.q, st.env, 0.002 * k), st.in, hold);
    ASSERT_EQ(o.status, WholeBodyStatus::kOk) << k << ": " << o.message;
  }
  // A reset on a reading stamped 1e300 sets the time base there; the next reset on the real
  // clock replaces it.
  ASSERT_TRUE(wbc.reset(synthesize(st.m, st.q, st.env, 1e300), st.in, 0.0));
  ASSERT_TRUE(wbc.reset(synthesize(st.m, st.q, st.env, 0.1), st.in, 0.0));
  EXPECT_EQ(wbc.update(synthesize(st.m, st.q, st.env, 0.102), st.in, hold).status,
            WholeBodyStatus::kOk);
}

// Issue 30, item 3: the command's stamp is always finite and increasing: on a cycle whose
// reading has a NaN, infinite, repeated or far-future stamp (bridged, kDegraded) it is the
// previous command's plus one control period, never the reading's.
TEST(WholeBodyController, ABridgedCommandNeverCarriesABadStamp) {
  Standing st;
  const double dt = WholeBodyControllerParams{}.controller.planner.control_dt;
  for (const double bad : {std::nan(""), std::numeric_limits<double>::infinity(), 1e300, 0.0}) {
    WholeBodyController wbc(st.m, humanoid_layout());
    ASSERT_TRUE(wbc.reset(synthesize(st.m, st.q, st.env, 0.0), st.in, 0.0));
    const Hold hold(wbc.output().actual.com);
    double t = 0.0;
    for (int k = 0; k < 5; ++k) {
      t += dt;
      wbc.update(synthesize(st.m, st.q, st.env, t), st.in, hold);
    }
    const double before = wbc.output().command.stamp;
    EXPECT_EQ(before, t);
    const WholeBodyOutput& o = wbc.update(synthesize(st.m, st.q, st.env, bad), st.in, hold);
    EXPECT_EQ(o.status, WholeBodyStatus::kDegraded) << bad;
    EXPECT_TRUE(std::isfinite(o.command.stamp)) << bad;
    EXPECT_EQ(o.command.stamp, before + dt) << bad;
    t += 2.0 * dt;
    EXPECT_EQ(wbc.update(synthesize(st.m, st.q, st.env, t), st.in, hold).command.stamp, t);
  }
}

// Issue 30, item 4: a one-cycle IMU attitude jump of 180 deg is an implausible reading (bridged,
// kDegraded naming the IMU), not an IK failure; the robot tipped 20 deg about its feet, as the
// encoders and the IMU show it, is r^a diverging from r^d: kDegraded, never kOk.
TEST(WholeBodyController, AFallingEstimateIsNeverOk) {
  Standing st;
  WholeBodyController wbc(st.m, humanoid_layout());
  ASSERT_TRUE(wbc.reset(synthesize(st.m, st.q, st.env, 0.0), st.in, 0.0));
  const Hold hold(wbc.output().actual.com);
  double t = 0.0;
  for (int k = 0; k < 5; ++k) {
    t += 0.002;
    ASSERT_EQ(wbc.update(synthesize(st.m, st.q, st.env, t), st.in, hold).status,
              WholeBodyStatus::kOk);
  }
  for (const Vector3d& axis : {Vector3d(1, 0, 0), Vector3d(0, 1, 0), Vector3d(0, 0, 1)}) {
    t += 0.002;
    SensorReadings flip = synthesize(st.m, st.q, st.env, t);
    flip.imu.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(M_PI, axis)) * flip.imu.orientation;
    const WholeBodyOutput& o = wbc.update(flip, st.in, hold);
    EXPECT_EQ(o.status, WholeBodyStatus::kDegraded);
    EXPECT_EQ(o.sensors.fault, SensorFault::kImuOrientationJump) << o.message;
    EXPECT_NE(std::string(o.message).find("IMU"), std::string::npos) << o.message;
    t += 0.002;
    EXPECT_EQ(wbc.update(synthesize(st.m, st.q, st.env, t), st.in, hold).status,
              WholeBodyStatus::kOk)
        << wbc.output().message;
  }
  // Tipping forward about the toes (the soles' front edge, 0.12 m ahead of the ankles) as a
  // rigid body, 1 deg per cycle: the IMU and the encoders agree, every reading is plausible, and
  // the estimated CoM moves away from c^d. Once it is 0.2 m off (max_com_divergence, 12 deg at
  // the CoM's 0.95 m) or the attitude 0.3 rad (17 deg) off, no cycle is kOk.
  const ControllerParams cp;
  robot::Kinematics kin(st.m);
  kin.update(st.q);
  const Vector3d toe = kin.frame_pose(st.m.frame_index("l_sole")).position + Vector3d(0.12, 0, 0);
  int diverged = 0;
  for (int deg = 1; deg <= 40; ++deg) {
    const Matrix3d r = Eigen::AngleAxisd(deg * M_PI / 180.0, Vector3d::UnitY()).toRotationMatrix();
    robot::Configuration q = st.q;
    q.base_rotation = r * st.q.base_rotation;
    q.base_position = toe + r * (st.q.base_position - toe);
    t += 0.002;
    const WholeBodyOutput& o = wbc.update(synthesize(st.m, q, st.env, t), st.in, hold);
    const ControllerOutput& co = wbc.controller_output();
    const double dc = (o.actual.com - co.desired.com).norm();
    const double da = so3::log(co.desired.rotation * o.actual.rotation.transpose()).norm();
    ASSERT_TRUE(o.sensors.ok()) << deg << ": " << o.sensors.message();
    if (dc > cp.max_com_divergence || da > cp.max_attitude_divergence) {
      ++diverged;
      EXPECT_NE(o.status, WholeBodyStatus::kOk) << deg << " deg, |dc| " << dc << " m";
      EXPECT_NE(std::string(o.message).find("diverges"), std::string::npos) << o.message;
    }
  }
  EXPECT_GT(diverged, 20);  // from about 12 deg on
}

// reset() with the reference source pulls the planner's horizon (N_h + 1 samples) without
// allocating, so the first update() pulls at most one sample like every later cycle; the samples
// being the same, every command and wrench matches that of the reset() that leaves them to the
// first update(), bit for bit.
TEST(WholeBodyController, ResetWithReferencesPrefillsTheHorizon) {
  class Counting final : public CentroidalReferenceSource {
   public:
    explicit Counting(const Vector3d& c) : c_(c) {}
    CentroidalReference reference(double t) const noexcept override {
      ++calls;
      CentroidalReference r;
      r.com = c_ + Vector3d(0.01 * std::sin(3.0 * t), 0.005 * std::cos(2.0 * t), 0.0);
      return r;
    }
    mutable int calls = 0;

   private:
    Vector3d c_;
  };
  Standing st;
  WholeBodyController lazy(st.m, humanoid_layout()), eager(st.m, humanoid_layout());
  const SensorReadings s0 = synthesize(st.m, st.q, st.env, 0.0);
  ASSERT_TRUE(lazy.reset(s0, st.in, 0.0)) << lazy.output().message;
  const Counting lazy_ref(lazy.output().actual.com), eager_ref(lazy.output().actual.com);
  {
    test::AllocationScope scope;
    ASSERT_TRUE(eager.reset(s0, st.in, 0.0, eager_ref)) << eager.output().message;
    EXPECT_EQ(scope.count(), 0u);
  }
  const int n_h = eager.controller().params().planner.horizon_steps;
  EXPECT_EQ(eager_ref.calls, n_h + 1);
  EXPECT_EQ(lazy_ref.calls, 0);
  for (int k = 1; k <= 50; ++k) {
    const SensorReadings s = synthesize(st.m, st.q, st.env, 0.002 * k);
    const int before = eager_ref.calls;
    const WholeBodyOutput& ol = lazy.update(s, st.in, lazy_ref);
    const WholeBodyOutput& oe = eager.update(s, st.in, eager_ref);
    EXPECT_LE(eager_ref.calls - before, 1) << "cycle " << k;  // 2 ms cycle, 5 ms grid
    ASSERT_NE(oe.status, WholeBodyStatus::kHolding) << oe.message;
    EXPECT_EQ(ol.status, oe.status) << "cycle " << k;
    EXPECT_EQ(ol.command.positions, oe.command.positions) << "cycle " << k;
    EXPECT_EQ(lazy.controller_output().distributed_wrench,
              eager.controller_output().distributed_wrench)
        << "cycle " << k;
  }
  EXPECT_EQ(lazy_ref.calls, eager_ref.calls);
  // A refused reset pulls nothing and leaves the controller uninitialized.
  const int calls = eager_ref.calls;
  WholeBodyInput bad = st.in;
  bad.contacts = nullptr;
  EXPECT_FALSE(eager.reset(s0, bad, 0.0, eager_ref));
  EXPECT_EQ(eager_ref.calls, calls);
  EXPECT_EQ(eager.output().status, WholeBodyStatus::kNotInitialized);
}

TEST(WholeBodyController, HoldsOnBadInputAndRejectsBadResets) {
  Standing st;
  WholeBodyController wbc(st.m, humanoid_layout());
  const SensorReadings s = synthesize(st.m, st.q, st.env, 0.0);
  const Hold hold(Vector3d(0, 0, 0.95));
  EXPECT_EQ(wbc.update(s, st.in, hold).status, WholeBodyStatus::kNotInitialized);
  EXPECT_FALSE(wbc.reset(s, st.in, std::nan("")));
  WholeBodyInput none = st.in;
  none.contacts = nullptr;
  EXPECT_FALSE(wbc.reset(s, none, 0.0));
  WholeBodyInput skew = st.in;
  skew.limbs[0].rotation *= 2.0;
  EXPECT_FALSE(wbc.reset(s, skew, 0.0));
  EXPECT_NE(std::string(wbc.output().message).find("rotation"), std::string::npos);
  ASSERT_TRUE(wbc.reset(s, st.in, 0.0));
  const WholeBodyOutput& o = wbc.update(synthesize(st.m, st.q, st.env, 0.002), skew, hold);
  EXPECT_EQ(o.status, WholeBodyStatus::kHolding);
}

TEST(WholeBodyController, ConfigurationErrorsNameTheProblem) {
  const robot::RobotModel& m = test::humanoid();
  WholeBodyControllerParams p;
  p.limbs[2].ft = "no_such_frame";
  try {
    WholeBodyController wbc(m, humanoid_layout(), p);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_frame"), std::string::npos) << e.what();
  }
  HalLayout wrong = humanoid_layout();
  wrong.num_joints = 3;
  EXPECT_THROW(WholeBodyController(m, wrong), std::invalid_argument);
  WholeBodyControllerParams bad;
  bad.foothold_time_constant = 0.0;
  EXPECT_THROW(WholeBodyController(m, humanoid_layout(), bad), std::invalid_argument);
  WholeBodyControllerParams no_steps;
  no_steps.ik_max_iterations = 0;
  try {
    WholeBodyController wbc(m, humanoid_layout(), no_steps);
    ADD_FAILURE() << "ik_max_iterations = 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ik_max_iterations"), std::string::npos) << e.what();
  }
  WholeBodyControllerParams no_solves;
  no_solves.ik_max_solves = 0;
  try {
    WholeBodyController wbc(m, humanoid_layout(), no_solves);
    ADD_FAILURE() << "ik_max_solves = 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ik_max_solves = 0"), std::string::npos) << e.what();
  }
}

// Issue 30, item 8: configurations that constructed although they cannot work (walk_flat fell,
// 154 deg, with the feet's F/T frames swapped) throw std::invalid_argument naming the field and
// the frame: a limb's F/T frame lies between the base and its end (and its grasp frame), its
// payloads are distal to that sensor and named once, limbs do not share ends, and the IMU is on
// the trunk. The defaults pass.
TEST(WholeBodyController, LimbFramesMustFitTheKinematicTree) {
  const robot::RobotModel& m = test::humanoid();
  EXPECT_NO_THROW(WholeBodyController(m, humanoid_layout()));
  struct Case {
    const char* what;
    void (*edit)(WholeBodyControllerParams&);
    const char* field;
    const char* frame;
  };
  const Case cases[] = {
      {"feet F/T swapped",
       [](WholeBodyControllerParams& p) { std::swap(p.limbs[0].ft, p.limbs[1].ft); }, "limbs[0].ft",
       "r_ankle_ft"},
      {"hands F/T swapped",
       [](WholeBodyControllerParams& p) { std::swap(p.limbs[2].ft, p.limbs[3].ft); }, "limbs[2].ft",
       "r_wrist_ft"},
      {"F/T below the end", [](WholeBodyControllerParams& p) { p.limbs[2].ft = "l_grasp"; },
       "limbs[2].ft", "l_grasp"},
      {"F/T on the base", [](WholeBodyControllerParams& p) { p.limbs[0].ft = "pelvis"; },
       "limbs[0].ft", "pelvis"},
      {"two limbs, one end", [](WholeBodyControllerParams& p) { p.limbs[3].end = "l_palm"; },
       "limbs[3].end", "l_palm"},
      {"an end on another's chain",
       [](WholeBodyControllerParams& p) {
         p.limbs[1].end = "l_ankle_r_link";
         p.limbs[1].ft = "";
         p.limbs[1].payload.clear();
       },
       "limbs[1].end", "l_ankle_r_link"},
      {"payload named twice",
       [](WholeBodyControllerParams& p) {
         p.limbs[2].payload = {"l_hand", "l_hand"};
       },
       "limbs[2].payload", "l_hand"},
      {"payload in two limbs",
       [](WholeBodyControllerParams& p) { p.limbs[3].payload = {"l_hand"}; }, "limbs[3].payload",
       "l_hand"},
      {"foot payload naming the hands",
       [](WholeBodyControllerParams& p) {
         p.limbs[0].payload = {"l_hand", "r_hand"};
       },
       "limbs[0].payload", "l_hand"},
      {"payload above the sensor",
       [](WholeBodyControllerParams& p) { p.limbs[0].payload = {"l_knee_p_link"}; },
       "limbs[0].payload", "l_knee_p_link"},
      {"payload without a sensor",
       [](WholeBodyControllerParams& p) {
         p.limbs[2].ft = "";
         p.limbs[2].payload = {"l_palm"};  // massless: ignored before, named now
       },
       "limbs[2].payload", "l_palm"},
      {"grasp on the other hand",
       [](WholeBodyControllerParams& p) { p.limbs[2].grasp = "r_grasp"; }, "limbs[2].", "r_grasp"},
      {"IMU on a sole", [](WholeBodyControllerParams& p) { p.estimator.imu_frame = "l_sole"; },
       "estimator.imu_frame", "l_sole"},
      {"IMU on a forearm",
       [](WholeBodyControllerParams& p) { p.estimator.imu_frame = "r_elbow_p_link"; },
       "estimator.imu_frame", "r_elbow_p_link"},
  };
  for (const Case& c : cases) {
    WholeBodyControllerParams p;
    c.edit(p);
    try {
      WholeBodyController wbc(m, humanoid_layout(), p);
      ADD_FAILURE() << c.what << ": accepted";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(c.field), std::string::npos) << c.what << ": " << what;
      EXPECT_NE(what.find(std::string("'") + c.frame + "'"), std::string::npos)
          << c.what << ": " << what;
    }
  }
  // The trunk is any link a single limb does not hang from: an IMU on the pelvis, the chest or
  // a waist link is accepted; so is a sensor on the end's own link.
  for (const char* imu : {"pelvis", "chest", "waist_p_link", "imu"}) {
    WholeBodyControllerParams p;
    p.estimator.imu_frame = imu;
    EXPECT_NO_THROW(WholeBodyController(m, humanoid_layout(), p)) << imu;
  }
}

// The IK's work per cycle is capped (WholeBodyControllerParams::ik_max_iterations, 4 steps, and
// ik_max_solves, 6 linear solves, by default against the IK's offline 30 steps): a cycle whose
// targets the IK cannot meet within them ends there with kDegraded, never "converged", and goes
// on from its command in the next cycles, so the IK's worst case is bounded. Here a left-foot
// target 0.3 m above the foot (beyond what the joint velocity limits allow in a few cycles; the
// leg's joints block at their limits, one solve each) with a cap of 2 steps, or of 2 solves.
void ik_work_is_capped(int max_iterations, int max_solves) {
  Standing st;
  WholeBodyControllerParams p;
  p.ik_max_iterations = max_iterations;
  p.ik_max_solves = max_solves;
  WholeBodyController wbc(st.m, humanoid_layout(), p);
  ASSERT_TRUE(wbc.reset(synthesize(st.m, st.q, st.env, 0.0), st.in, 0.0));
  const Hold hold(wbc.output().actual.com);
  WholeBodyInput in = st.in;
  in.limbs[2].active = false;
  in.limbs[0].position.z() += 0.3;
  int capped = 0;
  for (int k = 1; k <= 20; ++k) {
    const WholeBodyOutput& o = wbc.update(synthesize(st.m, st.q, st.env, 0.002 * k), in, hold);
    EXPECT_LE(o.ik.iterations, max_iterations) << "cycle " << k;
    EXPECT_LE(o.ik.solves, max_solves) << "cycle " << k;
    EXPECT_GE(o.ik.solves, o.ik.iterations) << "cycle " << k;  // one solve per step at least
    const bool at_cap = o.ik.iterations == max_iterations || o.ik.solves == max_solves;
    if (o.ik.status == robot::IkStatus::kConverged) {
      // Honest: "converged" only with every task within its tolerance at the sent command.
      EXPECT_LE(o.ik.max_position_error, p.ik.position_tolerance) << "cycle " << k;
      EXPECT_LE(o.ik.max_orientation_error, p.ik.orientation_tolerance) << "cycle " << k;
    } else {
      EXPECT_EQ(o.status, WholeBodyStatus::kDegraded) << o.message;
    }
    if (o.ik.status == robot::IkStatus::kIterationLimit) {
      ++capped;
      EXPECT_TRUE(at_cap) << "cycle " << k << ": " << o.ik.iterations << " steps, " << o.ik.solves
                          << " solves";
    }
  }
  EXPECT_GT(capped, 0);
}

TEST(WholeBodyController, IkStepsPerCycleAreCapped) {
  const WholeBodyControllerParams defaults;
  EXPECT_EQ(defaults.ik_max_iterations, 4);
  EXPECT_EQ(defaults.ik_max_solves, 6);
  ik_work_is_capped(2, 100);
}

TEST(WholeBodyController, IkSolvesPerCycleAreCapped) { ik_work_is_capped(100, 2); }

TEST(WholeBodyController, UpdateAllocatesNothing) {
  Standing st;
  WholeBodyController wbc(st.m, humanoid_layout());
  ASSERT_TRUE(wbc.reset(synthesize(st.m, st.q, st.env, 0.0), st.in, 0.0));
  const Hold hold(wbc.output().actual.com + Vector3d(0.01, 0.0, 0.0));
  std::vector<SensorReadings> readings;
  for (int k = 1; k <= 50; ++k)
    readings.push_back(synthesize(st.m, st.q, st.env, 0.002 * k));
  test::AllocationScope scope;
  for (const SensorReadings& s : readings) {
    wbc.update(s, st.in, hold);
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_NE(wbc.output().status, WholeBodyStatus::kHolding) << wbc.output().message;
}

}  // namespace
}  // namespace mcpc
