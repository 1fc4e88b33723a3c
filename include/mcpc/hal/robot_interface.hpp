// Abstract robot interface for drivers (real robot, MuJoCo, the centroidal plant): one read and
// one write per control cycle, both noexcept and allocation-free.
#pragma once

#include "mcpc/config/abi.hpp"

#include "mcpc/hal/types.hpp"

namespace mcpc {

/// Outcome of a HAL call. Data-level plausibility is checked separately (SensorValidator).
enum class HalStatus : int {
  kOk = 0,
  kNotReady,        ///< no new data yet / device not started
  kIoError,         ///< transport or device failure
  kInvalidCommand,  ///< command does not match the layout (size) or contains non-finite values
};

/// Static text of a status.
constexpr const char* to_string(HalStatus s) noexcept {
  switch (s) {
    case HalStatus::kOk:
      return "ok";
    case HalStatus::kNotReady:
      return "not ready";
    case HalStatus::kIoError:
      return "I/O error";
    case HalStatus::kInvalidCommand:
      return "invalid command";
  }
  return "unknown";
}

/// A robot driver. Implementations must not allocate or throw in read() / write().
class RobotInterface {
 public:
  virtual ~RobotInterface() = default;
  /// Sizes and sensor placements; constant for the lifetime of the object.
  virtual const HalLayout& layout() const noexcept = 0;
  /// Fills `out` (sized for layout()) with the latest readings.
  virtual HalStatus read(SensorReadings& out) noexcept = 0;
  /// Sends joint position commands (num_joints must equal layout().num_joints).
  virtual HalStatus write(const JointCommands& cmd) noexcept = 0;
};

}  // namespace mcpc
