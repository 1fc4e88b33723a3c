// Sensor corruption of a simulated robot: Gaussian noise, constant bias, quantization and a delay
// of whole control cycles per sensor group (encoders, F/T sensors, IMU), plus a slow heading drift
// of the IMU attitude. Applied by the MuJoCo backend (mujoco_robot.hpp) to its noise-free readings;
// it depends on Eigen and the HAL types only, so any simulated RobotInterface can use it.
//
// Model, per channel x (one axis of one sensor) and control cycle k:
//   x_k = quantize(x_true,k + bias + std * n_k),  n_k ~ N(0, 1) i.i.d.,  quantize(v) = s round(v /
//   s)
// and read() at cycle k returns group g's sample of cycle k - delay_g (the reset sample while
// k - delay_g precedes the last reset). The IMU attitude is perturbed by a rotation in the world
// frame: R = Rz(yaw_drift_rate (t - t_reset)) exp(orientation_bias + orientation_std n_k) R_true.
// Each group draws from its own generator (seeded from `seed`), so enabling noise on one group
// does not change the noise sequence of another.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "mcpc/config/params.hpp"
#include "mcpc/hal/types.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/math/types.hpp"

namespace mcpc::sim {

/// Largest delay of a sensor group [control cycles] (bounds the history ring).
inline constexpr int kMaxSensorDelay = 1000;

namespace detail {

/// SplitMix64 step: decorrelated sub-seeds from one user seed.
inline std::uint64_t split_mix(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

inline double quantize(double v, double step) noexcept {
  return step > 0.0 ? step * std::round(v / step) : v;
}

}  // namespace detail

/// IMU corruption. Stds and biases per axis of the IMU frame (gyro, accelerometer).
struct ImuNoise {
  /// Std of each component of a random rotation vector applied to the attitude [rad].
  double orientation_std = 0.0;
  /// Constant attitude error: rotation vector, world frame [rad].
  Vector3d orientation_bias = Vector3d::Zero();
  /// Heading drift of the attitude about the world z axis since the last reset [rad/s].
  double yaw_drift_rate = 0.0;
  Vector3d gyro_std = Vector3d::Zero();            ///< [rad/s]
  Vector3d gyro_bias = Vector3d::Zero();           ///< [rad/s]
  double gyro_quantization = 0.0;                  ///< step [rad/s], 0 = off
  Vector3d accelerometer_std = Vector3d::Zero();   ///< [m/s^2]
  Vector3d accelerometer_bias = Vector3d::Zero();  ///< [m/s^2]
  double accelerometer_quantization = 0.0;         ///< step [m/s^2], 0 = off
  int delay = 0;                                   ///< [control cycles], 0 = none

  /// Throws std::invalid_argument naming the field and the value.
  void validate() const {
    constexpr const char* kOwner = "ImuNoise";
    param::non_negative(kOwner, "orientation_std", orientation_std, "rad");
    param::all_finite(kOwner, "orientation_bias", orientation_bias, "rad");
    param::finite(kOwner, "yaw_drift_rate", yaw_drift_rate, "rad/s");
    param::all_non_negative(kOwner, "gyro_std", gyro_std, "rad/s");
    param::all_finite(kOwner, "gyro_bias", gyro_bias, "rad/s");
    param::non_negative(kOwner, "gyro_quantization", gyro_quantization, "rad/s");
    param::all_non_negative(kOwner, "accelerometer_std", accelerometer_std, "m/s^2");
    param::all_finite(kOwner, "accelerometer_bias", accelerometer_bias, "m/s^2");
    param::non_negative(kOwner, "accelerometer_quantization", accelerometer_quantization, "m/s^2");
    param::int_in(kOwner, "delay", delay, 0, kMaxSensorDelay);
  }
};

/// F/T corruption, the same for every limb's sensor; per axis of the sensor frame.
struct FtNoise {
  Vector3d force_std = Vector3d::Zero();    ///< [N]
  Vector3d force_bias = Vector3d::Zero();   ///< [N]
  double force_quantization = 0.0;          ///< step [N], 0 = off
  Vector3d moment_std = Vector3d::Zero();   ///< [N m]
  Vector3d moment_bias = Vector3d::Zero();  ///< [N m]
  double moment_quantization = 0.0;         ///< step [N m], 0 = off
  int delay = 0;                            ///< [control cycles], 0 = none

  /// Throws std::invalid_argument naming the field and the value.
  void validate() const {
    constexpr const char* kOwner = "FtNoise";
    param::all_non_negative(kOwner, "force_std", force_std, "N");
    param::all_finite(kOwner, "force_bias", force_bias, "N");
    param::non_negative(kOwner, "force_quantization", force_quantization, "N");
    param::all_non_negative(kOwner, "moment_std", moment_std, "N m");
    param::all_finite(kOwner, "moment_bias", moment_bias, "N m");
    param::non_negative(kOwner, "moment_quantization", moment_quantization, "N m");
    param::int_in(kOwner, "delay", delay, 0, kMaxSensorDelay);
  }
};

/// Encoder corruption, the same for every joint.
struct EncoderNoise {
  double std = 0.0;           ///< [rad]
  double bias = 0.0;          ///< [rad]
  double quantization = 0.0;  ///< step [rad] (e.g. 2 pi / 2^17), 0 = off
  int delay = 0;              ///< [control cycles], 0 = none

  /// Throws std::invalid_argument naming the field and the value.
  void validate() const {
    param::non_negative("EncoderNoise", "std", std, "rad");
    param::finite("EncoderNoise", "bias", bias, "rad");
    param::non_negative("EncoderNoise", "quantization", quantization, "rad");
    param::int_in("EncoderNoise", "delay", delay, 0, kMaxSensorDelay);
  }
};

/// Noise, bias, quantization and delay of one robot's readings. Construction validates and
/// allocates the history; reset(), push() and latest() are noexcept and allocate nothing.
class SensorNoiseModel {
 public:
  /// Throws std::invalid_argument for invalid options or layout.
  SensorNoiseModel(const HalLayout& layout, const ImuNoise& imu, const FtNoise& ft,
                   const EncoderNoise& encoder, std::uint64_t seed)
      : layout_(layout),
        imu_(imu),
        ft_(ft),
        encoder_(encoder),
        imu_rng_(detail::split_mix(seed ^ 0x494D55ULL)),
        ft_rng_(detail::split_mix(seed ^ 0x46545345ULL)),
        encoder_rng_(detail::split_mix(seed ^ 0x454E43ULL)) {
    layout_.validate();
    imu_.validate();
    ft_.validate();
    encoder_.validate();
    int max_delay = imu_.delay;
    if (ft_.delay > max_delay) max_delay = ft_.delay;
    if (encoder_.delay > max_delay) max_delay = encoder_.delay;
    history_.assign(static_cast<std::size_t>(max_delay + 1), SensorReadings(layout_));
  }

  /// Restarts the model from a noise-free sample: the drift clock starts at clean.stamp and every
  /// delayed group returns this sample (corrupted once) until enough cycles have passed.
  void reset(const SensorReadings& clean) noexcept {
    reset_stamp_ = clean.stamp;
    corrupt(clean, history_[0]);
    for (std::size_t i = 1; i < history_.size(); ++i)
      history_[i] = history_[0];
    head_ = 0;
  }

  /// Adds the noise-free sample of a new control cycle.
  void push(const SensorReadings& clean) noexcept {
    head_ = (head_ + 1) % static_cast<int>(history_.size());
    corrupt(clean, history_[static_cast<std::size_t>(head_)]);
  }

  /// The readings of the current cycle: each group from its own delay; stamp = newest sample.
  void latest(SensorReadings& out) const noexcept {
    const SensorReadings& now = at(0);
    const SensorReadings& enc = at(encoder_.delay);
    const SensorReadings& ft = at(ft_.delay);
    const SensorReadings& imu = at(imu_.delay);
    out.stamp = now.stamp;
    out.num_joints = now.num_joints;
    out.num_limbs = now.num_limbs;
    out.joint_positions = enc.joint_positions;
    out.ft = ft.ft;
    out.imu = imu.imu;
  }

 private:
  const SensorReadings& at(int delay) const noexcept {
    const int n = static_cast<int>(history_.size());
    return history_[static_cast<std::size_t>((head_ - delay + n) % n)];
  }

  static double draw(std::mt19937_64& rng, std::normal_distribution<double>& normal,
                     double std) noexcept {
    return std > 0.0 ? std * normal(rng) : 0.0;
  }

  static Vector3d draw3(std::mt19937_64& rng, std::normal_distribution<double>& normal,
                        const Vector3d& std) noexcept {
    Vector3d v;  // one statement per axis: the draw order is fixed (x, y, z)
    v(0) = draw(rng, normal, std(0));
    v(1) = draw(rng, normal, std(1));
    v(2) = draw(rng, normal, std(2));
    return v;
  }

  static Vector3d quantize3(const Vector3d& v, double step) noexcept {
    return Vector3d(detail::quantize(v(0), step), detail::quantize(v(1), step),
                    detail::quantize(v(2), step));
  }

  void corrupt(const SensorReadings& clean, SensorReadings& out) noexcept {
    out.stamp = clean.stamp;
    out.num_joints = clean.num_joints;
    out.num_limbs = clean.num_limbs;
    for (int j = 0; j < clean.num_joints; ++j) {
      const auto i = static_cast<std::size_t>(j);
      out.joint_positions[i] =
          detail::quantize(clean.joint_positions[i] + encoder_.bias +
                               draw(encoder_rng_, encoder_normal_, encoder_.std),
                           encoder_.quantization);
    }
    for (int l = 0; l < clean.num_limbs; ++l) {
      const auto i = static_cast<std::size_t>(l);
      out.ft[i].force =
          quantize3(clean.ft[i].force + ft_.force_bias + draw3(ft_rng_, ft_normal_, ft_.force_std),
                    ft_.force_quantization);
      out.ft[i].moment = quantize3(
          clean.ft[i].moment + ft_.moment_bias + draw3(ft_rng_, ft_normal_, ft_.moment_std),
          ft_.moment_quantization);
    }
    const Vector3d attitude_error =
        imu_.orientation_bias +
        draw3(imu_rng_, imu_normal_, Vector3d::Constant(imu_.orientation_std));
    const double yaw = imu_.yaw_drift_rate * (clean.stamp - reset_stamp_);
    const Matrix3d r = so3::exp(Vector3d(0.0, 0.0, yaw)) * so3::exp(attitude_error) *
                       clean.imu.orientation.toRotationMatrix();
    out.imu.orientation = Eigen::Quaterniond(r).normalized();
    out.imu.angular_velocity = quantize3(
        clean.imu.angular_velocity + imu_.gyro_bias + draw3(imu_rng_, imu_normal_, imu_.gyro_std),
        imu_.gyro_quantization);
    out.imu.linear_acceleration =
        quantize3(clean.imu.linear_acceleration + imu_.accelerometer_bias +
                      draw3(imu_rng_, imu_normal_, imu_.accelerometer_std),
                  imu_.accelerometer_quantization);
  }

  HalLayout layout_;
  ImuNoise imu_;
  FtNoise ft_;
  EncoderNoise encoder_;
  std::mt19937_64 imu_rng_, ft_rng_, encoder_rng_;
  std::normal_distribution<double> imu_normal_, ft_normal_, encoder_normal_;
  std::vector<SensorReadings> history_;  // ring, newest at head_
  int head_ = 0;
  double reset_stamp_ = 0.0;
};

}  // namespace mcpc::sim
