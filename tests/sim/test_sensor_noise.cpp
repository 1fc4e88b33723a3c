// SensorNoiseModel on its own (no physics): sample statistics against the configured bias and
// std, quantization, delays, heading drift, seeding, validation, no allocation.
//
// Statistical bounds: with n i.i.d. N(b, s^2) samples the sample mean has standard error
// s / sqrt(n) and the sample standard deviation has standard error ~ s / sqrt(2 n); the tests allow
// 4.5 standard errors (two-sided false alarm probability 7e-6 per channel; the generators are
// seeded, so a run is reproducible anyway).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "common/alloc_counter.hpp"
#include "mcpc/sim/sensor_noise.hpp"

namespace mcpc::sim {
namespace {

constexpr double kSigmas = 4.5;

HalLayout layout(int joints = 5) {
  HalLayout l;
  l.num_joints = joints;
  return l;
}

/// A varying noise-free sample for cycle k (so that the noise is measured against a moving truth).
SensorReadings clean_sample(const HalLayout& l, int k) {
  SensorReadings s(l);
  s.stamp = 0.002 * k;
  for (int j = 0; j < l.num_joints; ++j)
    s.joint_positions[static_cast<std::size_t>(j)] = 0.3 * std::sin(0.01 * k + j);
  for (int i = 0; i < l.num_limbs; ++i) {
    s.ft[static_cast<std::size_t>(i)].force = Vector3d(10.0 * i, -5.0, 400.0 + std::cos(0.02 * k));
    s.ft[static_cast<std::size_t>(i)].moment = Vector3d(1.0, 2.0 * i, -0.5);
  }
  s.imu.orientation = Eigen::Quaterniond(so3::exp(Vector3d(0.1, -0.2, 0.01 * k)));
  s.imu.angular_velocity = Vector3d(0.01, 0.02 * std::sin(0.03 * k), -0.03);
  s.imu.linear_acceleration = Vector3d(0.1, 0.0, kGravity);
  return s;
}

struct Stats {
  double n = 0, sum = 0, sum2 = 0;
  void add(double x) {
    n += 1;
    sum += x;
    sum2 += x * x;
  }
  double mean() const { return sum / n; }
  double std() const { return std::sqrt((sum2 - sum * sum / n) / (n - 1)); }
};

void expect_gaussian(const Stats& s, double bias, double sigma, const char* what) {
  EXPECT_NEAR(s.mean(), bias, kSigmas * sigma / std::sqrt(s.n)) << what;
  EXPECT_NEAR(s.std() / sigma, 1.0, kSigmas / std::sqrt(2.0 * s.n)) << what;
}

TEST(SensorNoise, SampleMeanAndStdMatchTheConfiguredBiasAndStd) {
  const HalLayout l = layout();
  ImuNoise imu;
  imu.orientation_std = 2e-3;
  imu.orientation_bias = Vector3d(1e-3, -2e-3, 5e-4);
  imu.gyro_std = Vector3d(0.01, 0.02, 0.005);
  imu.gyro_bias = Vector3d(0.003, -0.001, 0.002);
  imu.accelerometer_std = Vector3d(0.05, 0.05, 0.1);
  imu.accelerometer_bias = Vector3d(0.02, -0.03, 0.05);
  FtNoise ft;
  ft.force_std = Vector3d(1.0, 1.5, 3.0);
  ft.force_bias = Vector3d(2.0, -1.0, 5.0);
  ft.moment_std = Vector3d(0.1, 0.1, 0.05);
  ft.moment_bias = Vector3d(-0.2, 0.1, 0.0);
  EncoderNoise enc;
  enc.std = 1e-4;
  enc.bias = 2e-4;
  SensorNoiseModel model(l, imu, ft, enc, 7);

  const int n = 20000;
  Stats encoder;
  std::array<Stats, 3> force, moment, gyro, acc, attitude;
  SensorReadings out(l);
  model.reset(clean_sample(l, 0));
  for (int k = 1; k <= n; ++k) {
    const SensorReadings clean = clean_sample(l, k);
    model.push(clean);
    model.latest(out);
    for (int j = 0; j < l.num_joints; ++j) {
      const auto i = static_cast<std::size_t>(j);
      encoder.add(out.joint_positions[i] - clean.joint_positions[i]);
    }
    for (int a = 0; a < 3; ++a) {
      const auto i = static_cast<std::size_t>(a);
      for (int limb = 0; limb < l.num_limbs; ++limb) {
        const auto li = static_cast<std::size_t>(limb);
        force[i].add(out.ft[li].force(a) - clean.ft[li].force(a));
        moment[i].add(out.ft[li].moment(a) - clean.ft[li].moment(a));
      }
      gyro[i].add(out.imu.angular_velocity(a) - clean.imu.angular_velocity(a));
      acc[i].add(out.imu.linear_acceleration(a) - clean.imu.linear_acceleration(a));
    }
    // R = exp(bias + std n) R_true (world frame): log(R R_true^T) is the rotation vector drawn.
    const Vector3d e = so3::log(out.imu.orientation.toRotationMatrix() *
                                clean.imu.orientation.toRotationMatrix().transpose());
    for (int a = 0; a < 3; ++a)
      attitude[static_cast<std::size_t>(a)].add(e(a));
  }
  expect_gaussian(encoder, enc.bias, enc.std, "encoder");
  for (int a = 0; a < 3; ++a) {
    const auto i = static_cast<std::size_t>(a);
    expect_gaussian(force[i], ft.force_bias(a), ft.force_std(a), "force");
    expect_gaussian(moment[i], ft.moment_bias(a), ft.moment_std(a), "moment");
    expect_gaussian(gyro[i], imu.gyro_bias(a), imu.gyro_std(a), "gyro");
    expect_gaussian(acc[i], imu.accelerometer_bias(a), imu.accelerometer_std(a), "accelerometer");
    expect_gaussian(attitude[i], imu.orientation_bias(a), imu.orientation_std, "attitude");
  }
}

TEST(SensorNoise, ChannelsAreUncorrelatedAndGroupsIndependent) {
  // Noise on the F/T group must not change the encoder sequence (separate generators).
  const HalLayout l = layout();
  EncoderNoise enc;
  enc.std = 1e-3;
  FtNoise loud;
  loud.force_std = Vector3d::Constant(5.0);
  SensorNoiseModel a(l, {}, {}, enc, 3), b(l, {}, loud, enc, 3);
  SensorReadings ra(l), rb(l);
  a.reset(clean_sample(l, 0));
  b.reset(clean_sample(l, 0));
  Stats product;
  for (int k = 1; k < 2000; ++k) {
    a.push(clean_sample(l, k));
    b.push(clean_sample(l, k));
    a.latest(ra);
    b.latest(rb);
    EXPECT_EQ(ra.joint_positions, rb.joint_positions);
    // Adjacent joints: the normalized product has mean 0 and std 1 when independent.
    const SensorReadings c = clean_sample(l, k);
    product.add((ra.joint_positions[0] - c.joint_positions[0]) *
                (ra.joint_positions[1] - c.joint_positions[1]) / (enc.std * enc.std));
  }
  EXPECT_NEAR(product.mean(), 0.0, kSigmas / std::sqrt(product.n));
}

TEST(SensorNoise, SeedsReproduceAndDiffer) {
  const HalLayout l = layout();
  ImuNoise imu;
  imu.gyro_std = Vector3d::Constant(0.01);
  SensorNoiseModel a(l, imu, {}, {}, 11), b(l, imu, {}, {}, 11), c(l, imu, {}, {}, 12);
  SensorReadings ra(l), rb(l), rc(l);
  a.reset(clean_sample(l, 0));
  b.reset(clean_sample(l, 0));
  c.reset(clean_sample(l, 0));
  int differ = 0;
  for (int k = 1; k < 100; ++k) {
    a.push(clean_sample(l, k));
    b.push(clean_sample(l, k));
    c.push(clean_sample(l, k));
    a.latest(ra);
    b.latest(rb);
    c.latest(rc);
    EXPECT_EQ(ra.imu.angular_velocity, rb.imu.angular_velocity);
    differ += ra.imu.angular_velocity != rc.imu.angular_velocity;
  }
  EXPECT_EQ(differ, 99);
}

TEST(SensorNoise, QuantizationRoundsToTheStep) {
  const HalLayout l = layout();
  ImuNoise imu;
  imu.gyro_quantization = 1e-3;
  imu.accelerometer_quantization = 0.01;
  FtNoise ft;
  ft.force_quantization = 0.5;
  ft.moment_quantization = 0.02;
  EncoderNoise enc;
  enc.quantization = 2.0 * M_PI / 131072.0;  // 17-bit encoder
  SensorNoiseModel model(l, imu, ft, enc, 1);
  SensorReadings out(l);
  model.reset(clean_sample(l, 0));
  auto on_grid = [](double v, double step, double truth) {
    EXPECT_NEAR(v / step, std::round(v / step), 1e-6);
    EXPECT_LE(std::abs(v - truth), 0.5 * step + 1e-12);
  };
  for (int k = 1; k < 50; ++k) {
    const SensorReadings clean = clean_sample(l, k);
    model.push(clean);
    model.latest(out);
    for (int j = 0; j < l.num_joints; ++j) {
      const auto i = static_cast<std::size_t>(j);
      on_grid(out.joint_positions[i], enc.quantization, clean.joint_positions[i]);
    }
    for (int a = 0; a < 3; ++a) {
      on_grid(out.ft[1].force(a), ft.force_quantization, clean.ft[1].force(a));
      on_grid(out.ft[1].moment(a), ft.moment_quantization, clean.ft[1].moment(a));
      on_grid(out.imu.angular_velocity(a), imu.gyro_quantization, clean.imu.angular_velocity(a));
      on_grid(out.imu.linear_acceleration(a), imu.accelerometer_quantization,
              clean.imu.linear_acceleration(a));
    }
  }
}

TEST(SensorNoise, EachGroupIsDelayedByItsCycles) {
  const HalLayout l = layout();
  ImuNoise imu;
  imu.delay = 1;
  FtNoise ft;
  ft.delay = 4;
  EncoderNoise enc;
  enc.delay = 2;
  SensorNoiseModel model(l, imu, ft, enc, 1);
  std::vector<SensorReadings> history{clean_sample(l, 0)};
  model.reset(history[0]);
  SensorReadings out(l);
  model.latest(out);  // right after the reset every group returns the reset sample
  EXPECT_EQ(out.joint_positions, history[0].joint_positions);
  EXPECT_EQ(out.ft[0].force, history[0].ft[0].force);
  for (int k = 1; k < 20; ++k) {
    history.push_back(clean_sample(l, k));
    model.push(history.back());
    model.latest(out);
    auto past = [&](int delay) -> const SensorReadings& {
      return history[static_cast<std::size_t>(std::max(0, k - delay))];
    };
    EXPECT_EQ(out.stamp, history.back().stamp);  // the delivery time
    EXPECT_EQ(out.joint_positions, past(enc.delay).joint_positions) << k;
    for (int limb = 0; limb < l.num_limbs; ++limb) {
      const auto i = static_cast<std::size_t>(limb);
      EXPECT_EQ(out.ft[i].force, past(ft.delay).ft[i].force) << k;
      EXPECT_EQ(out.ft[i].moment, past(ft.delay).ft[i].moment) << k;
    }
    EXPECT_EQ(out.imu.angular_velocity, past(imu.delay).imu.angular_velocity) << k;
    EXPECT_LT((out.imu.orientation.toRotationMatrix() -
               past(imu.delay).imu.orientation.toRotationMatrix())
                  .norm(),
              1e-14)
        << k;
  }
}

TEST(SensorNoise, HeadingDriftsAtTheConfiguredRate) {
  const HalLayout l = layout();
  ImuNoise imu;
  imu.yaw_drift_rate = 0.01;  // [rad/s]
  SensorNoiseModel model(l, imu, {}, {}, 1);
  SensorReadings start = clean_sample(l, 0);
  start.stamp = 3.0;  // the drift clock starts at the reset
  model.reset(start);
  SensorReadings out(l);
  for (int k = 1; k <= 1000; ++k) {
    SensorReadings clean = clean_sample(l, k);
    clean.stamp = 3.0 + 0.002 * k;
    model.push(clean);
    model.latest(out);
    const Vector3d e = so3::log(out.imu.orientation.toRotationMatrix() *
                                clean.imu.orientation.toRotationMatrix().transpose());
    EXPECT_LT((e - Vector3d(0.0, 0.0, 0.01 * 0.002 * k)).norm(), 1e-12) << k;
  }
}

TEST(SensorNoise, InvalidOptionsNameTheField) {
  auto message = [](auto&& make) {
    try {
      make();
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no throw");
  };
  const HalLayout l = layout();
  ImuNoise imu;
  imu.gyro_std(1) = -1.0;
  EXPECT_NE(message([&] { SensorNoiseModel(l, imu, {}, {}, 1); }).find("ImuNoise.gyro_std[1]"),
            std::string::npos);
  FtNoise ft;
  ft.delay = kMaxSensorDelay + 1;
  EXPECT_NE(message([&] { SensorNoiseModel(l, {}, ft, {}, 1); }).find("FtNoise.delay"),
            std::string::npos);
  EncoderNoise enc;
  enc.bias = std::nan("");
  EXPECT_NE(message([&] { SensorNoiseModel(l, {}, {}, enc, 1); }).find("EncoderNoise.bias"),
            std::string::npos);
}

TEST(SensorNoise, PushAndLatestAllocateNothing) {
  const HalLayout l = layout(29);
  ImuNoise imu;
  imu.orientation_std = 1e-3;
  imu.gyro_std = Vector3d::Constant(0.01);
  imu.delay = 3;
  FtNoise ft;
  ft.force_std = Vector3d::Constant(1.0);
  SensorNoiseModel model(l, imu, ft, {}, 1);
  const SensorReadings clean = clean_sample(l, 1);
  SensorReadings out(l);
  model.reset(clean);
  test::AllocationScope scope;
  for (int k = 0; k < 100; ++k) {
    model.push(clean);
    model.latest(out);
  }
  model.reset(clean);
  EXPECT_EQ(scope.count(), 0u);
}

}  // namespace
}  // namespace mcpc::sim
