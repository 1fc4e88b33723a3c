// MotionInput, the per-cycle input of the whole-body controller: a free hand approaches its
// first contact from its rest pose, backs off after its last one and returns to the rest pose
// (held in the body frame), continuously and without allocating; grasp targets are flagged; a
// moving environment can be known or nominal only.
#include <gtest/gtest.h>

#include <cmath>

#include "common/alloc_counter.hpp"
#include "common/keep_max.hpp"
#include "mcpc/control/motion_input.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/motion/motion_file.hpp"

namespace mcpc::sim {
namespace {

// Feet 0-4 s; the left hand free until 1.5 s, on a wall (normal -y) 1.5-2.5 s, free after; the
// right hand holds a bar from the start (0-1 s) and is free after.
const char* kMotion = R"(
name: approach_test
defaults: {mu: 0.6, size: [0.24, 0.14]}
reference: {rule: support_centre, vertical_offset: 0.95}
contacts:
  lf: {position: [0, 0.1, 0]}
  rf: {position: [0, -0.1, 0]}
  wall: {position: [0.2, 0.5, 1.1], rpy_deg: [-90, 0, 180], size: [0.1, 0.1]}
  bar: {position: [0.3, -0.3, 0.9], kind: grasp}
limbs:
  left_foot: [{start: 0, end: 4, contact: lf}]
  right_foot: [{start: 0, end: 4, contact: rf}]
  left_hand: [{start: 1.5, end: 2.5, contact: wall}]
  right_hand: [{start: 0, end: 1, contact: bar}]
)";

robot::Pose rest_pose(double y) {
  robot::Pose p;
  p.position = Vector3d(0.0, y, -0.2);  // relative to c^ref, axes of alpha^ref
  p.rotation = so3::exp(Vector3d(0.0, 0.0, 0.3));
  return p;
}

class MotionInputTest : public ::testing::Test {
 protected:
  MotionInputTest() : motion_(motion::load_motion_string(kMotion, "approach_test")), in_(motion_) {
    in_.set_rest_pose(2, rest_pose(0.3), rest_pose(0.3));
    in_.set_rest_pose(3, rest_pose(-0.3), rest_pose(-0.3));
  }
  motion::Motion motion_;
  MotionInput in_;
};

TEST_F(MotionInputTest, FreeHandApproachesFromRestAndBacksOffAfterItsContact) {
  LimbApproachParams a;
  a.approach_time = 1.0;  // the window starts after the motion's start (0.5 s)
  in_.set_approach_params(a);
  const motion::ContactSpec& wall = motion_.sequence.phases(2)[0].contact;
  const Vector3d n = wall.pose.rotation.col(2);  // into the hand
  // Before the window: the rest pose (no body frame set: at the reference); at its start too.
  const WholeBodyLimbTarget before = in_.update(0.4).limbs[2];
  ASSERT_TRUE(before.active);
  EXPECT_LT((before.position - (in_.timeline().sample(0.4).com + rest_pose(0.3).position)).norm(),
            1e-9);
  const double t_a = 1.5 - a.approach_time;
  const WholeBodyLimbTarget start = in_.update(t_a + 1e-9).limbs[2];
  ASSERT_TRUE(start.active);
  const CentroidalReference r = in_.timeline().sample(t_a);
  EXPECT_LT((start.position - (r.com + rest_pose(0.3).position)).norm(), 1e-6);
  EXPECT_LT((start.rotation - rest_pose(0.3).rotation).norm(), 1e-6);
  EXPECT_FALSE(start.grasp);
  // At 3/4 of the window: the pre-contact pose, clearance along the normal, contact rotation.
  const WholeBodyLimbTarget pre = in_.update(t_a + 0.75 * a.approach_time).limbs[2];
  EXPECT_LT((pre.position - (wall.pose.position + a.clearance * n)).norm(), 1e-9);
  EXPECT_LT((pre.rotation - wall.pose.rotation).norm(), 1e-9);
  // Continuous up to the contact, which it reaches at the phase start.
  Vector3d last = start.position;
  double max_step = 0.0;
  for (double t = t_a + 0.002; t < 1.5; t += 0.002) {
    const WholeBodyLimbTarget& x = in_.update(t).limbs[2];
    mcpc::test::keep_max(max_step, (x.position - last).norm());
    last = x.position;
  }
  const WholeBodyLimbTarget on = in_.update(1.5).limbs[2];
  EXPECT_LT((on.position - wall.pose.position).norm(), 1e-12);
  EXPECT_LT((last - on.position).norm(), 1e-3);
  // Minimum jerk: peak speed 1.875 d / T over each stage; with d <= 0.6 m, T = 0.75 s and 2 ms
  // steps a step stays below 1.875 * 0.6 / 0.75 * 0.002 = 3 mm.
  EXPECT_LT(max_step, 3e-3);
  // After the contact: backs off along the normal over retreat_time, then returns to the rest
  // pose over return_time, continuously, and holds it.
  const double t_r = 2.5 + a.retreat_time;
  const WholeBodyLimbTarget off = in_.update(t_r - 1e-6).limbs[2];
  ASSERT_TRUE(off.active);
  EXPECT_LT((off.position - (wall.pose.position + a.clearance * n)).norm(), 1e-6);
  // Half-way back: clearance further out along the normal than the straight path.
  const WholeBodyLimbTarget mid = in_.update(t_r + 0.5 * a.return_time).limbs[2];
  const Vector3d straight =
      0.5 * (off.position + in_.timeline().sample(t_r + 0.5 * a.return_time).com +
             rest_pose(0.3).position);
  EXPECT_NEAR((mid.position - straight).dot(n), a.clearance, 1e-6);
  last = off.position;
  Matrix3d last_r = off.rotation;
  max_step = 0.0;
  double max_turn = 0.0;
  for (double t = t_r; t < t_r + a.return_time + 0.1; t += 0.002) {
    const WholeBodyLimbTarget& x = in_.update(t).limbs[2];
    ASSERT_TRUE(x.active);
    mcpc::test::keep_max(max_step, (x.position - last).norm());
    mcpc::test::keep_max(max_turn, so3::log(x.rotation * last_r.transpose()).norm());
    last = x.position;
    last_r = x.rotation;
  }
  // Minimum jerk over return_time (0.6 s), the arc 4 s (1 - s) clearance on top: d <= 0.6 m and
  // angles <= pi give steps below 1.875 (0.6 + 4 x 0.08) / 0.6 * 0.002 = 5.75 mm and
  // 1.875 * pi / 0.6 * 0.002 = 20 mrad.
  EXPECT_LT(max_step, 5.75e-3);
  EXPECT_LT(max_turn, 0.02);
  const double t_end = t_r + a.return_time + 0.2;
  const WholeBodyLimbTarget rest = in_.update(t_end).limbs[2];
  ASSERT_TRUE(rest.active);
  EXPECT_FALSE(rest.grasp);
  EXPECT_LT((rest.position - (in_.timeline().sample(t_end).com + rest_pose(0.3).position)).norm(),
            1e-9);
  EXPECT_LT((rest.rotation - rest_pose(0.3).rotation).norm(), 1e-9);
  // Without hold_rest the hand is free after the retreat (and before the approach).
  a.hold_rest = false;
  in_.set_approach_params(a);
  EXPECT_FALSE(in_.update(t_end).limbs[2].active);
  EXPECT_FALSE(in_.update(0.4).limbs[2].active);
}

// The rest pose is held in the body frame once one is given: it moves and turns with it.
TEST_F(MotionInputTest, RestPoseIsHeldInTheBodyFrame) {
  const Vector3d c(0.3, -0.1, 0.8);
  const Matrix3d r = so3::exp(Vector3d(0.05, -0.1, 0.4));
  in_.set_body_frame(c, r);
  const WholeBodyLimbTarget& x = in_.update(3.5).limbs[2];
  ASSERT_TRUE(x.active);
  EXPECT_LT((x.position - (c + r * rest_pose(0.3).position)).norm(), 1e-12);
  EXPECT_LT((x.rotation - r * rest_pose(0.3).rotation).norm(), 1e-12);
}

// A hand that leaves a bar backs off with its grasp frame, then returns to the rest pose of its
// end frame: the first end-frame target is where the end frame is when the grasp frame is at the
// back-off pose (the two frames' fixed offset, taken from the rest poses).
TEST_F(MotionInputTest, ReturnFromABarStartsWhereTheEndFrameIs) {
  robot::Pose grasp_rel;  // the grasp frame 0.1 m along the end frame's x, turned about its z
  grasp_rel.rotation = so3::exp(Vector3d(0.0, 0.0, 0.5));
  grasp_rel.position = Vector3d(0.1, 0.0, 0.0);
  const robot::Pose end = rest_pose(-0.3);
  robot::Pose grasp;
  grasp.rotation = end.rotation * grasp_rel.rotation;
  grasp.position = end.position + end.rotation * grasp_rel.position;
  in_.set_rest_pose(3, end, grasp);
  const motion::ContactSpec& bar = motion_.sequence.phases(3)[0].contact;
  const double t_r = 1.0 + in_.approach_params().retreat_time;
  const WholeBodyLimbTarget x = in_.update(t_r + 1e-9).limbs[3];
  ASSERT_TRUE(x.active);
  EXPECT_FALSE(x.grasp);
  const Matrix3d back_r = bar.pose.rotation;
  const Vector3d back_p =
      bar.pose.position + in_.approach_params().clearance * bar.pose.rotation.col(2);
  // end = grasp * grasp_rel^-1
  const Matrix3d want_r = back_r * grasp_rel.rotation.transpose();
  const Vector3d want_p = back_p - want_r * grasp_rel.position;
  EXPECT_LT((x.position - want_p).norm(), 1e-6);
  EXPECT_LT((x.rotation - want_r).norm(), 1e-6);
}

TEST_F(MotionInputTest, GraspTargetsAreFlaggedAndBarsAreLeftAlongTheirZ) {
  const motion::ContactSpec& bar = motion_.sequence.phases(3)[0].contact;
  const WholeBodyLimbTarget& held = in_.update(0.5).limbs[3];
  EXPECT_TRUE(held.active);
  EXPECT_TRUE(held.grasp);
  const WholeBodyLimbTarget& off =
      in_.update(1.0 + in_.approach_params().retreat_time - 1e-6).limbs[3];
  EXPECT_TRUE(off.grasp);
  const Vector3d back = bar.pose.rotation.col(2);  // z: from the bar into the palm
  EXPECT_LT((off.position - (bar.pose.position + in_.approach_params().clearance * back)).norm(),
            1e-6);
}

TEST_F(MotionInputTest, AFirstContactCloserToTheStartThanTheWindowStartsReady) {
  LimbApproachParams a;
  a.approach_time = 2.0;  // the left hand's window would start at -0.5 s
  in_.set_approach_params(a);
  const motion::ContactSpec& wall = motion_.sequence.phases(2)[0].contact;
  const WholeBodyLimbTarget& t0 = in_.update(0.0).limbs[2];
  ASSERT_TRUE(t0.active);
  EXPECT_LT((t0.position - (wall.pose.position + a.clearance * wall.pose.rotation.col(2))).norm(),
            1e-9);
}

TEST_F(MotionInputTest, UpdateAllocatesNothing) {
  test::AllocationScope scope;
  for (double t = 0.0; t < 4.0; t += 0.002)
    in_.update(t);
  EXPECT_EQ(scope.count(), 0u);
}

const char* kMoving = R"(
name: moving_test
defaults: {mu: 0.6, size: [0.24, 0.14]}
contacts:
  lf: {position: [0, 0.1, 0], moving: {translation: [0.02, 0, 0], period: 2}}
  rf: {position: [0, -0.1, 0]}
limbs:
  left_foot: [{start: 0, end: 4, contact: lf}]
  right_foot: [{start: 0, end: 4, contact: rf}]
)";

TEST(MotionInput, MovingEnvironmentKnownOrNominalOnly) {
  const motion::Motion m = motion::load_motion_string(kMoving, "moving_test");
  MotionInput in(m);
  const double t = 0.5;  // sin(pi / 2) = 1: 20 mm off the nominal pose
  const Vector3d moved = m.sequence.phases(0)[0].contact.pose_at(t).position;
  const Vector3d nominal = m.sequence.phases(0)[0].contact.pose.position;
  ASSERT_GT((moved - nominal).norm(), 0.019);
  EXPECT_LT((in.update(t).limbs[0].position - moved).norm(), 1e-12);
  EXPECT_LT((in.contacts().find(0)->position() - moved).norm(), 1e-12);
  in.set_environment_motion_known(false);
  EXPECT_LT((in.update(t).limbs[0].position - nominal).norm(), 1e-12);
  EXPECT_LT((in.contacts().find(0)->position() - nominal).norm(), 1e-12);
}

}  // namespace
}  // namespace mcpc::sim
