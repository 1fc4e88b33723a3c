// Where a run meets the robot's limits: per joint, the cycles its servo's force sat at the
// actuator's force range (the URDF's effort) and the cycles the joint sat on its position range,
// from MuJoCo's state (evaluation only: the controller never sees it). A robot that falls
// because a knee cannot carry its weight shows it here, with the time it started and how long
// it lasted, instead of only as a tilt (docs/robots.md, "When a motion fails").
#pragma once

#include <limits>
#include <string>
#include <vector>

struct mjModel_;  // MuJoCo's mjModel and mjData (mujoco.h not needed by the results)
struct mjData_;

namespace mcpc::sim {

/// Cycles at a limit: how many, the first one's time and the longest unbroken stretch.
struct LimitStretch {
  int cycles = 0;
  double first_time = std::numeric_limits<double>::quiet_NaN();  ///< [s], NaN if never
  double longest = 0.0;  ///< longest run of consecutive cycles at the limit [s]
};

struct JointLimitHits {
  std::string joint;
  /// |actuator force| at the force range's bound (MuJoCo clamps the servo's force there).
  LimitStretch torque;
  /// Position within JointLimitMonitor::kRangeMargin of the range's bound.
  LimitStretch range;
  /// The bound of the first cycle on the range: -1 the lower, +1 the upper, 0 never on it.
  int range_bound = 0;
  double peak_torque_ratio = 0.0;  ///< max |force| / bound over the run (1 = saturated)
};

class JointLimitMonitor {
 public:
  /// A joint counts as on its range within this [rad] (0.3 deg: a position servo holding a
  /// joint the IK keeps on its bound sits a few mrad from it).
  static constexpr double kRangeMargin = 5e-3;

  /// `joints`: the hinge joints to watch, each with a position actuator of the same name (the
  /// robot models of robot_mjcf.hpp). A joint without an actuator is watched for its range
  /// only; a name the model does not have throws std::invalid_argument. Allocates.
  JointLimitMonitor(const mjModel_* model, const std::vector<std::string>& joints);

  /// One control cycle ending at time t [s] of duration dt [s]. noexcept, allocation-free.
  void sample(const mjData_* data, double t, double dt) noexcept;

  /// The joints that met a limit, the longest torque saturation first (then the longest stay
  /// on the range), at most `max` of them (default: all).
  std::vector<JointLimitHits> hits(std::size_t max = static_cast<std::size_t>(-1)) const;

 private:
  struct Watch {
    int qpos = -1, actuator = -1;
    double lower = 0.0, upper = 0.0;  ///< position range [rad] (infinite when unlimited)
    double force_lower = 0.0, force_upper = 0.0;  ///< force range [N m]; both 0 if unlimited
    double torque_run = 0.0, range_run = 0.0;     ///< current unbroken stretches [s]
    JointLimitHits hits;
  };
  std::vector<Watch> watch_;
};

}  // namespace mcpc::sim
