#include <gtest/gtest.h>

#include <cmath>

#include "common/alloc_counter.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/motion/reference_rules.hpp"
#include "mcpc/preview/centroidal_planner.hpp"

namespace {

using mcpc::Limb;
using mcpc::Vector3d;
using namespace mcpc::motion;

ContactSpec surface(double x, double y, double z, double yaw = 0.0) {
  Pose p;
  p.position = Vector3d(x, y, z);
  p.rotation = mcpc::so3::from_euler_zyx(Vector3d(0, 0, yaw));
  return make_rectangle_contact(p, 0.24, 0.14, 0.6, 0.01);
}

ContactSpec grasp(double x, double y, double z) {
  Pose p;
  p.position = Vector3d(x, y, z);
  return make_grasp_contact(p, 0.02, 0.08, 4);
}

// Right step up a 0.15 m stair while both hands hold: DS [0,1), SS on LF [1,1.8), DS [1.8,3].
ContactSequence stair_step(double yaw = 0.0) {
  ContactSequence s;
  const double c = std::cos(yaw), sn = std::sin(yaw);
  auto at = [&](double x, double y) { return Vector3d(c * x - sn * y, sn * x + c * y, 0.0); };
  const Vector3d lf = at(0, 0.1), rf0 = at(0, -0.1), rf1 = at(0.3, -0.1);
  s.add_contact_phase(Limb::kLeftFoot, 0.0, 3.0, surface(lf.x(), lf.y(), 0.0, yaw));
  s.add_contact_phase(Limb::kRightFoot, 0.0, 1.0, surface(rf0.x(), rf0.y(), 0.0, yaw));
  s.add_swing_phase(Limb::kRightFoot, 1.0, 1.8);
  s.add_contact_phase(Limb::kRightFoot, 1.8, 3.0, surface(rf1.x(), rf1.y(), 0.15, yaw));
  s.add_contact_phase(Limb::kLeftHand, 0.0, 3.0, grasp(0.2, 0.4, 1.0));
  s.add_contact_phase(Limb::kRightHand, 0.0, 3.0, grasp(0.2, -0.4, 1.0));
  s.finalize();
  return s;
}

TEST(ReferenceRules, SupportCentreInSingleAndDoubleSupport) {
  const ContactSequence s = stair_step();
  ReferenceRuleParams p;  // support centre, 0.95 m
  const ReferenceTimeline tl(s, p);
  // Double support: centre of both feet; hands ignored; height over the mean foot height.
  EXPECT_TRUE(tl.sample(0.5).com.isApprox(Vector3d(0.0, 0.0, 0.95)));
  // Single support on the left foot.
  EXPECT_TRUE(tl.sample(1.0).com.isApprox(Vector3d(0.0, 0.1, 0.95)));
  EXPECT_TRUE(tl.sample(1.79).com.isApprox(Vector3d(0.0, 0.1, 0.95)));
  // Double support with the right foot on the stair: mean height 0.075.
  EXPECT_TRUE(tl.sample(1.8).com.isApprox(Vector3d(0.15, 0.0, 0.075 + 0.95)));
  // Held before and after the motion; zero orientation and wrench.
  EXPECT_TRUE(tl.sample(-3.0).com.isApprox(tl.sample(0.0).com));
  EXPECT_TRUE(tl.sample(50.0).com.isApprox(tl.sample(2.9).com));
  EXPECT_EQ(tl.sample(1.5).euler.norm(), 0.0);
  EXPECT_EQ(tl.sample(1.5).wrench.norm(), 0.0);
}

TEST(ReferenceRules, VerticalOffsetIsAParameter) {
  const ContactSequence s = stair_step();
  ReferenceRuleParams p;
  p.vertical_offset = 0.8;
  EXPECT_NEAR(ReferenceTimeline(s, p).sample(2.0).com.z(), 0.875, 1e-15);
}

TEST(ReferenceRules, HandrailInwardOffsetInSingleSupportOnly) {
  for (const double yaw : {0.0, 0.7}) {
    const ContactSequence s = stair_step(yaw);
    ReferenceRuleParams p;
    p.horizontal = HorizontalRule::kHandrailInward;
    const ReferenceTimeline tl(s, p);
    ReferenceRuleParams plain;
    const ReferenceTimeline base(s, plain);
    // Left foot supports: inward is the foot's -y axis (toward the right foot), 50 mm.
    const Vector3d inward(std::sin(yaw), -std::cos(yaw), 0.0);
    EXPECT_TRUE(tl.sample(1.4).com.isApprox(base.sample(1.4).com + 0.05 * inward)) << yaw;
    EXPECT_TRUE(tl.sample(0.5).com.isApprox(base.sample(0.5).com)) << yaw;
    EXPECT_TRUE(tl.sample(2.5).com.isApprox(base.sample(2.5).com)) << yaw;
  }
  // Right foot support: inward is +y.
  ContactSequence r;
  r.add_contact_phase(Limb::kRightFoot, 0.0, 2.0, surface(0, -0.1, 0));
  r.add_contact_phase(Limb::kLeftFoot, 0.0, 0.5, surface(0, 0.1, 0));
  r.finalize();
  ReferenceRuleParams p;
  p.horizontal = HorizontalRule::kHandrailInward;
  EXPECT_TRUE(ReferenceTimeline(r, p).sample(1.0).com.isApprox(Vector3d(0, -0.05, 0.95)));
}

TEST(ReferenceRules, LadderRule) {
  // Toes on a rung at x = 0.3 (z = 0.2) and the floor, hands on rungs 1.2 m up.
  ContactSequence s;
  s.add_contact_phase(Limb::kLeftFoot, 0.0, 2.0, surface(0.05, 0.1, 0.0));
  s.add_contact_phase(Limb::kRightFoot, 0.0, 2.0, surface(0.3, -0.1, 0.2));
  s.add_contact_phase(Limb::kLeftHand, 0.0, 1.0, grasp(0.3, 0.2, 1.2));
  s.add_swing_phase(Limb::kLeftHand, 1.0, 1.5);
  s.add_contact_phase(Limb::kLeftHand, 1.5, 2.0, grasp(0.3, 0.2, 1.4));
  s.add_contact_phase(Limb::kRightHand, 0.0, 2.0, grasp(0.3, -0.2, 1.2));
  s.finalize();
  ReferenceRuleParams p;
  p.horizontal = HorizontalRule::kLadder;
  p.ladder_centre = Eigen::Vector2d(0.3, 0.0);
  p.ladder_forward = Eigen::Vector2d(2.0, 0.0);  // normalized by the rule
  p.vertical_offset = 0.85;
  const ReferenceTimeline tl(s, p);
  // 0.4 m behind, 0.1 m forward: x = 0.3 - 0.4 + 0.1.
  EXPECT_TRUE(tl.sample(0.5).com.isApprox(Vector3d(0.0, 0.0, 0.1 + 0.85)));
  EXPECT_TRUE(tl.sample(1.2).com.isApprox(Vector3d(0.0, 0.0, 0.95)));
  p.ladder_offset_on_hand_swing_only = true;
  const ReferenceTimeline only(s, p);
  EXPECT_NEAR(only.sample(0.5).com.x(), -0.1, 1e-15);
  EXPECT_NEAR(only.sample(1.2).com.x(), 0.0, 1e-15);
  EXPECT_NEAR(only.sample(1.7).com.x(), -0.1, 1e-15);
  // A ladder facing +y.
  p.ladder_offset_on_hand_swing_only = false;
  p.ladder_forward = Eigen::Vector2d(0.0, 1.0);
  EXPECT_TRUE(
      ReferenceTimeline(s, p).sample(0.5).com.head<2>().isApprox(Eigen::Vector2d(0.3, -0.3)));
}

TEST(ReferenceRules, NoFootInContactHoldsTheHeight) {
  // Both feet swing while the hands (0.5 m up) hold: the horizontal reference is the hands'
  // centre, the vertical one keeps the feet's height (not 0.5 + offset).
  ContactSequence s;
  for (const Limb f : {Limb::kLeftFoot, Limb::kRightFoot}) {
    const double y = f == Limb::kLeftFoot ? 0.1 : -0.1;
    s.add_contact_phase(f, 0.0, 1.0, surface(0, y, 0));
    s.add_swing_phase(f, 1.0, 1.6);
    s.add_contact_phase(f, 1.6, 2.5, surface(0.25, y, 0));
  }
  s.add_contact_phase(Limb::kLeftHand, 0.0, 2.5, surface(0.3, 0.3, 0.5));
  s.add_contact_phase(Limb::kRightHand, 0.0, 2.5, surface(0.3, -0.3, 0.5));
  s.finalize();
  const ReferenceTimeline tl(s, ReferenceRuleParams{});
  EXPECT_TRUE(tl.sample(1.3).com.isApprox(Vector3d(0.3, 0.0, 0.95)));
  EXPECT_TRUE(tl.sample(2.0).com.isApprox(Vector3d(0.25, 0.0, 0.95)));
}

TEST(ReferenceRules, EulerKeyframesInterpolate) {
  const ContactSequence s = stair_step();
  ReferenceRuleParams p;
  p.euler_keyframes = {{1.0, Vector3d::Zero()}, {3.0, Vector3d(-2.0 * M_PI, 0, 0)}};
  const ReferenceTimeline tl(s, p);
  EXPECT_EQ(tl.sample(0.5).euler.norm(), 0.0);
  EXPECT_NEAR(tl.sample(2.0).euler.x(), -M_PI, 1e-14);
  EXPECT_NEAR(tl.sample(9.0).euler.x(), -2.0 * M_PI, 1e-14);
  p.euler_keyframes = {{1.0, Vector3d::Zero()}, {1.0, Vector3d::Zero()}};
  EXPECT_THROW(ReferenceTimeline(s, p), std::invalid_argument);
  ContactSequence unfinished;
  EXPECT_THROW(ReferenceTimeline(unfinished, ReferenceRuleParams{}), std::invalid_argument);
}

TEST(ReferenceRules, SamplesAllocateNothingAndFillThePlanner) {
  const ContactSequence s = stair_step();
  const ReferenceTimeline tl(s, ReferenceRuleParams{});
  mcpc::CentroidalPlanner planner;
  mcpc::CentroidalPlanState init;
  init.com = tl.sample(0.0).com;
  planner.reset(init, 0.0);
  double sink = 0.0;
  {
    mcpc::test::AllocationScope scope;
    for (int k = 0; k < 5000; ++k)
      sink += tl.sample(-1.0 + 1e-3 * k).com.x();
    fill_references(planner, tl);  // the whole first horizon
    for (int k = 0; k < 1500; ++k) {
      fill_references(planner, tl);
      sink += planner.update().planned.com.y();
    }
    EXPECT_EQ(scope.count(), 0u);
  }
  // After 3 s the plan has settled toward the final double-support reference.
  EXPECT_NEAR(planner.state().com.x(), tl.sample(3.0).com.x(), 0.02);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace

namespace {

// Walking in place while turning: every step turns the stepping foot by `step_yaw` [rad]; the
// feet alternate, two steps per second.
ContactSequence turning(double start_yaw, double step_yaw, int steps) {
  ContactSequence s;
  double yaw[2] = {start_yaw, start_yaw};
  double t = 0.0;
  s.add_contact_phase(Limb::kLeftFoot, 0.0, 0.5, surface(0, 0.1, 0, yaw[0]));
  s.add_contact_phase(Limb::kRightFoot, 0.0, 1.0, surface(0, -0.1, 0, yaw[1]));
  for (int k = 0; k < steps; ++k) {
    const int limb = k % 2;  // left, right, left, ...
    const double start = 0.5 + 0.5 * k;
    t = start + 0.3;
    yaw[limb] = start_yaw + step_yaw * (k + 1);
    s.add_swing_phase(limb, start, t);
    const double end = start + 1.0;  // held until the foot swings again (or the end)
    s.add_contact_phase(limb, t, k + 2 < steps ? end : 0.5 + 0.5 * steps + 0.5,
                        surface(0, limb == 0 ? 0.1 : -0.1, 0, yaw[limb]));
  }
  s.finalize();
  return s;
}

}  // namespace

TEST(ReferenceRules, YawFollowsTheFeetWithoutKeyframes) {
  // 12 steps of 30 deg starting at 170 deg: the heading passes +-180 deg, where a naive mean of
  // angles would jump by 2 pi. The reference is the feet's circular mean, unwrapped.
  const double start = 170.0 * M_PI / 180.0, step = 30.0 * M_PI / 180.0;
  const ContactSequence s = turning(start, step, 12);
  ReferenceRuleParams p;
  const ReferenceTimeline tl(s, p);
  EXPECT_NEAR(tl.sample(0.2).euler.z(), start, 1e-12);  // both feet at the start heading
  double previous = tl.sample(0.0).euler.z();
  for (double t = 0.0; t < 7.5; t += 0.01) {
    const double yaw = tl.sample(t).euler.z();
    // Single steps of the feet move the mean by at most one step (30 deg), never by 2 pi.
    EXPECT_LE(std::abs(yaw - previous), step + 1e-9) << t;
    previous = yaw;
    EXPECT_EQ(tl.sample(t).euler.x(), 0.0);
    EXPECT_EQ(tl.sample(t).euler.y(), 0.0);
  }
  // At the end the feet face start + 11 and start + 12 steps: their mean is 170 + 345 deg,
  // unwrapped (not -15 deg).
  EXPECT_NEAR(tl.sample(100.0).euler.z(), start + 11.5 * step, 1e-9);
  // The paper's literal rule: zero yaw.
  p.yaw_from_feet = false;
  const ReferenceTimeline zero(s, p);
  EXPECT_EQ(zero.sample(3.0).euler.z(), 0.0);
  // Keyframes win over the feet.
  p.yaw_from_feet = true;
  p.euler_keyframes = {{0.0, Vector3d(0, 0, 0.3)}};
  const ReferenceTimeline keyed(s, p);
  EXPECT_EQ(keyed.sample(3.0).euler.z(), 0.3);
}
