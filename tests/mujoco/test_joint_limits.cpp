// JointLimitMonitor on two pendulums whose numbers follow from their mechanics: one servo too
// weak for its load (it saturates and the joint falls onto its range), one strong enough.
#include "mcpc/mujoco/joint_limits.hpp"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "mjcf_text.hpp"

namespace {

using mcpc::sim::JointLimitHits;
using mcpc::sim::JointLimitMonitor;
using mcpc::testing::LoadedMjcf;

constexpr double kDt = 0.001;
constexpr double kMass = 1.0, kArm = 0.5, kRadius = 0.05, kGravity = 9.81;
constexpr double kWeakLimit = 1.0;  // [N m], below the load m g l = 4.905 N m
constexpr double kRange = 0.5;      // [rad]

// Horizontal pendulums (hinge about y, the mass on +x): gravity turns them toward +q.
const char* const kXml = R"(<mujoco>
  <compiler angle="radian"/>
  <option timestep="0.001" gravity="0 0 -9.81"/>
  <worldbody>
    <body name="weak" pos="0 0 1">
      <joint name="weak" type="hinge" axis="0 1 0" limited="true" range="-0.5 0.5"/>
      <geom type="sphere" size="0.05" pos="0.5 0 0" mass="1" contype="0" conaffinity="0"/>
    </body>
    <body name="strong" pos="0 2 1">
      <joint name="strong" type="hinge" axis="0 1 0" limited="true" range="-1 1" damping="30"/>
      <geom type="sphere" size="0.05" pos="0.5 0 0" mass="1" contype="0" conaffinity="0"/>
    </body>
    <body name="free" pos="0 4 1">
      <joint name="unlimited" type="hinge" axis="0 0 1"/>
      <geom type="sphere" size="0.05" pos="0.5 0 0" mass="1" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <actuator>
    <position name="weak" joint="weak" kp="100" forcelimited="true" forcerange="-1 1"/>
    <position name="strong" joint="strong" kp="1000" forcelimited="true" forcerange="-100 100"/>
  </actuator>
</mujoco>)";

TEST(JointLimitMonitor, AWeakServoSaturatesAndItsJointFallsOntoTheRange) {
  LoadedMjcf l(kXml);
  ASSERT_NE(l.m, nullptr);
  JointLimitMonitor monitor(l.m, {"weak", "strong", "unlimited"});
  const int steps = 1000;
  for (int k = 1; k <= steps; ++k) {
    mj_step(l.m, l.d);
    monitor.sample(l.d, k * kDt, kDt);
  }
  const std::vector<JointLimitHits> hits = monitor.hits();
  ASSERT_EQ(hits.size(), 1u);  // the strong servo (4.9 of 100 N m, 5 mrad) meets no limit
  const JointLimitHits& h = hits[0];
  EXPECT_EQ(h.joint, "weak");
  EXPECT_DOUBLE_EQ(h.peak_torque_ratio, 1.0);
  // The servo saturates once 100 q passes 1 N m (q = 10 mrad) and stays saturated: falling, and
  // then held by the range at 0.5 rad where it would need 50 N m. One unbroken stretch to the end.
  // Before that, I q'' = m g l - 100 q from rest: q = (m g l / 100)(1 - cos w t), w^2 = 100 / I;
  // the force reaches 1 N m at w t = acos(1 - 100 / (m g l) x 0.01) (1 ms steps: within 2 ms).
  const double inertia = kMass * kArm * kArm + 0.4 * kMass * kRadius * kRadius;
  const double load = kMass * kGravity * kArm;
  const double saturates = std::acos(1.0 - kWeakLimit / load) / std::sqrt(100.0 / inertia);
  ASSERT_GT(h.torque.cycles, 0);
  EXPECT_NEAR(h.torque.first_time, saturates, 2 * kDt);
  EXPECT_NEAR(h.torque.longest, h.torque.cycles * kDt, 1e-9);
  EXPECT_NEAR(h.torque.first_time + (h.torque.cycles - 1) * kDt, steps * kDt, 1e-9);
  // The range (within kRangeMargin of 0.5 rad) is reached no sooner than under the whole load,
  // and no later than under its least value on the way (m g l cos 0.5) less the saturated servo
  // from the saturation on.
  const double angle = kRange - JointLimitMonitor::kRangeMargin;
  const double earliest = std::sqrt(2.0 * angle * inertia / load);
  const double latest = h.torque.first_time +
                        std::sqrt(2.0 * angle * inertia / (load * std::cos(kRange) - kWeakLimit));
  ASSERT_GT(h.range.cycles, 0);
  EXPECT_GE(h.range.first_time, earliest);
  EXPECT_LE(h.range.first_time, latest);
  EXPECT_NEAR(h.range.first_time + (h.range.cycles - 1) * kDt, steps * kDt, 1e-9);
  EXPECT_NEAR(h.range.longest, h.range.cycles * kDt, 1e-9);
  EXPECT_GE(l.d->qpos[l.m->jnt_qposadr[0]], angle);
  EXPECT_EQ(h.range_bound, 1);  // gravity turns it toward +q: the upper bound
  EXPECT_TRUE(monitor.hits(0).empty());
}

TEST(JointLimitMonitor, StretchesEndWhenTheJointLeavesTheLimit) {
  LoadedMjcf l(kXml);
  ASSERT_NE(l.m, nullptr);
  JointLimitMonitor monitor(l.m, {"strong"});
  const int a = mj_name2id(l.m, mjOBJ_ACTUATOR, "strong");
  // The strong servo (1000 N m/rad, 100 N m, damped near critically) commanded 0.2 rad past its
  // range for 0.4 s, then back to 0 for 0.6 s: it pushes at its bound all the way to the range
  // and while held there (1000 x 0.2 rad), and pulls at its bound on the way back until
  // q < 0.1 rad. Then a 0.05 s burst toward the range again: a second, shorter saturation that
  // does not reach the range (0.47 rad at most at 100 N m without the damping).
  double q_settled = 1.0;
  for (int k = 1; k <= 1100; ++k) {
    l.d->ctrl[a] = k <= 400 || (k > 1000 && k <= 1050) ? 1.2 : 0.0;
    mj_step(l.m, l.d);
    monitor.sample(l.d, k * kDt, kDt);
    if (k == 1000) q_settled = l.d->qpos[l.m->jnt_qposadr[1]];
  }
  EXPECT_LT(std::abs(q_settled), 0.05);
  const JointLimitHits h = monitor.hits().at(0);
  EXPECT_NEAR(h.torque.first_time, kDt, 1e-12);  // 1000 x 1.2 rad at once
  EXPECT_GT(h.torque.longest, 0.4);              // the push and the start of the pull
  EXPECT_LT(h.torque.longest, 1.0 - 0.1);        // not until the settled end of the return
  EXPECT_GT(h.torque.cycles * kDt, h.torque.longest + 0.04);  // the burst, a stretch of its own
  ASSERT_GT(h.range.cycles, 0);
  EXPECT_GT(h.range.first_time, 0.0);
  EXPECT_LT(h.range.longest, 0.4);  // reached after the start, left after the command's return
  EXPECT_LT(h.range.first_time + h.range.longest, 0.45);
  EXPECT_NEAR(h.range.longest, h.range.cycles * kDt, 1e-9);  // one stay: the burst is short
}

TEST(JointLimitMonitor, AJointHeldJustInsideItsRangeIsOnIt) {
  LoadedMjcf l(kXml);
  ASSERT_NE(l.m, nullptr);
  JointLimitMonitor monitor(l.m, {"strong"});
  // Commanded 2 mrad past the lower bound -1 rad; gravity there (m g l cos 1 = 2.65 N m over
  // 1000 N m/rad) holds it 2.65 mrad short of the command: 0.65 mrad inside the range, never
  // touching the bound.
  l.d->ctrl[mj_name2id(l.m, mjOBJ_ACTUATOR, "strong")] = -1.002;
  const int steps = 1000;
  double q_min = 0.0;
  for (int k = 1; k <= steps; ++k) {
    mj_step(l.m, l.d);
    monitor.sample(l.d, k * kDt, kDt);
    q_min = std::min(q_min, l.d->qpos[l.m->jnt_qposadr[1]]);
  }
  const double q = l.d->qpos[l.m->jnt_qposadr[1]];
  EXPECT_NEAR(q, -1.002 + kMass * kGravity * kArm * std::cos(1.0) / 1000.0, 1e-4);
  EXPECT_GT(q_min, -1.0);
  EXPECT_EQ(monitor.hits().at(0).range_bound, -1);
  const JointLimitHits h = monitor.hits().at(0);
  EXPECT_GT(h.range.cycles, 0);
  EXPECT_NEAR(h.range.first_time + (h.range.cycles - 1) * kDt, steps * kDt, 1e-9);
  // Saturated on the way there only (1000 N m/rad x 1 rad at first), one stretch.
  EXPECT_NEAR(h.torque.first_time, kDt, 1e-12);
  EXPECT_NEAR(h.torque.longest, h.torque.cycles * kDt, 1e-9);
  EXPECT_LT(h.torque.cycles, steps / 2);
}

TEST(JointLimitMonitor, UnknownJointsAreErrors) {
  LoadedMjcf l(kXml);
  ASSERT_NE(l.m, nullptr);
  EXPECT_THROW(JointLimitMonitor(l.m, {"weak", "knee"}), std::invalid_argument);
  EXPECT_THROW(JointLimitMonitor(nullptr, {}), std::invalid_argument);
}

}  // namespace
