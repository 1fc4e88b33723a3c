#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/alloc_counter.hpp"
#include "common/keep_max.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/motion/swing_trajectory.hpp"

namespace {

using mcpc::Matrix3d;
using mcpc::Vector3d;
using mcpc::motion::SwingParams;
using mcpc::motion::SwingSample;
using mcpc::motion::SwingTrajectory;
using mcpc::robot::Pose;
namespace so3 = mcpc::so3;

// A stair step: flat start, target 0.3 m ahead, 0.15 m up, tilted 10 deg and yawed 20 deg.
SwingTrajectory stair_swing(SwingParams params = {}) {
  Pose a, b;
  a.position = Vector3d(0.0, -0.1, 0.0);
  a.rotation = so3::from_euler_zyx(Vector3d(0.0, 0.0, 0.1));
  b.position = Vector3d(0.3, -0.12, 0.15);
  b.rotation = so3::from_euler_zyx(Vector3d(0.05, -0.17, 0.35));
  return SwingTrajectory(a, b, 1.0, 1.8, params);
}

TEST(SwingTrajectory, EndpointsAreExact) {
  const SwingTrajectory s = stair_swing();
  const SwingSample a = s.evaluate(1.0), b = s.evaluate(1.8);
  EXPECT_EQ((a.pose.position - s.start().position).norm(), 0.0);
  EXPECT_LT((b.pose.position - s.target().position).norm(), 1e-15);
  EXPECT_LT((a.pose.rotation - s.start().rotation).norm(), 1e-15);
  EXPECT_LT((b.pose.rotation - s.target().rotation).norm(), 1e-14);
  // Clamped outside the swing, with zero velocity: continuous with the held contacts.
  EXPECT_LT((s.evaluate(0.5).pose.position - s.start().position).norm(), 1e-15);
  EXPECT_LT((s.evaluate(3.0).pose.position - s.target().position).norm(), 1e-15);
  EXPECT_EQ(a.linear_velocity.norm(), 0.0);
  EXPECT_EQ(b.linear_velocity.norm(), 0.0);
  EXPECT_EQ(b.angular_velocity.norm(), 0.0);
}

TEST(SwingTrajectory, VelocityMatchesFiniteDifferencesAndIsContinuous) {
  const SwingTrajectory s = stair_swing();
  const double h = 1e-6;
  double max_jump = 0.0;
  Vector3d prev = s.evaluate(0.99).linear_velocity;
  for (int k = 0; k <= 1000; ++k) {
    const double t = 0.99 + 0.82 * k / 1000.0;
    const SwingSample x = s.evaluate(t);
    // Central differences: truncation h^2/6 |p'''| (~1e-10 here), rounding 1e-16/h.
    const Vector3d fd = (s.pose_at(t + h).position - s.pose_at(t - h).position) / (2 * h);
    EXPECT_LT((x.linear_velocity - fd).norm(), 1e-7) << "t = " << t;
    const Vector3d fw =
        so3::log(s.pose_at(t + h).rotation * s.pose_at(t - h).rotation.transpose()) / (2 * h);
    EXPECT_LT((x.angular_velocity - fw).norm(), 1e-7) << "t = " << t;
    const Vector3d fa =
        (s.evaluate(t + h).linear_velocity - s.evaluate(t - h).linear_velocity) / (2 * h);
    if (t > 1.0 + h && t < 1.8 - h) {  // inside: the clamp would bias the differences
      EXPECT_LT((x.linear_acceleration - fa).norm(), 1e-5) << "t = " << t;
    }
    mcpc::test::keep_max(max_jump, (x.linear_velocity - prev).norm());
    prev = x.linear_velocity;
  }
  // Continuity: consecutive samples 0.82 ms apart differ by at most |a|max dt (|a| < 15 m/s^2).
  EXPECT_LT(max_jump, 15.0 * 0.82e-3);
}

TEST(SwingTrajectory, LeavesAndApproachesAlongTheNormals) {
  const SwingTrajectory s = stair_swing();
  const Vector3d n0 = s.start().rotation.col(2), n1 = s.target().rotation.col(2);
  for (const double tau : {1e-3, 1e-2}) {
    const Vector3d d0 = (s.pose_at(1.0 + 0.8 * tau).position - s.start().position).normalized();
    const Vector3d d1 = (s.pose_at(1.8 - 0.8 * tau).position - s.target().position).normalized();
    // The direction error shrinks like s(tau) ~ 10 tau^3 (the Bezier's second-order term).
    EXPECT_GT(d0.dot(n0), 1.0 - 1e-6) << tau;
    EXPECT_GT(d1.dot(n1), 1.0 - 1e-6) << tau;
  }
}

TEST(SwingTrajectory, ApexHeightAndGeodesicOrientation) {
  Pose a, b;
  a.position = Vector3d(0, 0, 0.2);
  b.position = Vector3d(0.3, 0, 0.2);
  b.rotation = so3::exp(Vector3d(0, 0, 0.6));
  SwingParams p;
  p.height = 0.07;
  const SwingTrajectory s(a, b, 0.0, 1.0, p);
  const Pose mid = s.pose_at(0.5);
  EXPECT_NEAR(mid.position.z(), 0.27, 1e-15);
  // The highest point over the swing is the middle one (symmetric curve).
  for (int k = 0; k <= 100; ++k)
    EXPECT_LE(s.pose_at(k / 100.0).position.z(), 0.27 + 1e-15);
  EXPECT_NEAR(so3::log(mid.rotation).z(), 0.3, 1e-14);
  // mid_offset moves the middle by 3/4 of it.
  p.mid_offset = Vector3d(-0.1, 0, 0);
  const SwingTrajectory o(a, b, 0.0, 1.0, p);
  EXPECT_NEAR(o.pose_at(0.5).position.x(), 0.15 - 0.075, 1e-15);
}

TEST(SwingTrajectory, RejectsInvalidInput) {
  Pose a, b;
  EXPECT_THROW(SwingTrajectory(a, b, 1.0, 1.0), std::invalid_argument);
  SwingParams p;
  p.height = -0.1;
  EXPECT_THROW(SwingTrajectory(a, b, 0.0, 1.0, p), std::invalid_argument);
}

TEST(SwingTrajectory, EvaluateAllocatesNothing) {
  const SwingTrajectory s = stair_swing();
  double sink = 0.0;
  mcpc::test::AllocationScope scope;
  for (int k = 0; k < 1000; ++k)
    sink += s.evaluate(1.0 + 0.8e-3 * k).pose.position.z();
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_GT(sink, 0.0);
}

}  // namespace
