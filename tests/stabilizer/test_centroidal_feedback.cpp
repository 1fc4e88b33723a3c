// Centroidal feedback, eq. (11)-(12), against hand-computed cases.
#include <gtest/gtest.h>

#include "common/vectors.hpp"

#include <stdexcept>
#include <string>

#include "common/alloc_counter.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/stabilizer/centroidal_feedback.hpp"

using mcpc::CentroidalFeedback;
using mcpc::CentroidalFeedbackParams;
using mcpc::CentroidalState;
using mcpc::Matrix3d;
using mcpc::Vector3d;
using mcpc::Vector6d;
namespace so3 = mcpc::so3;

using mcpc::test::v6;

TEST(CentroidalFeedback, DefaultsAreTableIII) {
  const CentroidalFeedbackParams p;
  EXPECT_EQ(p.kp, v6(2000, 2000, 2000, 0, 0, 0));
  EXPECT_EQ(p.kd, v6(666, 666, 666, 0, 0, 0));
  EXPECT_EQ(p.angular_damping, mcpc::AngularDamping::kEulerRates);
  const CentroidalFeedbackParams l = CentroidalFeedbackParams::ladder();
  EXPECT_EQ(l.kp, v6(3000, 3000, 3000, 1000, 1000, 1000));
  EXPECT_EQ(l.kd, v6(1000, 1000, 1000, 333, 333, 333));
}

// Linear part with the Table III gains: 2000 (c^d - c^a) + 666 (c-dot^d - c-dot^a).
TEST(CentroidalFeedback, LinearPartHandComputed) {
  CentroidalState d, a;
  d.com = Vector3d(0.51, -0.02, 0.83);
  a.com = Vector3d(0.50, 0.00, 0.80);
  d.com_velocity = Vector3d(0.1, 0.0, -0.2);
  a.com_velocity = Vector3d(0.0, 0.0, 0.0);
  a.rotation = so3::exp(Vector3d(0.0, 0.0, 0.3));  // ignored: angular gains are zero
  a.euler_rate = Vector3d(1.0, 2.0, 3.0);
  CentroidalFeedback fb;
  const Vector6d wp = v6(1.0, 2.0, 1030.0, 0.5, -0.5, 0.0);
  const auto r = fb.update({d, a, wp});
  ASSERT_EQ(r.status, mcpc::FeedbackStatus::kOk);
  // 2000 * (0.01, -0.02, 0.03) + 666 * (0.1, 0, -0.2) = (86.6, -40, -73.2)
  const Vector6d expected_dw = v6(86.6, -40.0, -73.2, 0.0, 0.0, 0.0);
  EXPECT_LT((r.delta_wrench - expected_dw).norm(), 1e-9);
  EXPECT_LT((r.desired_resultant_wrench - (wp + expected_dw)).norm(), 1e-9);  // eq. (12)
}

// Angular part about one axis: R^d = I, R^a = Rz(0.1) => log(R^d R^a^T) = (0, 0, -0.1).
TEST(CentroidalFeedback, SingleAxisRotationError) {
  CentroidalState d, a;
  a.rotation = so3::from_euler_zyx(Vector3d(0.0, 0.0, 0.1));
  CentroidalFeedback fb(CentroidalFeedbackParams::ladder());
  const auto r = fb.update({d, a, Vector6d::Zero()});
  EXPECT_LT((r.orientation_error - Vector3d(0.0, 0.0, -0.1)).norm(), 1e-14);
  EXPECT_NEAR(r.delta_wrench[5], -100.0, 1e-11);  // 1000 * (-0.1): turns the body back
  EXPECT_NEAR(r.delta_wrench.head<5>().norm(), 0.0, 1e-11);
}

// General rotation error: construct R^a = exp(-e) R^d, so that log(R^d R^a^T) = e exactly, with
// Euler-rate errors; ladder gains: 1000 e + 333 (alpha-dot^d - alpha-dot^a).
TEST(CentroidalFeedback, GeneralRotationErrorAndEulerRateDamping) {
  const Vector3d e(0.02, -0.03, 0.05);
  CentroidalState d, a;
  d.rotation = so3::from_euler_zyx(Vector3d(0.1, -0.05, 0.3));
  a.rotation = so3::exp(-e) * d.rotation;
  d.euler_rate = Vector3d(0.1, 0.2, -0.1);
  a.euler_rate = Vector3d(0.0, 0.1, 0.0);
  d.angular_velocity = Vector3d(9.0, 9.0, 9.0);  // not used in the default mode
  CentroidalFeedback fb(CentroidalFeedbackParams::ladder());
  const auto r = fb.update({d, a, Vector6d::Zero()});
  // (20 + 33.3, -30 + 33.3, 50 - 33.3)
  EXPECT_LT((r.delta_wrench.tail<3>() - Vector3d(53.3, 3.3, 16.7)).norm(), 1e-9);
  EXPECT_LT((r.orientation_error - e).norm(), 1e-14);
}

TEST(CentroidalFeedback, AngularVelocityDampingAlternative) {
  CentroidalFeedbackParams p = CentroidalFeedbackParams::ladder();
  p.angular_damping = mcpc::AngularDamping::kAngularVelocity;
  CentroidalState d, a;
  d.angular_velocity = Vector3d(0.3, 0.0, -0.6);
  a.angular_velocity = Vector3d(0.0, 0.3, 0.0);
  d.euler_rate = Vector3d(9.0, 9.0, 9.0);  // not used in this mode
  const auto r = CentroidalFeedback(p).update({d, a, Vector6d::Zero()});
  EXPECT_LT((r.delta_wrench.tail<3>() - Vector3d(99.9, -99.9, -199.8)).norm(), 1e-9);
}

// At zero attitude E(alpha) = I, so both D terms agree when the states come from the factories.
TEST(CentroidalFeedback, DampingModesAgreeAtZeroAttitude) {
  const CentroidalState d = CentroidalState::from_euler(Vector3d::Zero(), Vector3d::Zero(),
                                                        Vector3d::Zero(), Vector3d(0.1, -0.2, 0.3));
  const CentroidalState a = CentroidalState::from_euler(Vector3d::Zero(), Vector3d::Zero(),
                                                        Vector3d::Zero(), Vector3d(0.0, 0.1, 0.0));
  CentroidalFeedbackParams p = CentroidalFeedbackParams::ladder();
  const auto r1 = CentroidalFeedback(p).update({d, a, Vector6d::Zero()});
  p.angular_damping = mcpc::AngularDamping::kAngularVelocity;
  const auto r2 = CentroidalFeedback(p).update({d, a, Vector6d::Zero()});
  EXPECT_LT((r1.delta_wrench - r2.delta_wrench).norm(), 1e-12);
}

TEST(CentroidalFeedback, NonFiniteInputGivesZeroCorrection) {
  CentroidalState d, a;
  a.com.x() = std::numeric_limits<double>::quiet_NaN();
  const Vector6d wp = v6(1, 2, 3, 4, 5, 6);
  const auto r = CentroidalFeedback().update({d, a, wp});
  EXPECT_EQ(r.status, mcpc::FeedbackStatus::kNonFiniteInput);
  EXPECT_EQ(r.delta_wrench, Vector6d::Zero());
  EXPECT_EQ(r.desired_resultant_wrench, wp);
}

// The output of a cycle is its own: after a cycle with a large correction, a non-finite input
// gives dw = 0 and a zero orientation error, not the previous cycle's values, and output() is
// what update() returned.
TEST(CentroidalFeedback, NothingCarriesOverFromTheLastCycle) {
  CentroidalFeedback fb(CentroidalFeedbackParams::ladder());
  CentroidalState d, a;
  a.com = Vector3d(0.1, 0.0, 0.0);
  a.rotation = so3::exp(Vector3d(0.0, 0.2, 0.0));
  const auto& first = fb.update({d, a, Vector6d::Zero()});
  ASSERT_EQ(first.status, mcpc::FeedbackStatus::kOk);
  ASSERT_GT(first.delta_wrench.norm(), 100.0);  // 3000 N/m x 0.1 m, 1000 N m/rad x 0.2 rad
  ASSERT_GT(first.orientation_error.norm(), 0.1);
  a.com_velocity.y() = std::numeric_limits<double>::infinity();
  const Vector6d wp = v6(1, 2, 3, 4, 5, 6);
  const auto& second = fb.update({d, a, wp});
  EXPECT_EQ(&second, &fb.output());
  EXPECT_EQ(second.status, mcpc::FeedbackStatus::kNonFiniteInput);
  EXPECT_EQ(second.delta_wrench, Vector6d::Zero());
  EXPECT_EQ(second.orientation_error, Vector3d::Zero());
  EXPECT_EQ(second.desired_resultant_wrench, wp);
}

TEST(CentroidalFeedback, InvalidParamsThrowNamingTheField) {
  CentroidalFeedbackParams p;
  p.kd[4] = -1.0;
  try {
    CentroidalFeedback fb(p);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("kd[4]"), std::string::npos) << e.what();
  }
  p = CentroidalFeedbackParams{};
  p.kp[0] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(CentroidalFeedback{p}, std::invalid_argument);
}

TEST(CentroidalFeedback, UpdateDoesNotAllocate) {
  CentroidalFeedback fb(CentroidalFeedbackParams::ladder());
  CentroidalState d, a;
  a.rotation = so3::exp(Vector3d(0.1, 0.2, 0.3));
  Vector6d acc = Vector6d::Zero();
  mcpc::test::AllocationScope scope;
  for (int i = 0; i < 100; ++i)
    acc += fb.update({d, a, acc}).delta_wrench;
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_TRUE(acc.allFinite());
}

// Euler-rate <-> angular-velocity maps are inverse and E(alpha) matches a finite difference of
// R(alpha(t)): omega^ = R-dot R^T.
TEST(CentroidalState, EulerRateMapMatchesFiniteDifference) {
  const Vector3d alpha(0.3, -0.4, 1.1), rate(0.5, -0.2, 0.7);
  const double h = 1e-6;
  const Matrix3d rp = so3::from_euler_zyx(alpha + h * rate);
  const Matrix3d rm = so3::from_euler_zyx(alpha - h * rate);
  const Matrix3d r = so3::from_euler_zyx(alpha);
  const Vector3d omega_fd = so3::vee((rp - rm) / (2.0 * h) * r.transpose());
  const Vector3d omega = mcpc::euler_zyx_rates_to_angular_velocity(alpha, rate);
  EXPECT_LT((omega - omega_fd).norm(), 1e-8);
  EXPECT_LT((mcpc::angular_velocity_to_euler_zyx_rates(alpha, omega) - rate).norm(), 1e-14);
  const CentroidalState s =
      CentroidalState::from_rotation(Vector3d::Zero(), Vector3d::Zero(), r, omega);
  EXPECT_LT((s.euler - alpha).norm(), 1e-14);
  EXPECT_LT((s.euler_rate - rate).norm(), 1e-13);
}
