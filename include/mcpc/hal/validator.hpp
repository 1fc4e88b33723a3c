// Per-cycle plausibility checks of the HAL readings. On a fault the controller should hold a safe
// output; the check result says which reading failed (enum + limb/joint index + text) without
// allocating.
#pragma once

#include "mcpc/config/abi.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "mcpc/config/params.hpp"
#include "mcpc/hal/types.hpp"

namespace mcpc {

/// Which reading failed. The first failing check (in the order below) is reported.
enum class SensorFault : int {
  kNone = 0,
  kLayoutMismatch,           ///< num_joints / num_limbs differ from the layout
  kStampNonFinite,           ///< time stamp NaN or inf
  kStampNotIncreasing,       ///< stamp <= previous accepted stamp (stale or repeated data)
  kStampGapTooLarge,         ///< stamp - previous > max_stamp_gap (data arrived too late)
  kStampStale,               ///< |now - stamp| > max_stamp_age (only with check(r, now))
  kJointNonFinite,           ///< index = joint
  kJointOutOfRange,          ///< index = joint
  kForceNonFinite,           ///< index = limb
  kForceTooLarge,            ///< index = limb
  kMomentNonFinite,          ///< index = limb
  kMomentTooLarge,           ///< index = limb
  kImuOrientationNonFinite,  ///<
  kImuOrientationNotUnit,    ///< | |q| - 1 | > quaternion_norm_tolerance
  kImuAngularVelocityNonFinite,
  kImuAngularVelocityTooLarge,
  kImuAccelerationNonFinite,
  kImuAccelerationTooLarge,
  /// The IMU attitude moved farther from the last accepted one than max_angular_velocity allows
  /// over the time between them (plus attitude_tolerance): a frame flip, a reset of the IMU's
  /// filter, a corrupted packet.
  kImuOrientationJump,
};

/// Static name of a fault.
constexpr const char* to_string(SensorFault f) noexcept {
  switch (f) {
    case SensorFault::kNone:
      return "none";
    case SensorFault::kLayoutMismatch:
      return "layout mismatch";
    case SensorFault::kStampNonFinite:
      return "time stamp not finite";
    case SensorFault::kStampNotIncreasing:
      return "time stamp not increasing";
    case SensorFault::kStampGapTooLarge:
      return "time stamp gap too large";
    case SensorFault::kStampStale:
      return "time stamp stale";
    case SensorFault::kJointNonFinite:
      return "joint position not finite";
    case SensorFault::kJointOutOfRange:
      return "joint position out of range";
    case SensorFault::kForceNonFinite:
      return "force not finite";
    case SensorFault::kForceTooLarge:
      return "force too large";
    case SensorFault::kMomentNonFinite:
      return "moment not finite";
    case SensorFault::kMomentTooLarge:
      return "moment too large";
    case SensorFault::kImuOrientationNonFinite:
      return "IMU orientation not finite";
    case SensorFault::kImuOrientationNotUnit:
      return "IMU quaternion not unit";
    case SensorFault::kImuAngularVelocityNonFinite:
      return "IMU angular velocity not finite";
    case SensorFault::kImuAngularVelocityTooLarge:
      return "IMU angular velocity too large";
    case SensorFault::kImuAccelerationNonFinite:
      return "IMU acceleration not finite";
    case SensorFault::kImuAccelerationTooLarge:
      return "IMU acceleration too large";
    case SensorFault::kImuOrientationJump:
      return "IMU orientation jump";
  }
  return "unknown";
}

/// Whether `f` leaves the reading's stamp accepted: every stamp check passed (the stamp became
/// the validator's reference), whatever failed after it. False for the stamp faults and a
/// layout mismatch (checked before the stamp).
constexpr bool stamp_accepted(SensorFault f) noexcept {
  return f != SensorFault::kLayoutMismatch && f != SensorFault::kStampNonFinite &&
         f != SensorFault::kStampNotIncreasing && f != SensorFault::kStampGapTooLarge &&
         f != SensorFault::kStampStale;
}

/// Plausibility limits. Defaults suit a ~100 kg humanoid (HRP-5P class); tune per robot.
struct SensorValidatorParams {
  /// Largest accepted stamp increment [s]; +inf disables the check. A reading beyond it is
  /// rejected and does not become the reference; the next reading confirms the gap (it is
  /// accepted when it follows the rejected one by at most max_stamp_gap) or shows that the
  /// rejected stamp was wrong (it follows the reference).
  double max_stamp_gap = 0.05;
  /// Largest accepted |now - stamp| in check(r, now) [s] (readings older, or from the future).
  double max_stamp_age = 0.02;
  /// Joint position bounds [rad] per joint (only the first num_joints are used).
  std::array<double, kMaxJoints> joint_lower = filled(-2.0 * M_PI);
  std::array<double, kMaxJoints> joint_upper = filled(2.0 * M_PI);
  double max_force = 5000.0;                ///< |f| per F/T sensor [N]
  double max_moment = 1000.0;               ///< |n| per F/T sensor [N m]
  double quaternion_norm_tolerance = 1e-3;  ///< accepted | |q| - 1 |
  double max_angular_velocity = 20.0;       ///< |gyro| [rad/s]
  double max_linear_acceleration = 200.0;   ///< |accelerometer| [m/s^2]
  /// The IMU attitude may differ from the last accepted reading's by at most
  /// max_angular_velocity (t - t_last) + attitude_tolerance [rad]: a body whose rate is bounded
  /// cannot turn faster. The tolerance covers the attitude noise of two readings and a filter's
  /// small corrections (the simulated IMU's 2 mrad noise moves it up to 12 mrad per cycle);
  /// 0.05 rad is far below any real fault's jump (a flipped frame: pi). +inf disables the check.
  double attitude_tolerance = 0.05;

  static std::array<double, kMaxJoints> filled(double v) noexcept {
    std::array<double, kMaxJoints> a{};
    a.fill(v);
    return a;
  }

  /// Throws std::invalid_argument naming the field and value.
  void validate(int num_joints) const {
    constexpr const char* kOwner = "SensorValidatorParams";
    // > 0 with +inf allowed (it disables a check).
    param::above_zero(kOwner, "max_stamp_gap", max_stamp_gap, "s");
    param::above_zero(kOwner, "max_stamp_age", max_stamp_age, "s");
    param::above_zero(kOwner, "max_force", max_force, "N");
    param::above_zero(kOwner, "max_moment", max_moment, "N m");
    param::above_zero(kOwner, "quaternion_norm_tolerance", quaternion_norm_tolerance);
    param::above_zero(kOwner, "max_angular_velocity", max_angular_velocity, "rad/s");
    param::above_zero(kOwner, "max_linear_acceleration", max_linear_acceleration, "m/s^2");
    param::above_zero(kOwner, "attitude_tolerance", attitude_tolerance, "rad");
    for (int i = 0; i < num_joints; ++i) {
      const double lo = joint_lower[static_cast<std::size_t>(i)];
      const double hi = joint_upper[static_cast<std::size_t>(i)];
      if (!std::isfinite(lo)) param::fail_at(kOwner, "joint_lower", i, lo, "finite", "rad");
      if (!std::isfinite(hi)) param::fail_at(kOwner, "joint_upper", i, hi, "finite", "rad");
      if (!(lo < hi)) {
        param::fail_at(kOwner, "joint_upper", i, hi,
                       "> joint_lower[" + std::to_string(i) + "] = " + param::format_value(lo),
                       "rad");
      }
    }
  }
};

/// Result of one check() (the answer to a question, not a per-cycle block's output: XResult).
/// message() is a human-readable text in a fixed buffer.
struct SensorCheckResult {
  SensorFault fault = SensorFault::kNone;
  int index = -1;  ///< joint or limb index for per-joint / per-limb faults, -1 otherwise
  std::array<char, 128> text{};

  bool ok() const noexcept { return fault == SensorFault::kNone; }
  const char* message() const noexcept { return text[0] != '\0' ? text.data() : "ok"; }
};

/// The name of SensorCheckResult before 0.2.
using SensorCheck [[deprecated("use SensorCheckResult")]] = SensorCheckResult;

/// Stateful validator (it remembers the last accepted stamp and IMU attitude).
class SensorValidator {
 public:
  /// Throws std::invalid_argument for an invalid layout or params.
  SensorValidator(const HalLayout& layout, const SensorValidatorParams& params = {})
      : layout_(layout), params_(params) {
    layout_.validate();
    params_.validate(layout_.num_joints);
  }

  /// Like check(r), and also that the readings are not stale with respect to the controller's
  /// clock `now` [s] (same clock as the stamps): |now - r.stamp| <= max_stamp_age.
  SensorCheckResult check(const SensorReadings& r, double now) noexcept {
    if (std::isfinite(r.stamp) && r.num_joints == layout_.num_joints &&
        r.num_limbs == layout_.num_limbs && !(std::abs(now - r.stamp) <= params_.max_stamp_age)) {
      SensorCheckResult c;
      return fail(c, SensorFault::kStampStale, -1, "stamp %.9g, now %.9g, age limit %g s", r.stamp,
                  now, params_.max_stamp_age);
    }
    return check(r);
  }

  /// Checks one cycle's readings; noexcept, no allocation.
  SensorCheckResult check(const SensorReadings& r) noexcept {
    SensorCheckResult c;
    if (r.num_joints != layout_.num_joints || r.num_limbs != layout_.num_limbs) {
      return fail(c, SensorFault::kLayoutMismatch, -1, "joints %d (expected %d), limbs %d (%d)",
                  r.num_joints, layout_.num_joints, r.num_limbs, layout_.num_limbs);
    }
    if (!std::isfinite(r.stamp))
      return fail(c, SensorFault::kStampNonFinite, -1, "stamp %g", r.stamp);
    if (has_stamp_) {
      const bool repeat = repeat_allowed_ && r.stamp == last_stamp_;
      if (!(r.stamp > last_stamp_) && !repeat) {
        return fail(c, SensorFault::kStampNotIncreasing, -1, "stamp %.9g <= previous %.9g", r.stamp,
                    last_stamp_);
      }
      if (r.stamp - last_stamp_ > params_.max_stamp_gap) {
        // A rejected stamp never becomes the reference (one stamp of 1e300 made every later
        // reading "not increasing"). It is remembered: when the next reading follows it within
        // the gap, the clock really jumped (a late packet: one fault, then the new time base).
        const bool confirmed = has_pending_ && r.stamp > pending_stamp_ &&
                               r.stamp - pending_stamp_ <= params_.max_stamp_gap;
        if (!confirmed) {
          const double gap = r.stamp - last_stamp_;
          has_pending_ = true;
          pending_stamp_ = r.stamp;
          return fail(c, SensorFault::kStampGapTooLarge, -1, "stamp gap %g s > %g s", gap,
                      params_.max_stamp_gap);
        }
      }
    }
    if (has_stamp_) attitude_elapsed_ += r.stamp - last_stamp_;
    has_stamp_ = true;
    has_pending_ = false;
    repeat_allowed_ = false;
    last_stamp_ = r.stamp;

    for (int i = 0; i < r.num_joints; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const double q = r.joint_positions[k];
      if (!std::isfinite(q)) return fail(c, SensorFault::kJointNonFinite, i, "joint %d: %g", i, q);
      if (q < params_.joint_lower[k] || q > params_.joint_upper[k]) {
        return fail(c, SensorFault::kJointOutOfRange, i, "joint %d: %g outside [%g, %g]", i, q,
                    params_.joint_lower[k], params_.joint_upper[k]);
      }
    }
    for (int i = 0; i < r.num_limbs; ++i) {
      const ForceTorqueReading& ft = r.ft[static_cast<std::size_t>(i)];
      if (!ft.force.allFinite()) {
        return fail(c, SensorFault::kForceNonFinite, i, "%s force not finite", limb_name(i));
      }
      if (ft.force.norm() > params_.max_force) {
        return fail(c, SensorFault::kForceTooLarge, i, "%s |f| = %g N > %g N", limb_name(i),
                    ft.force.norm(), params_.max_force);
      }
      if (!ft.moment.allFinite()) {
        return fail(c, SensorFault::kMomentNonFinite, i, "%s moment not finite", limb_name(i));
      }
      if (ft.moment.norm() > params_.max_moment) {
        return fail(c, SensorFault::kMomentTooLarge, i, "%s |n| = %g N m > %g N m", limb_name(i),
                    ft.moment.norm(), params_.max_moment);
      }
    }
    const ImuReading& imu = r.imu;
    if (!imu.orientation.coeffs().allFinite()) {
      return fail(c, SensorFault::kImuOrientationNonFinite, -1, "IMU quaternion not finite");
    }
    if (std::abs(imu.orientation.norm() - 1.0) > params_.quaternion_norm_tolerance) {
      return fail(c, SensorFault::kImuOrientationNotUnit, -1, "IMU |q| = %.9g",
                  imu.orientation.norm());
    }
    if (!imu.angular_velocity.allFinite()) {
      return fail(c, SensorFault::kImuAngularVelocityNonFinite, -1, "IMU gyro not finite");
    }
    if (imu.angular_velocity.norm() > params_.max_angular_velocity) {
      return fail(c, SensorFault::kImuAngularVelocityTooLarge, -1, "IMU |w| = %g rad/s > %g",
                  imu.angular_velocity.norm(), params_.max_angular_velocity);
    }
    if (!imu.linear_acceleration.allFinite()) {
      return fail(c, SensorFault::kImuAccelerationNonFinite, -1, "IMU accelerometer not finite");
    }
    if (imu.linear_acceleration.norm() > params_.max_linear_acceleration) {
      return fail(c, SensorFault::kImuAccelerationTooLarge, -1, "IMU |a| = %g m/s^2 > %g",
                  imu.linear_acceleration.norm(), params_.max_linear_acceleration);
    }
    const Eigen::Quaterniond q = imu.orientation.normalized();
    if (has_attitude_) {
      // Angle of the rotation between the two attitudes (q and -q are the same attitude).
      const Eigen::Quaterniond d = attitude_.conjugate() * q;
      const double angle = 2.0 * std::atan2(d.vec().norm(), std::abs(d.w()));
      const double limit =
          params_.max_angular_velocity * attitude_elapsed_ + params_.attitude_tolerance;
      if (!(angle <= limit)) {
        return fail(c, SensorFault::kImuOrientationJump, -1,
                    "IMU attitude moved %.3g rad in %.3g s (limit %.3g rad)", angle,
                    attitude_elapsed_, limit);
      }
    }
    has_attitude_ = true;
    attitude_ = q;
    attitude_elapsed_ = 0.0;
    return c;
  }

  /// Forgets the last stamp and attitude (e.g. after a driver restart): the next reading starts
  /// a new time base.
  void reset() noexcept {
    has_stamp_ = false;
    has_pending_ = false;
    repeat_allowed_ = false;
    has_attitude_ = false;
    attitude_elapsed_ = 0.0;
  }

  /// A new time base at `r`: reset(), then check(r); when r is accepted, the next check() may
  /// see r's stamp once more (a controller reset on r may get the same reading in its first
  /// cycle). A driver clock that restarted (0 after 0.998) or a reference lost to bad stamps is
  /// recovered this way. noexcept, no allocation.
  SensorCheckResult restart(const SensorReadings& r) noexcept {
    reset();
    const SensorCheckResult c = check(r);
    repeat_allowed_ = c.ok();
    return c;
  }

  const SensorValidatorParams& params() const noexcept { return params_; }

 private:
  template <typename... Args>
  static SensorCheckResult& fail(SensorCheckResult& c, SensorFault f, int index, const char* fmt,
                                 Args... args) noexcept {
    c.fault = f;
    c.index = index;
    const int n = std::snprintf(c.text.data(), c.text.size(), "%s: ", to_string(f));
    if (n > 0 && static_cast<std::size_t>(n) < c.text.size()) {
      char* rest = c.text.data() + n;
      const std::size_t room = c.text.size() - static_cast<std::size_t>(n);
      if constexpr (sizeof...(Args) == 0) {
        std::snprintf(rest, room, "%s", fmt);  // a message without fields is not a format
      } else {
        std::snprintf(rest, room, fmt, args...);
      }
    }
    return c;
  }

  HalLayout layout_;
  SensorValidatorParams params_;
  bool has_stamp_ = false;
  double last_stamp_ = 0.0;   // the reference: the newest accepted stamp
  bool has_pending_ = false;  // a stamp rejected for its gap, to be confirmed or not
  double pending_stamp_ = 0.0;
  bool repeat_allowed_ = false;  // after restart(): the next stamp may equal the reference
  bool has_attitude_ = false;    // IMU attitude of the last accepted reading
  Eigen::Quaterniond attitude_ = Eigen::Quaterniond::Identity();
  double attitude_elapsed_ = 0.0;  // stamp time since attitude_ was accepted [s]
};

}  // namespace mcpc
