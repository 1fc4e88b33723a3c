// Grasps in the simulation (mcpc/mujoco/grasp.hpp): the weld (by default a hinge about the bar)
// of a grasp phase engages where the hand is (nothing moves), carries the hand's wrench into the
// ground truth, releases at the end of the phase, and slips (released, reported) beyond its
// force limit.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "common/alloc_counter.hpp"
#include "common/keep_max.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/mujoco/grasp.hpp"
#include "mcpc/mujoco/scene.hpp"
#include "mcpc/robot/kinematics.hpp"
#include "mujoco_test_util.hpp"

namespace mcpc::sim {
namespace {

std::string vec(const Vector3d& v) {
  char buf[128];
  std::snprintf(buf, sizeof(buf), "[%.9f, %.9f, %.9f]", v.x(), v.y(), v.z());
  return buf;
}

/// The humanoid standing in its crouch with the left hand holding, from 0.5 s to 1.5 s, a bar
/// placed exactly on its grasp frame in that crouch.
struct GraspFixture {
  /// `grasp_radius` > 0: the bar's radius [m] (else the motion default), `from_start`: the hand
  /// holds it from 0 s.
  explicit GraspFixture(bool hinge = true, double grasp_radius = 0.0, bool from_start = false) {
    MujocoRobot plain(test::humanoid_params());
    crouch = plain.keyframe_configuration("crouch");
    robot::Kinematics kin(test::humanoid());
    kin.update(crouch);
    const robot::Pose grasp = kin.frame_pose(test::humanoid().frame_index("l_grasp"));
    const robot::Pose ls = kin.frame_pose(test::humanoid().frame_index("l_sole"));
    const robot::Pose rs = kin.frame_pose(test::humanoid().frame_index("r_sole"));
    const Vector3d rpy = so3::to_euler_zyx(grasp.rotation) * 180.0 / M_PI;
    const std::string yaml =
        "name: grasp_test\n"
        "defaults: {mu: 0.6, size: [0.24, 0.14]" +
        (grasp_radius > 0.0 ? ", grasp_radius: " + std::to_string(grasp_radius) : "") +
        "}\n"
        "contacts:\n"
        "  lf: {position: " +
        vec(ls.position) +
        "}\n"
        "  rf: {position: " +
        vec(rs.position) +
        "}\n"
        "  bar: {position: " +
        vec(grasp.position) + ", rpy_deg: " + vec(rpy) +
        ", kind: grasp}\n"
        "limbs:\n"
        "  left_foot: [{start: 0, end: 2, contact: lf}]\n"
        "  right_foot: [{start: 0, end: 2, contact: rf}]\n"
        "  left_hand: [{start: " +
        std::string(from_start ? "0" : "0.5") + ", end: 1.5, contact: bar}]\n";
    motion = motion::load_motion_string(yaml, "grasp_test");
    SceneOptions so;
    so.robot_mjcf = test::model_dir() + "/mcpc_humanoid_robot.xml";
    so.grasp_hinge = hinge;
    const Scene scene = make_scene(motion, so);
    for (const SceneElement& e : scene.elements) {
      if (e.kind == SceneElement::Kind::kBar) bars.push_back({e.limb, e.phase, e.name});
    }
    MujocoRobotParams p = test::humanoid_params();
    p.scene_path.clear();
    p.scene_xml = scene.xml;
    p.asset_dir = test::model_dir();
    robot = std::make_unique<MujocoRobot>(p);
    robot->reset(crouch);
    cmd = robot->keyframe_command("crouch");
    site = mj_name2id(robot->model(), mjOBJ_SITE, "l_grasp");
  }
  Vector3d site_position() const {
    const mjtNum* x = robot->data()->site_xpos + 3 * site;
    return Vector3d(x[0], x[1], x[2]);
  }
  robot::Configuration crouch;
  motion::Motion motion;
  std::unique_ptr<MujocoRobot> robot;
  JointCommands cmd;
  int site = -1;
  std::vector<GraspOptions::Bar> bars;  // the scene's bar geoms
};

TEST(Grasp, EngagesWhereTheHandIsHoldsAndReleasesAtThePhaseEnd) {
  GraspFixture f;
  GraspManager grasps(f.motion, *f.robot);
  const double dt = f.robot->params().control_dt;
  Vector3d before = f.site_position();
  bool saw_engage = false;
  test::AllocationScope scope;
  for (int k = 0; k < 1000; ++k) {  // 2 s
    f.robot->write(f.cmd);
    f.robot->advance();
    const double t = (k + 1) * dt;
    before = f.site_position();
    const int engaged_before = grasps.count(GraspEvent::Kind::kEngaged);
    grasps.update(t);
    if (grasps.count(GraspEvent::Kind::kEngaged) > engaged_before) {
      saw_engage = true;
      // Engaging recomputes the state but moves nothing.
      EXPECT_LT((f.site_position() - before).norm(), 1e-12);
      EXPECT_GE(t, 0.5 - 1e-9);
      EXPECT_LT(t, 0.5 + dt + 1e-9);  // the first cycle of the phase: the hand is on the bar
    }
    const GroundTruth& gt = f.robot->ground_truth();
    const bool holding = t >= 0.5 - 1e-9 && t < 1.5 - 1e-9;
    EXPECT_EQ(grasps.holding(2), holding) << t;
    EXPECT_EQ(gt.limb_grasps[2], holding ? 1 : 0) << t;
  }
  EXPECT_EQ(scope.count(), 0u);  // update() allocates nothing
  EXPECT_TRUE(saw_engage);
  ASSERT_EQ(grasps.events().size(), 2u);
  EXPECT_EQ(grasps.events()[0].kind, GraspEvent::Kind::kEngaged);
  EXPECT_EQ(grasps.events()[1].kind, GraspEvent::Kind::kReleased);
  EXPECT_NEAR(grasps.events()[1].time, 1.5, dt + 1e-9);
  // Standing still the hand barely loads its bar: the arm servo holds the hand; the weld takes
  // a share of the hand's 9 N weight at most plus the settling of the stance.
  EXPECT_LT(grasps.peak_force()[2], 30.0);
}

TEST(Grasp, GroundTruthCarriesTheWeldWrench) {
  GraspFixture f;
  GraspManager grasps(f.motion, *f.robot);
  const double dt = f.robot->params().control_dt;
  // Push the robot down through its base while the hand holds: the weld carries part of it.
  for (int k = 0; k < 400; ++k) {
    const double t = (k + 1) * dt;
    if (k == 300) f.robot->set_external_wrench(Vector3d(0, 0, -200), Vector3d::Zero(), 0.2);
    f.robot->write(f.cmd);
    f.robot->advance();
    grasps.update(t);
  }
  const GroundTruth& gt = f.robot->ground_truth();
  const int eq = f.robot->find_weld(grasp_weld_name(2, 0));
  ASSERT_GE(eq, 0);
  ASSERT_TRUE(f.robot->weld_active(eq));
  const Vector6d w = f.robot->weld_wrench(eq);
  EXPECT_GT(w.head<3>().norm(), 1.0);
  EXPECT_LT((gt.limb_grasp_wrench[2] - w).norm(), 1e-9 * (1.0 + w.norm()));
  // The hand touches nothing else, so its contact wrench is the weld's.
  EXPECT_EQ(gt.limb_contacts[2], 0);
  EXPECT_LT((gt.limb_contact_wrench[2] - w).norm(), 1e-9 * (1.0 + w.norm()));
  // Newton-Euler on the hand (0.9 kg, nearly still): the F/T reading (distal on proximal, site
  // frame) balances the weld wrench and the hand's weight within the hand's small accelerations.
  const SensorReadings& s = gt.sensors;
  const mjtNum* xm =
      f.robot->data()->site_xmat + 9 * mj_name2id(f.robot->model(), mjOBJ_SITE, "l_wrist_ft");
  Matrix3d r;
  r << xm[0], xm[1], xm[2], xm[3], xm[4], xm[5], xm[6], xm[7], xm[8];
  const Vector3d f_world = r * s.ft[2].force;
  const Vector3d expected = w.head<3>() + Vector3d(0, 0, -0.9 * 9.80665);
  EXPECT_LT((f_world - expected).norm(), 2.0)
      << f_world.transpose() << " vs " << expected.transpose();
}

// The grip's moment about the bar axis through the grasp site, and across it, while the wrist
// roll (its axis parallel to the bar) is commanded 0.2 rad away from where the hand took the bar
// and the base is pushed down: a hinge takes no moment about the bar (its two pivots lie on the
// axis: 3e-14 N m with 185 N on the grip) and the hand turns on the bar (0.14 rad), yet it holds
// the moments across it (4 N m); a weld holds the hand against the wrist servo (69 N m about
// the bar, 0.002 rad of turn). On the ladder that torque about the rung wound the wrist roll
// command up to 1.4 rad from the encoder and the humanoid fell at 3.3 s (docs/mujoco.md).
struct GripMoments {
  double about = 0.0, across = 0.0, force = 0.0, turn = 0.0;  // [N m], [N], [rad]
};
GripMoments grip_moments(bool hinge) {
  GraspFixture f(hinge);
  GraspManager grasps(f.motion, *f.robot);
  const int ft = mj_name2id(f.robot->model(), mjOBJ_SITE, "l_wrist_ft");
  JointCommands roll = f.cmd;
  roll.positions[static_cast<std::size_t>(test::humanoid().joint_index("l_wrist_r"))] += 0.2;
  const double dt = f.robot->params().control_dt;
  Matrix3d r_engaged = Matrix3d::Identity();
  GripMoments g;
  for (int k = 0; k < 700; ++k) {  // hold from 0.5 s, roll from 0.8 s, push from 1.1 s
    const double t = (k + 1) * dt;
    if (k == 550) f.robot->set_external_wrench(Vector3d(0, 0, -200), Vector3d::Zero(), 0.3);
    f.robot->write(k < 400 ? f.cmd : roll);
    f.robot->advance();
    grasps.update(t);
    const mjtNum* xm = f.robot->data()->site_xmat + 9 * f.site;
    Matrix3d r_site;
    r_site << xm[0], xm[1], xm[2], xm[3], xm[4], xm[5], xm[6], xm[7], xm[8];
    if (k == 250) r_engaged = r_site;
    if (k < 600) continue;
    const int eq = f.robot->find_weld(grasp_weld_name(2, 0));
    const Vector6d w = f.robot->weld_wrench(eq);  // moment about the F/T site
    const mjtNum* p = f.robot->data()->site_xpos + 3 * ft;
    const Vector3d n =
        w.tail<3>() + (Vector3d(p[0], p[1], p[2]) - f.site_position()).cross(w.head<3>());
    const Vector3d axis = r_site.col(1);  // the hand's grip axis: its pivots lie on it
    g.about = std::max(g.about, std::abs(axis.dot(n)));
    mcpc::test::keep_max(g.across, (n - axis.dot(n) * axis).norm());
    mcpc::test::keep_max(g.force, w.head<3>().norm());
    mcpc::test::keep_max(g.turn,
                         std::abs(r_engaged.col(1).dot(so3::log(r_site * r_engaged.transpose()))));
  }
  return g;
}

TEST(Grasp, AHingeGripTurnsOnTheBarAndHoldsAcrossIt) {
  const GripMoments hinge = grip_moments(true), weld = grip_moments(false);
  EXPECT_GT(hinge.force, 10.0);
  EXPECT_LT(hinge.about, 1e-9 * (1.0 + hinge.force));
  EXPECT_GT(hinge.across, 1.0);
  EXPECT_GT(hinge.turn, 0.05);  // the hand turns on the bar with the wrist
  EXPECT_GT(weld.about, 10.0);  // the weld holds the wrist servo's torque
  EXPECT_LT(weld.turn, 0.02);
}

TEST(Grasp, ABarPulledBeyondTheLimitSlipsAndIsReported) {
  GraspFixture f;
  GraspOptions o;
  o.force_limit = 20.0;  // N: a weak grip
  GraspManager grasps(f.motion, *f.robot, o);
  // From 0.8 s the arm pulls the held hand away (shoulder pitch 0.6 rad forward): the arm servo
  // (1500 N m/rad) loads the grip far beyond 20 N.
  JointCommands pull = f.cmd;
  pull.positions[static_cast<std::size_t>(test::humanoid().joint_index("l_shoulder_p"))] -= 0.6;
  const double dt = f.robot->params().control_dt;
  for (int k = 0; k < 1000; ++k) {
    const double t = (k + 1) * dt;
    f.robot->write(k < 400 ? f.cmd : pull);
    f.robot->advance();
    grasps.update(t);
  }
  EXPECT_EQ(grasps.count(GraspEvent::Kind::kEngaged), 1);
  EXPECT_EQ(grasps.count(GraspEvent::Kind::kSlipped), 1);
  EXPECT_EQ(grasps.count(GraspEvent::Kind::kReleased), 0);  // not re-engaged after the slip
  EXPECT_FALSE(grasps.holding(2));
  for (const GraspEvent& e : grasps.events()) {
    if (e.kind == GraspEvent::Kind::kSlipped) {
      EXPECT_GT(e.force, o.force_limit);
      EXPECT_GE(e.time, 0.8);
    }
  }
}

TEST(Grasp, AHandAwayFromItsBarMissesIt) {
  GraspFixture f;
  GraspOptions o;
  o.capture_distance = 0.03;
  GraspManager grasps(f.motion, *f.robot, o);
  // Lower the arm: shoulder pitch forward by 0.6 rad moves the hand about 0.3 m away.
  JointCommands cmd = f.cmd;
  cmd.positions[static_cast<std::size_t>(test::humanoid().joint_index("l_shoulder_p"))] -= 0.6;
  const double dt = f.robot->params().control_dt;
  for (int k = 0; k < 1000; ++k) {
    f.robot->write(k < 100 ? f.cmd : cmd);
    f.robot->advance();
    grasps.update((k + 1) * dt);
  }
  EXPECT_EQ(grasps.count(GraspEvent::Kind::kEngaged), 0);
  EXPECT_EQ(grasps.count(GraspEvent::Kind::kMissed), 1);
}

// A palm that reaches into the bar it holds: the humanoid's palm face is 30 mm from its grasp
// axis, the bar's radius here 31 mm (DRC-HUBO's palm boxes: 18.5 mm from the axis of a 20 mm
// bar). Held from 0 s, released at 1.5 s, the arm swung away from 1.6 s.
struct PalmInBar {
  double held_force = 0.0;  // largest grip force while held [N]
  int hand_contacts = 0;    // cycles with a hand contact until the arm swings away
  bool collides_at_end = false;
};
PalmInBar palm_in_bar(double radius, bool set_bar_off) {
  GraspFixture f(true, radius, true);
  GraspOptions o;
  o.force_limit = 1e6;  // measure, never slip
  if (set_bar_off) o.bar_geoms = f.bars;
  EXPECT_EQ(f.bars.size(), 1u);
  GraspManager grasps(f.motion, *f.robot, o);
  grasps.update(0.0);  // held from the start
  EXPECT_TRUE(grasps.holding(2));
  const int bar = mj_name2id(f.robot->model(), mjOBJ_GEOM, f.bars.at(0).geom.c_str());
  JointCommands away = f.cmd;
  away.positions[static_cast<std::size_t>(test::humanoid().joint_index("l_shoulder_p"))] -= 0.6;
  const double dt = f.robot->params().control_dt;
  PalmInBar r;
  for (int k = 0; k < 1250; ++k) {  // 2.5 s
    const double t = (k + 1) * dt;
    f.robot->write(t < 1.6 ? f.cmd : away);
    f.robot->advance();
    grasps.update(t);
    const GroundTruth& gt = f.robot->ground_truth();
    if (grasps.holding(2))
      r.held_force = std::max(r.held_force, gt.limb_grasp_wrench[2].head<3>().norm());
    if (t < 1.6 && gt.limb_contacts[2] > 0) ++r.hand_contacts;
  }
  EXPECT_EQ(grasps.count(GraspEvent::Kind::kReleased), 1);
  r.collides_at_end = f.robot->model()->geom_contype[bar] != 0;
  return r;
}

TEST(Grasp, AHeldBarDoesNotPushOnTheHandHoldingIt) {
  const PalmInBar off = palm_in_bar(0.031, true), on = palm_in_bar(0.031, false);
  const PalmInBar clear = palm_in_bar(0.02, false);  // 10 mm between the palm and the bar
  // Without: the palm box, 1 mm inside the bar, pushes the hand off it and the grip holds it
  // there: hundreds of newtons of grip force for a hand of 9 N.
  EXPECT_GT(on.held_force, 100.0);
  EXPECT_GT(on.hand_contacts, 0);
  // With the held bar off, the grip carries what it carries for a bar clear of the palm (the
  // hand's weight and the settling of the stance from 0 s), the hand touches nothing while held
  // nor after the release while it is still inside the bar, and the bar collides again once
  // the arm took the hand clear of it.
  EXPECT_EQ(clear.hand_contacts, 0);
  EXPECT_NEAR(off.held_force, clear.held_force, 1e-6 * clear.held_force);
  EXPECT_EQ(off.hand_contacts, 0);
  EXPECT_TRUE(off.collides_at_end);
}

TEST(Grasp, InvalidOptionsNameTheField) {
  GraspFixture f;
  GraspOptions o;
  o.force_limit = -1.0;
  try {
    GraspManager g(f.motion, *f.robot, o);
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("GraspOptions.force_limit"), std::string::npos);
  }
}

}  // namespace
}  // namespace mcpc::sim
