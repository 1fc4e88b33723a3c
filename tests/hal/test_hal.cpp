// Hardware interface: F/T frame transform, validator (each fault type), dummy robot round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

#include "common/alloc_counter.hpp"
#include "mcpc/hal/dummy_robot.hpp"
#include "mcpc/hal/limb.hpp"
#include "mcpc/hal/validator.hpp"
#include "mcpc/math/so3.hpp"

using mcpc::DummyRobot;
using mcpc::HalLayout;
using mcpc::HalStatus;
using mcpc::SensorFault;
using mcpc::SensorReadings;
using mcpc::SensorValidator;
using mcpc::Vector3d;
using mcpc::Vector6d;
namespace so3 = mcpc::so3;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

HalLayout layout6() {
  HalLayout l;
  l.num_joints = 6;
  l.num_limbs = 4;
  return l;
}

SensorReadings good_readings(const HalLayout& l, double stamp) {
  SensorReadings r(l);
  r.stamp = stamp;
  for (int i = 0; i < l.num_joints; ++i)
    r.joint_positions[static_cast<std::size_t>(i)] = 0.1 * i;
  r.ft[0].force = Vector3d(1.0, 2.0, 500.0);
  r.ft[1].force = Vector3d(-1.0, 2.0, 520.0);
  r.imu.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Vector3d::UnitY()));
  r.imu.linear_acceleration = Vector3d(0.0, 0.0, 9.81);
  return r;
}

bool contains(const char* text, const char* part) { return std::strstr(text, part) != nullptr; }
}  // namespace

TEST(HalLimb, IdsAndNames) {
  EXPECT_EQ(mcpc::to_index(mcpc::Limb::kLeftFoot), 0);
  EXPECT_EQ(mcpc::to_index(mcpc::Limb::kRightHand), 3);
  EXPECT_TRUE(mcpc::is_hand(2));
  EXPECT_TRUE(mcpc::is_foot(1));
  EXPECT_FALSE(mcpc::is_hand(4));
  EXPECT_STREQ(mcpc::limb_name(2), "left_hand");
  EXPECT_STREQ(mcpc::limb_name(5), "extra_5");
  EXPECT_STREQ(mcpc::limb_name(mcpc::kMaxLimbs), "invalid");
}

// Sensor 0.1 m above the limb-end origin, rotated +90 deg about z: a sensor-frame force (1, 0, 0)
// is (0, 1, 0) in the limb frame and, acting at (0, 0, 0.1), has moment (0,0,0.1) x (0,1,0) =
// (-0.1, 0, 0) about the limb-end origin.
TEST(HalTypes, ForceTorqueToLimbFrame) {
  mcpc::SensorPlacement p;
  p.position = Vector3d(0.0, 0.0, 0.1);
  p.rotation = so3::exp(Vector3d(0.0, 0.0, M_PI / 2));
  mcpc::ForceTorqueReading r;
  r.force = Vector3d(1.0, 0.0, 0.0);
  r.moment = Vector3d(0.0, 0.0, 0.5);
  const Vector6d w = mcpc::ft_to_limb_frame(r, p);
  Vector6d expected;
  expected << 0.0, 1.0, 0.0, -0.1, 0.0, 0.5;
  EXPECT_LT((w - expected).norm(), 1e-15);
}

TEST(HalTypes, LayoutValidation) {
  HalLayout l;
  l.num_joints = mcpc::kMaxJoints + 1;
  EXPECT_THROW(l.validate(), std::invalid_argument);
  l = HalLayout{};
  l.num_limbs = -1;
  EXPECT_THROW(l.validate(), std::invalid_argument);
  l = HalLayout{};
  l.ft_placement[1].rotation(0, 0) = 2.0;
  try {
    l.validate();
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ft_placement[1]"), std::string::npos);
  }
}

TEST(SensorValidator, AcceptsGoodReadings) {
  const HalLayout l = layout6();
  SensorValidator v(l);
  for (int k = 1; k <= 10; ++k) {
    const auto c = v.check(good_readings(l, 0.002 * k));
    ASSERT_TRUE(c.ok()) << c.message();
    EXPECT_EQ(c.index, -1);
    EXPECT_STREQ(c.message(), "ok");
  }
}

// One case per fault type: the enum, the index and the text identify the failing reading.
TEST(SensorValidator, ReportsEachFaultType) {
  const HalLayout l = layout6();
  struct Case {
    const char* name;
    void (*corrupt)(SensorReadings&);
    SensorFault fault;
    int index;
    const char* text;
  };
  const Case cases[] = {
      {"layout", [](SensorReadings& r) { r.num_joints = 5; }, SensorFault::kLayoutMismatch, -1,
       "layout"},
      {"stamp nan", [](SensorReadings& r) { r.stamp = kNaN; }, SensorFault::kStampNonFinite, -1,
       "stamp"},
      {"joint nan", [](SensorReadings& r) { r.joint_positions[3] = kNaN; },
       SensorFault::kJointNonFinite, 3, "joint 3"},
      {"limbs", [](SensorReadings& r) { r.num_limbs = 3; }, SensorFault::kLayoutMismatch, -1,
       "limbs 3 (4)"},
      {"joint range", [](SensorReadings& r) { r.joint_positions[5] = 7.0; },
       SensorFault::kJointOutOfRange, 5, "joint 5: 7"},
      {"joint below", [](SensorReadings& r) { r.joint_positions[4] = -7.0; },
       SensorFault::kJointOutOfRange, 4, "joint 4: -7"},
      {"force inf", [](SensorReadings& r) { r.ft[2].force.y() = kInf; },
       SensorFault::kForceNonFinite, 2, "left_hand"},
      {"force large", [](SensorReadings& r) { r.ft[1].force.z() = 6000.0; },
       SensorFault::kForceTooLarge, 1, "right_foot |f| = 6000"},
      {"moment nan", [](SensorReadings& r) { r.ft[3].moment.x() = kNaN; },
       SensorFault::kMomentNonFinite, 3, "right_hand"},
      {"moment large", [](SensorReadings& r) { r.ft[0].moment.x() = 1500.0; },
       SensorFault::kMomentTooLarge, 0, "left_foot"},
      {"quat nan", [](SensorReadings& r) { r.imu.orientation.w() = kNaN; },
       SensorFault::kImuOrientationNonFinite, -1, "IMU"},
      {"quat norm", [](SensorReadings& r) { r.imu.orientation.coeffs() *= 1.01; },
       SensorFault::kImuOrientationNotUnit, -1, "|q| = 1.01"},
      {"gyro nan", [](SensorReadings& r) { r.imu.angular_velocity.z() = kNaN; },
       SensorFault::kImuAngularVelocityNonFinite, -1, "gyro"},
      {"gyro large", [](SensorReadings& r) { r.imu.angular_velocity.z() = 25.0; },
       SensorFault::kImuAngularVelocityTooLarge, -1, "|w| = 25"},
      {"acc nan", [](SensorReadings& r) { r.imu.linear_acceleration.x() = -kInf; },
       SensorFault::kImuAccelerationNonFinite, -1, "accelerometer"},
      {"acc large", [](SensorReadings& r) { r.imu.linear_acceleration.x() = 300.0; },
       SensorFault::kImuAccelerationTooLarge, -1, "|a|"},
  };
  for (const Case& c : cases) {
    SensorValidator v(l);
    SensorReadings r = good_readings(l, 1.0);
    c.corrupt(r);
    const auto res = v.check(r);
    EXPECT_EQ(res.fault, c.fault) << c.name << ": " << res.message();
    EXPECT_EQ(res.index, c.index) << c.name;
    EXPECT_TRUE(contains(res.message(), c.text)) << c.name << ": " << res.message();
    EXPECT_TRUE(contains(res.message(), mcpc::to_string(c.fault))) << c.name;
  }
}

TEST(SensorValidator, StampChecks) {
  const HalLayout l = layout6();
  SensorValidator v(l);
  ASSERT_TRUE(v.check(good_readings(l, 1.000)).ok());
  // Repeated (stale) stamp.
  auto c = v.check(good_readings(l, 1.000));
  EXPECT_EQ(c.fault, SensorFault::kStampNotIncreasing);
  EXPECT_TRUE(contains(c.message(), "<= previous 1"));
  // Going back in time.
  EXPECT_EQ(v.check(good_readings(l, 0.998)).fault, SensorFault::kStampNotIncreasing);
  ASSERT_TRUE(v.check(good_readings(l, 1.002)).ok());
  // A late packet: one fault, then the stream is accepted again from the new stamp.
  c = v.check(good_readings(l, 1.2));
  EXPECT_EQ(c.fault, SensorFault::kStampGapTooLarge);
  EXPECT_TRUE(contains(c.message(), "gap 0.198"));
  EXPECT_TRUE(v.check(good_readings(l, 1.202)).ok());
  // Staleness against the controller clock: 30 ms old (limit 20 ms), from the future, or fine.
  c = v.check(good_readings(l, 1.204), 1.234);
  EXPECT_EQ(c.fault, SensorFault::kStampStale);
  EXPECT_TRUE(contains(c.message(), "age limit 0.02"));
  EXPECT_EQ(v.check(good_readings(l, 1.206), 1.100).fault, SensorFault::kStampStale);
  EXPECT_TRUE(v.check(good_readings(l, 1.208), 1.209).ok());
  EXPECT_EQ(v.check(good_readings(l, 1.210), std::nan("")).fault, SensorFault::kStampStale);
  // reset() forgets the reference.
  v.reset();
  EXPECT_TRUE(v.check(good_readings(l, 0.5)).ok());
}

// Issue 30, item 2: a stamp far in the future but finite (1e300, +10 s, just past the gap) is
// rejected and does not become the reference, so the good readings after it are accepted; a
// gap the next reading confirms (it follows the rejected stamp) is a real clock jump: one fault,
// then the new time base (the late-packet case of StampChecks).
TEST(SensorValidator, AFutureStampDoesNotBecomeTheReference) {
  const HalLayout l = layout6();
  for (const double ahead : {1e300, 10.0, 0.0501, 1e6}) {
    SensorValidator v(l);
    double t = 1.0;
    ASSERT_TRUE(v.check(good_readings(l, t)).ok());
    EXPECT_EQ(v.check(good_readings(l, t + ahead)).fault, SensorFault::kStampGapTooLarge) << ahead;
    for (int k = 0; k < 5; ++k) {
      t += 0.002;
      const auto c = v.check(good_readings(l, t));
      EXPECT_TRUE(c.ok()) << ahead << " cycle " << k << ": " << c.message();
    }
  }
  // Two bad stamps that do not follow each other within the gap never confirm one another.
  SensorValidator v(l);
  ASSERT_TRUE(v.check(good_readings(l, 1.0)).ok());
  EXPECT_EQ(v.check(good_readings(l, 1e300)).fault, SensorFault::kStampGapTooLarge);
  EXPECT_EQ(v.check(good_readings(l, 2e300)).fault, SensorFault::kStampGapTooLarge);
  EXPECT_EQ(v.check(good_readings(l, 1e300)).fault, SensorFault::kStampGapTooLarge);
  EXPECT_TRUE(v.check(good_readings(l, 1.004)).ok());
  // A real jump of 10 s: the reading after it follows it, and the stream goes on from there.
  EXPECT_EQ(v.check(good_readings(l, 11.0)).fault, SensorFault::kStampGapTooLarge);
  EXPECT_TRUE(v.check(good_readings(l, 11.002)).ok());
  EXPECT_EQ(v.check(good_readings(l, 1.006)).fault, SensorFault::kStampNotIncreasing);
}

// restart() starts a new time base: after a driver clock restart (0 after 0.998) or after a
// reference that only bad stamps could reach, the first reading is accepted, and its stamp may
// come once more (the reading a controller resets on can be its first cycle's).
TEST(SensorValidator, RestartStartsANewTimeBase) {
  const HalLayout l = layout6();
  SensorValidator v(l);
  for (int k = 0; k <= 499; ++k)
    ASSERT_TRUE(v.check(good_readings(l, 0.002 * k)).ok());
  EXPECT_EQ(v.check(good_readings(l, 0.0)).fault, SensorFault::kStampNotIncreasing);
  EXPECT_TRUE(v.restart(good_readings(l, 0.0)).ok());
  EXPECT_TRUE(v.check(good_readings(l, 0.0)).ok());  // the same reading once more
  EXPECT_EQ(v.check(good_readings(l, 0.0)).fault, SensorFault::kStampNotIncreasing);  // not twice
  EXPECT_TRUE(v.check(good_readings(l, 0.002)).ok());
  // A rejected reading does not start a time base, and restart() reports why.
  SensorReadings bad = good_readings(l, 5.0);
  bad.joint_positions[1] = kNaN;
  EXPECT_EQ(v.restart(bad).fault, SensorFault::kJointNonFinite);
  EXPECT_EQ(v.restart(good_readings(l, kNaN)).fault, SensorFault::kStampNonFinite);
  EXPECT_TRUE(v.check(good_readings(l, 7.0)).ok());  // nothing to compare with
}

// Issue 30, item 4: an IMU attitude that moves farther than max_angular_velocity allows over the
// time since the last accepted reading (plus attitude_tolerance) is an implausible reading, not a
// motion: a one-cycle flip of 180 deg, or of 10 deg, is rejected; a rotation at 90 % of the rate
// bound is not; after a long gap the bound grows with the time.
TEST(SensorValidator, RejectsAnImuAttitudeJump) {
  const HalLayout l = layout6();
  const mcpc::SensorValidatorParams p;
  const double dt = 0.002;
  for (const double jump : {M_PI, 0.5 * M_PI, 10.0 * M_PI / 180.0}) {
    for (const Vector3d& axis : {Vector3d(1, 0, 0), Vector3d(0, 0, 1), Vector3d(1, 1, 0)}) {
      SensorValidator v(l);
      ASSERT_TRUE(v.check(good_readings(l, 1.0)).ok());
      SensorReadings r = good_readings(l, 1.0 + dt);
      r.imu.orientation =
          Eigen::Quaterniond(Eigen::AngleAxisd(jump, axis.normalized())) * r.imu.orientation;
      const auto c = v.check(r);
      EXPECT_EQ(c.fault, SensorFault::kImuOrientationJump) << jump << ": " << c.message();
      EXPECT_TRUE(contains(c.message(), "IMU attitude moved")) << c.message();
      // The stamp was accepted, the attitude reference was not: the good reading after it is.
      EXPECT_TRUE(mcpc::stamp_accepted(c.fault));
      EXPECT_TRUE(v.check(good_readings(l, 1.0 + 2.0 * dt)).ok()) << jump;
    }
  }
  // Turning at 0.9 max_angular_velocity about a tilted axis for 100 cycles: every reading is
  // plausible, and so is the attitude after a 0.2 s gap in the stream.
  SensorValidator v(l);
  const Vector3d axis = Vector3d(0.3, -0.5, 1.0).normalized();
  const double rate = 0.9 * p.max_angular_velocity;
  for (int k = 0; k < 100; ++k) {
    SensorReadings r = good_readings(l, dt * k);
    r.imu.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(rate * dt * k, axis));
    const auto c = v.check(r);
    ASSERT_TRUE(c.ok()) << k << ": " << c.message();
  }
  SensorReadings late = good_readings(l, dt * 199);  // confirmed by the next one below
  late.imu.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(rate * dt * 199, axis));
  EXPECT_EQ(v.check(late).fault, SensorFault::kStampGapTooLarge);
  late.stamp = dt * 200;
  late.imu.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(rate * dt * 200, axis));
  const auto c = v.check(late);
  EXPECT_TRUE(c.ok()) << c.message();
}

TEST(SensorValidator, ConfigurableLimitsAndValidation) {
  const HalLayout l = layout6();
  mcpc::SensorValidatorParams p;
  p.max_force = 100.0;
  p.joint_upper[0] = 0.05;
  p.joint_lower[0] = -0.05;
  SensorValidator v(l, p);
  SensorReadings r = good_readings(l, 1.0);
  EXPECT_EQ(v.check(r).fault, SensorFault::kForceTooLarge);
  r.ft[0].force.setZero();
  r.ft[1].force.setZero();
  r.joint_positions[0] = 0.06;
  EXPECT_EQ(SensorValidator(l, p).check(r).fault, SensorFault::kJointOutOfRange);
  p.max_moment = 0.0;
  EXPECT_THROW(SensorValidator(l, p), std::invalid_argument);
  p = mcpc::SensorValidatorParams{};
  p.joint_lower[2] = 1.0;
  p.joint_upper[2] = 0.0;
  try {
    SensorValidator bad(l, p);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("[2]"), std::string::npos) << e.what();
  }
}

TEST(SensorValidator, CheckDoesNotAllocateEvenWhenFormattingAFault) {
  const HalLayout l = layout6();
  SensorValidator v(l);
  SensorReadings good = good_readings(l, 1.0);
  SensorReadings bad = good;
  bad.ft[2].force.z() = 1e6;
  int faults = 0;
  mcpc::test::AllocationScope scope;
  for (int k = 0; k < 100; ++k) {
    good.stamp += 0.002;
    bad.stamp = good.stamp + 0.001;
    faults += v.check(good).ok() ? 0 : 1;
    faults += v.check(bad).ok() ? 0 : 1;
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_EQ(faults, 100);
}

TEST(DummyRobot, RoundTripThroughTheInterface) {
  const HalLayout l = layout6();
  auto dummy = std::make_unique<DummyRobot>(l);
  dummy->readings() = good_readings(l, 0.5);
  dummy->readings().ft[3].moment = Vector3d(1.0, -2.0, 3.0);
  mcpc::RobotInterface& robot = *dummy;
  EXPECT_EQ(robot.layout().num_joints, 6);

  SensorReadings r(robot.layout());
  ASSERT_EQ(robot.read(r), HalStatus::kOk);
  EXPECT_EQ(r.stamp, 0.5);
  EXPECT_EQ(r.joint_positions[4], 0.4);
  EXPECT_EQ(r.ft[3].moment, Vector3d(1.0, -2.0, 3.0));
  dummy->advance(0.002);
  ASSERT_EQ(robot.read(r), HalStatus::kOk);
  EXPECT_DOUBLE_EQ(r.stamp, 0.502);

  mcpc::JointCommands cmd(robot.layout());
  cmd.stamp = 0.502;
  for (int i = 0; i < 6; ++i)
    cmd.positions[static_cast<std::size_t>(i)] = -0.01 * i;
  ASSERT_EQ(robot.write(cmd), HalStatus::kOk);
  EXPECT_EQ(dummy->num_writes(), 1u);
  EXPECT_EQ(dummy->last_command().positions[5], -0.05);
  EXPECT_EQ(dummy->last_command().stamp, 0.502);

  // Wrong size and non-finite commands are refused and not recorded.
  mcpc::JointCommands wrong = cmd;
  wrong.num_joints = 5;
  EXPECT_EQ(robot.write(wrong), HalStatus::kInvalidCommand);
  wrong = cmd;
  wrong.positions[2] = kNaN;
  EXPECT_EQ(robot.write(wrong), HalStatus::kInvalidCommand);
  EXPECT_EQ(dummy->num_writes(), 1u);

  // Injected driver errors.
  dummy->set_read_status(HalStatus::kIoError);
  EXPECT_EQ(robot.read(r), HalStatus::kIoError);
  dummy->set_write_status(HalStatus::kNotReady);
  EXPECT_EQ(robot.write(cmd), HalStatus::kNotReady);
  EXPECT_STREQ(mcpc::to_string(HalStatus::kIoError), "I/O error");
}

TEST(DummyRobot, ReadWriteDoNotAllocate) {
  const HalLayout l = layout6();
  DummyRobot dummy(l);
  mcpc::RobotInterface& robot = dummy;
  SensorReadings r(l);
  mcpc::JointCommands cmd(l);
  mcpc::test::AllocationScope scope;
  for (int k = 0; k < 100; ++k) {
    dummy.advance(0.002);
    robot.read(r);
    cmd.positions[0] = r.stamp;
    robot.write(cmd);
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_EQ(dummy.num_writes(), 100u);
}
