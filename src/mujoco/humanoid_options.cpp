// HumanoidSimOptions: validation of a run's options, on their own and against the robot and the
// motion (a push or a fault that cannot happen is an error, not a silent no-op).
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "mcpc/mpc/centroidal_mpc.hpp"
#include "mcpc/mujoco/humanoid_simulation.hpp"

namespace mcpc::sim {

namespace {

[[noreturn]] void reject(const char* field, double value, const std::string& rule) {
  std::ostringstream os;
  os << "HumanoidSimOptions." << field << " = " << value << ": must be " << rule;
  throw std::invalid_argument(os.str());
}

void check(bool ok, const char* field, double value, const std::string& rule) {
  if (!ok) reject(field, value, rule);
}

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
  check(std::isfinite(physics_dt) && physics_dt > 0.0 && physics_dt <= 0.01, "physics_dt",
        physics_dt, "in (0, 0.01] [s]");
  check(std::isfinite(duration) && (duration < 0.0 || (duration > 0.0 && duration <= kMaxDuration)),
        "duration", duration,
        "in (0, " + std::to_string(static_cast<int>(kMaxDuration)) +
            "] [s], or < 0 for the motion's end + 1.5 s");
  check(std::isfinite(push_time), "push_time", push_time, "finite [s] (< 0: no push)");
  for (int i = 0; i < 3; ++i) {
    check(std::isfinite(push(i)), "push", push(i), "finite [m/s]");
  }
  check(push.norm() <= kMaxPush, "push", push.norm(),
        "at most " + std::to_string(static_cast<int>(kMaxPush)) + " m/s in magnitude");
  check(std::isfinite(mass_error) && mass_error > -0.9 && mass_error < 10.0, "mass_error",
        mass_error, "in (-0.9, 10)");
  check(std::isfinite(settle_time) && settle_time >= 0.0 && settle_time <= 10.0, "settle_time",
        settle_time, "in [0, 10] [s]");
  check(std::isfinite(fall_tilt_deg) && fall_tilt_deg > 0.0 && fall_tilt_deg <= 90.0,
        "fall_tilt_deg", fall_tilt_deg, "in (0, 90] [deg]");
  check(std::isfinite(grasp_capture_distance) && grasp_capture_distance > 0.0,
        "grasp_capture_distance", grasp_capture_distance, "> 0 [m]");
  check(std::isfinite(grasp_force_limit) && grasp_force_limit > 0.0, "grasp_force_limit",
        grasp_force_limit, "> 0 [N]");
  check(filmstrip_frames >= 1 && filmstrip_frames <= 100, "filmstrip_frames", filmstrip_frames,
        "in [1, 100]");
  check(video_fps >= 1 && video_fps <= 240, "video_fps", video_fps, "in [1, 240]");
  check(std::isfinite(replay_rate) && replay_rate >= 0.0, "replay_rate", replay_rate,
        ">= 0 (0: no replay)");
  check(max_log_samples >= 1, "max_log_samples", static_cast<double>(max_log_samples), ">= 1");
  check(std::isfinite(mpc_rate) && mpc_rate >= 0.0 && mpc_rate <= 1000.0, "mpc_rate", mpc_rate,
        "in [0, 1000] [Hz] (0: no MPC)");
  check(mpc_steps >= 1 && mpc_steps <= kMpcMaxHorizonSteps, "mpc_steps", mpc_steps, "in [1, 250]");
  check(std::isfinite(mpc_horizon) && mpc_horizon > 0.0 && mpc_horizon <= 60.0, "mpc_horizon",
        mpc_horizon, "in (0, 60] [s]");
  check(planner == CentroidalPlannerKind::kPreview || planner == CentroidalPlannerKind::kMpc,
        "planner", static_cast<int>(planner), "kPreview or kMpc");
  if (planner == CentroidalPlannerKind::kMpc && mpc_rate > 0.0) {
    check(1.0 / mpc_rate <= mpc_horizon, "mpc_rate", mpc_rate,
          "0 (every control period) or >= 1 / mpc_horizon with planner = kMpc (a plan is not "
          "played beyond its horizon)");
  }
  terrain.validate("HumanoidSimOptions.terrain");
  if (fault.kind != SensorFault::Kind::kNone) {
    check(std::isfinite(fault.time) && fault.time >= 0.0, "fault.time", fault.time, ">= 0 [s]");
    check(std::isfinite(fault.duration) && fault.duration > 0.0, "fault.duration", fault.duration,
          "> 0 [s]");
    check(std::isfinite(fault.magnitude), "fault.magnitude", fault.magnitude,
          "finite ([N] F/T spike, [rad] encoder bias)");
    check(fault.index >= 0, "fault.index", fault.index, ">= 0");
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
  if (push_time >= 0.0) {
    check(push_time >= t0 && push_time < end, "push_time", push_time,
          "within the run, [" + std::to_string(t0) + ", " + std::to_string(end) + ") [s]");
  }
  if (fault.kind == SensorFault::Kind::kNone) return;
  check(fault.time < end, "fault.time", fault.time,
        "before the run's end " + std::to_string(end) + " s");
  if (fault.kind == SensorFault::Kind::kFtSpike) {
    const bool ok = fault.index < kNumStandardLimbs &&
                    has_ft[static_cast<std::size_t>(std::max(0, fault.index))];
    check(ok, "fault.index", fault.index,
          "a limb with an F/T sensor (0 left foot, 1 right foot, 2 left hand, 3 right hand)");
  } else if (fault.kind == SensorFault::Kind::kFrozenEncoder ||
             fault.kind == SensorFault::Kind::kEncoderBias) {
    check(fault.index < num_joints, "fault.index", fault.index,
          "a joint index below " + std::to_string(num_joints));
  }
}

}  // namespace mcpc::sim
