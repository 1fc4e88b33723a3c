// HumanoidSimOptions: validation of a run's options, on their own and against the robot and the
// motion (a push or a fault that cannot happen is an error, not a silent no-op).
#include <cmath>
#include <stdexcept>

#include "mcpc/config/params.hpp"
#include "mcpc/mpc/centroidal_mpc.hpp"
#include "mcpc/mujoco/humanoid_simulation.hpp"

namespace mcpc::sim {

namespace {

constexpr const char* kOwner = "HumanoidSimOptions";

}  // namespace

SensorFault::Kind sensor_fault_kind(const std::string& name) {
  if (name == "ft_spike") return SensorFault::Kind::kFtSpike;
  if (name == "imu_nan") return SensorFault::Kind::kImuNan;
  if (name == "frozen_encoder") return SensorFault::Kind::kFrozenEncoder;
  if (name == "dropped_cycles") return SensorFault::Kind::kDroppedCycles;
  if (name == "encoder_bias") return SensorFault::Kind::kEncoderBias;
  throw std::invalid_argument("unknown sensor fault '" + name +
                              "' (ft_spike, imu_nan, frozen_encoder, dropped_cycles, "
                              "encoder_bias)");
}

void HumanoidSimOptions::validate() const {
  param::in_open_closed(kOwner, "physics_dt", physics_dt, 0.0, 0.01, "s");
  if (!(std::isfinite(duration) &&
        (duration < 0.0 || (duration > 0.0 && duration <= kMaxDuration)))) {
    param::fail(
        kOwner, "duration", duration,
        "in (0, " + param::format_value(kMaxDuration) + "], or < 0 for the motion's end + 1.5 s",
        "s");
  }
  param::require(std::isfinite(push_time), kOwner, "push_time", push_time, "finite (< 0: no push)",
                 "s");
  param::all_finite(kOwner, "push", push, "m/s");
  if (!(push.norm() <= kMaxPush)) {
    param::fail_text(kOwner, "push",
                     "(" + param::format_value(push.x()) + ", " + param::format_value(push.y()) +
                         ", " + param::format_value(push.z()) + ")",
                     "at most " + param::format_value(kMaxPush) + " in magnitude", "m/s");
  }
  param::in_open(kOwner, "mass_error", mass_error, -0.9, 10.0);
  param::in_closed(kOwner, "settle_time", settle_time, 0.0, 10.0, "s");
  param::in_open_closed(kOwner, "fall_tilt_deg", fall_tilt_deg, 0.0, 90.0, "deg");
  param::positive(kOwner, "grasp_capture_distance", grasp_capture_distance, "m");
  param::positive(kOwner, "grasp_force_limit", grasp_force_limit, "N");
  param::int_in(kOwner, "filmstrip_frames", filmstrip_frames, 1, 100);
  param::int_in(kOwner, "video_fps", video_fps, 1, 240);
  param::require(std::isfinite(replay_rate) && replay_rate >= 0.0, kOwner, "replay_rate",
                 replay_rate, "finite and >= 0 (0: no replay)", "Hz");
  param::int_at_least(kOwner, "max_log_samples", max_log_samples, 1);
  param::require(std::isfinite(mpc_rate) && mpc_rate >= 0.0 && mpc_rate <= 1000.0, kOwner,
                 "mpc_rate", mpc_rate, "in [0, 1000] (0: no MPC)", "Hz");
  param::int_in(kOwner, "mpc_steps", mpc_steps, 1, kMpcMaxHorizonSteps);
  param::in_open_closed(kOwner, "mpc_horizon", mpc_horizon, 0.0, 60.0, "s");
  if (planner != CentroidalPlannerKind::kPreview && planner != CentroidalPlannerKind::kMpc) {
    param::fail_int(kOwner, "planner", static_cast<int>(planner), "kPreview or kMpc");
  }
  if (planner == CentroidalPlannerKind::kMpc && mpc_rate > 0.0) {
    // A plan is not played beyond its horizon.
    param::require(1.0 / mpc_rate <= mpc_horizon, kOwner, "mpc_rate", mpc_rate,
                   "0 (every control period) or >= 1 / mpc_horizon with planner = kMpc", "Hz");
  }
  terrain.validate("HumanoidSimOptions.terrain");
  if (fault.kind != SensorFault::Kind::kNone) {
    param::non_negative(kOwner, "fault.time", fault.time, "s");
    param::positive(kOwner, "fault.duration", fault.duration, "s");
    param::require(std::isfinite(fault.magnitude), kOwner, "fault.magnitude", fault.magnitude,
                   "finite ([N] F/T spike, [rad] encoder bias)");
    param::int_at_least(kOwner, "fault.index", fault.index, 0);
  }
}

double HumanoidSimOptions::end_time(const motion::Motion& motion) const {
  const double t0 = motion.sequence.start_time();
  return duration > 0.0 ? t0 + duration : motion.sequence.end_time() + 1.5;
}

void HumanoidSimOptions::validate_for(const motion::Motion& motion, int num_joints,
                                      const std::array<bool, kNumStandardLimbs>& has_ft) const {
  validate();
  const double t0 = motion.sequence.start_time(), end = end_time(motion);
  if (push_time >= 0.0 && !(push_time >= t0 && push_time < end)) {
    param::fail(
        kOwner, "push_time", push_time,
        "within the run, [" + param::format_value(t0) + ", " + param::format_value(end) + ")", "s");
  }
  if (fault.kind == SensorFault::Kind::kNone) return;
  if (!(fault.time < end)) {
    param::fail(kOwner, "fault.time", fault.time,
                "before the run's end " + param::format_value(end), "s");
  }
  if (fault.kind == SensorFault::Kind::kFtSpike) {
    const bool ok = fault.index < kNumStandardLimbs &&
                    has_ft[static_cast<std::size_t>(std::max(0, fault.index))];
    param::require_int(
        ok, kOwner, "fault.index", fault.index,
        "a limb with an F/T sensor (0 left foot, 1 right foot, 2 left hand, 3 right hand)");
  } else if (fault.kind == SensorFault::Kind::kFrozenEncoder ||
             fault.kind == SensorFault::Kind::kEncoderBias) {
    if (!(fault.index < num_joints)) {
      param::fail_int(kOwner, "fault.index", fault.index,
                      "a joint index below " + std::to_string(num_joints));
    }
  }
}

}  // namespace mcpc::sim
