// KinematicStateEstimator: r^a from encoders, the IMU and one anchored contact frame.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "common/alloc_counter.hpp"
#include "common/keep_max.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/robot/kinematics.hpp"
#include "mcpc/robot/state_estimator.hpp"
#include "robot/humanoid.hpp"

using mcpc::Vector3d;
using mcpc::robot::Configuration;
using mcpc::robot::EstimatorStatus;
using mcpc::robot::Kinematics;
using mcpc::robot::KinematicStateEstimator;
using mcpc::robot::StateEstimatorParams;

namespace {
struct Measured {
  Eigen::Quaterniond imu;
  Vector3d anchor;
  Vector3d com;
};
Measured measure(Kinematics& kin, const Configuration& q, int imu, int anchor) {
  kin.update(q);
  return {Eigen::Quaterniond(kin.frame_pose(imu).rotation), kin.frame_pose(anchor).position,
          kin.com()};
}
}  // namespace

// At random configurations (any base pose, joints within limits), the base pose and the CoM are
// recovered from what the robot measures, to rounding (a few FK chains: 1e-12 m / rad).
TEST(StateEstimator, RecoversBasePoseAndCoM) {
  const auto& model = mcpc::test::humanoid();
  Kinematics kin(model);
  KinematicStateEstimator est(model);
  const int imu = model.find_frame("imu"), sole = model.find_frame("l_sole");
  ASSERT_GE(sole, 0);
  std::mt19937 rng(5);
  for (int i = 0; i < 200; ++i) {
    const Configuration q = mcpc::test::random_configuration(model, rng);
    const Measured m = measure(kin, q, imu, sole);
    est.reset();
    const auto& s = est.update({q.joints, m.imu, Vector3d(0.1, -0.2, 0.3), sole, m.anchor}).state;
    ASSERT_TRUE(est.ok());
    EXPECT_LT((s.com - m.com).norm(), 1e-12);
    EXPECT_LT((s.rotation - q.base_rotation).norm(), 1e-12);
    EXPECT_LT((est.configuration().base_position - q.base_position).norm(), 1e-12);
    EXPECT_LT((s.angular_velocity - m.imu.toRotationMatrix() * Vector3d(0.1, -0.2, 0.3)).norm(),
              1e-12);
    EXPECT_EQ(s.com_velocity, Vector3d::Zero());  // no history after reset()
  }
}

// The CoM velocity is the backward difference (unfiltered: exact for a translating robot) and
// the low-pass converges to it with the discrete time constant.
TEST(StateEstimator, CoMVelocityByDifferenceAndLowPass) {
  const auto& model = mcpc::test::humanoid();
  Kinematics kin(model);
  StateEstimatorParams raw_params;
  raw_params.velocity_cutoff = 0.0;
  KinematicStateEstimator raw(model, raw_params), filtered(model);
  const int imu = model.find_frame("imu"), sole = model.find_frame("r_sole");
  std::mt19937 rng(9);
  Configuration q = mcpc::test::random_configuration(model, rng, 0.1);
  const Vector3d v(0.3, -0.1, 0.05);  // the whole robot translates (the anchor moves with it)
  const double dt = raw_params.dt;
  Vector3d last_filtered = Vector3d::Zero();
  for (int k = 0; k < 200; ++k) {
    const Measured m = measure(kin, q, imu, sole);
    raw.update({q.joints, m.imu, Vector3d::Zero(), sole, m.anchor});
    last_filtered =
        filtered.update({q.joints, m.imu, Vector3d::Zero(), sole, m.anchor}).state.com_velocity;
    if (k > 0) {
      EXPECT_LT((raw.state().com_velocity - v).norm(), 1e-9) << k;
    }
    q.base_position += v * dt;
  }
  // 30 Hz first-order filter: after 199 steps of 2 ms the remaining error is
  // exp(-2 pi 30 0.398) ~ 1e-32 of v.
  EXPECT_LT((last_filtered - v).norm(), 1e-9);
}

// The low-pass starts from rest: after reset() the first update has no difference to take and
// reports 0, and for a robot translating at v the k-th update after it reports exactly the step
// response of the discretized filter, (1 - a^k) v with a = exp(-2 pi f_c dt) (f_c = 30 Hz,
// dt = 2 ms: a = 0.686). The backward difference itself is v to rounding (1e-13 m/s).
TEST(StateEstimator, FilteredVelocityFollowsTheDiscreteStepResponse) {
  const auto& model = mcpc::test::humanoid();
  Kinematics kin(model);
  const StateEstimatorParams p;
  KinematicStateEstimator est(model, p);
  const int imu = model.find_frame("imu"), sole = model.find_frame("l_sole");
  std::mt19937 rng(21);
  Configuration q = mcpc::test::random_configuration(model, rng, 0.1);
  const Vector3d v(-0.2, 0.15, 0.05);
  const double a = std::exp(-2.0 * M_PI * p.velocity_cutoff * p.dt);
  for (int k = 0; k < 20; ++k) {
    const Measured m = measure(kin, q, imu, sole);
    const Vector3d vel =
        est.update({q.joints, m.imu, Vector3d::Zero(), sole, m.anchor}).state.com_velocity;
    EXPECT_LT((vel - (1.0 - std::pow(a, k)) * v).norm(), 1e-9) << k;
    q.base_position += v * p.dt;
  }
}

// The IMU sits on the chest, three waist joints above the base: the estimate is the base's
// angular velocity, not the chest's. The base turns at a constant rate while the waist joints
// move at 0.4-0.8 rad/s; the gyro reads the chest's exact rate. Unfiltered, the backward
// difference of the waist rotation is the rate half a period ago: 6.5e-4 rad/s off here (the
// relative rate turns with the joints), bound 2e-3; the 30 Hz low-pass lags it by 5 ms more
// (3.3e-3, bound 1e-2). The gyro alone is off by the waist's 0.5-1 rad/s (on the ladder the
// orientation feedback pushed a base pitching forward on while the chest pitched back: the
// humanoid fell at 4.8 s).
TEST(StateEstimator, AngularVelocityIsTheBasesNotTheImuLinks) {
  const auto& model = mcpc::test::humanoid();
  Kinematics kin(model);
  StateEstimatorParams raw_params;
  raw_params.velocity_cutoff = 0.0;
  KinematicStateEstimator raw(model, raw_params), filtered(model);
  const int imu = model.find_frame("imu"), sole = model.find_frame("r_sole");
  const int waist[3] = {model.joint_index("waist_y"), model.joint_index("waist_p"),
                        model.joint_index("waist_r")};
  const double rates[3] = {0.4, -0.8, 0.6};
  const Vector3d w_base(0.2, -0.3, 0.1);
  const double dt = raw_params.dt;
  std::mt19937 rng(11);
  const Configuration q0 = mcpc::test::random_configuration(model, rng, 0.6);
  auto at = [&](double t) {
    Configuration q = q0;
    q.base_rotation = mcpc::so3::exp(w_base * t) * q0.base_rotation;
    for (int k = 0; k < 3; ++k)
      q.joints(waist[k]) += rates[k] * t;
    return q;
  };
  double worst_gyro_only = 0.0;
  Vector3d last_filtered = Vector3d::Zero();
  for (int k = 0; k < 100; ++k) {
    const double t = k * dt, h = 1e-6;
    const Configuration q = at(t);
    kin.update(at(t + h));
    const Eigen::Matrix3d r_plus = kin.frame_pose(imu).rotation;
    kin.update(at(t - h));
    const Eigen::Matrix3d r_minus = kin.frame_pose(imu).rotation;
    const Measured m = measure(kin, q, imu, sole);
    const Eigen::Matrix3d r_imu = m.imu.toRotationMatrix();
    const Vector3d gyro =
        r_imu.transpose() * mcpc::so3::log(r_plus * r_minus.transpose()) / (2 * h);
    const auto& s = raw.update({q.joints, m.imu, gyro, sole, m.anchor}).state;
    last_filtered = filtered.update({q.joints, m.imu, gyro, sole, m.anchor}).state.angular_velocity;
    ASSERT_TRUE(raw.ok());
    if (k == 0) continue;  // no history yet: the waist is taken as still
    EXPECT_LT((s.angular_velocity - w_base).norm(), 2e-3) << k;
    mcpc::test::keep_max(worst_gyro_only, (r_imu * gyro - w_base).norm());
  }
  EXPECT_GT(worst_gyro_only, 0.5);  // what the gyro alone would have reported
  EXPECT_LT((last_filtered - w_base).norm(), 1e-2);
}

TEST(StateEstimator, RejectsBadInputAndConfiguration) {
  const auto& model = mcpc::test::humanoid();
  StateEstimatorParams p;
  p.imu_frame = "nope";
  EXPECT_THROW(KinematicStateEstimator(model, p), std::invalid_argument);
  p = {};
  p.dt = 0.0;
  EXPECT_THROW(KinematicStateEstimator(model, p), std::invalid_argument);
  KinematicStateEstimator est(model);
  Eigen::VectorXd joints = model.neutral_joints();
  const Eigen::Quaterniond id = Eigen::Quaterniond::Identity();
  const int sole = model.find_frame("l_sole");
  est.update({joints, id, Vector3d::Zero(), sole, Vector3d::Zero()});
  ASSERT_TRUE(est.ok());
  const Vector3d com = est.state().com;
  joints(3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(est.update({joints, id, Vector3d::Zero(), sole, Vector3d::Zero()}).state.com, com);
  EXPECT_FALSE(est.ok());
  EXPECT_EQ(est.output().status, EstimatorStatus::kInvalidInput);
  joints = model.neutral_joints();
  est.update({joints, id, Vector3d::Zero(), -1, Vector3d::Zero()});
  EXPECT_FALSE(est.ok());
  EXPECT_EQ(est.output().status, EstimatorStatus::kInvalidInput);
  EXPECT_EQ(est.update({joints, id, Vector3d::Zero(), sole, Vector3d::Zero()}).status,
            EstimatorStatus::kOk);
  EXPECT_TRUE(est.ok());
}

// Issue 30, item 6: a quaternion whose norm overflows (finite coefficients of 1e200: the norm is
// +inf, and normalizing it gave zero, i.e. an identity attitude, ok) or is far from 1 is
// rejected; so is an update whose result is not finite (anchors of +-1e306: the CoM difference
// over 2 ms overflows to -inf m/s, ok). The last good estimate and configuration stay, ok() is
// false; a quaternion of norm 1.5 is an attitude (normalized).
TEST(StateEstimator, RejectsOverflowingQuaternionsAndResults) {
  const auto& model = mcpc::test::humanoid();
  KinematicStateEstimator est(model);
  const Eigen::VectorXd joints = model.neutral_joints();
  const int sole = model.find_frame("l_sole");
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(0.3, Vector3d(1, 2, 0).normalized()));
  est.update({joints, tilt, Vector3d::Zero(), sole, Vector3d::Zero()});
  est.update({joints, tilt, Vector3d::Zero(), sole, Vector3d::Zero()});
  ASSERT_TRUE(est.ok());
  const mcpc::CentroidalState good = est.state();
  const Configuration good_q = est.configuration();
  for (const double scale : {1e200, 1e160, 1e-200, 2.5, 0.4}) {
    const Eigen::Quaterniond q(Eigen::Vector4d(tilt.coeffs() * scale));
    est.update({joints, q, Vector3d::Zero(), sole, Vector3d(0.1, 0.0, 0.0)});
    EXPECT_FALSE(est.ok()) << scale;
    EXPECT_EQ(est.output().status, EstimatorStatus::kInvalidInput) << scale;
    EXPECT_EQ(est.state().rotation, good.rotation) << scale;
    EXPECT_EQ(est.state().com, good.com) << scale;
    EXPECT_EQ(est.configuration().base_position, good_q.base_position) << scale;
  }
  est.update({joints, Eigen::Quaterniond(Eigen::Vector4d(tilt.coeffs() * 1.5)), Vector3d::Zero(),
              sole, Vector3d::Zero()});
  ASSERT_TRUE(est.ok());
  EXPECT_LT((est.state().rotation - good.rotation).norm(), 1e-12);
  // Extreme anchors: each gives a finite CoM (105 kg x 1e306 m), their difference over dt not.
  est.reset();
  est.update({joints, tilt, Vector3d::Zero(), sole, Vector3d(1e306, 0.0, 0.0)});
  ASSERT_TRUE(est.ok());
  const mcpc::CentroidalState far = est.state();
  const Vector3d far_base = est.configuration().base_position;
  EXPECT_TRUE(far.all_finite());
  est.update({joints, tilt, Vector3d::Zero(), sole, Vector3d(-1e306, 0.0, 0.0)});
  EXPECT_FALSE(est.ok());
  EXPECT_EQ(est.output().status, EstimatorStatus::kNonFiniteResult);
  EXPECT_TRUE(est.state().all_finite());
  EXPECT_EQ(est.state().com, far.com);
  EXPECT_EQ(est.configuration().base_position, far_base);
}

TEST(StateEstimator, UpdateAllocatesNothing) {
  const auto& model = mcpc::test::humanoid();
  KinematicStateEstimator est(model);
  const Eigen::VectorXd joints = model.neutral_joints();
  const Eigen::Quaterniond id = Eigen::Quaterniond::Identity();
  const int sole = model.find_frame("l_sole");
  mcpc::robot::StateEstimatorInput in{joints, id, Vector3d::Zero(), sole, Vector3d::Zero()};
  double sink = 0.0;
  mcpc::test::AllocationScope scope;
  for (int k = 0; k < 100; ++k) {
    in.anchor_world.z() = 0.001 * k;
    in.joints(0) = 1e-4 * k;  // a new reading in the sized vector: no allocation either
    sink += est.update(in).state.com.z();
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
}
