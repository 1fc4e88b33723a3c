// A RobotInterface for tests: readings are set by the test, commands are recorded.
#pragma once

#include "mcpc/config/abi.hpp"

#include <cstddef>

#include "mcpc/hal/robot_interface.hpp"

namespace mcpc {

/// Dummy driver: read() returns the settable readings(), write() stores the last command and
/// counts writes. Status codes can be injected to exercise error paths.
class DummyRobot final : public RobotInterface {
 public:
  /// Throws std::invalid_argument for an invalid layout.
  explicit DummyRobot(const HalLayout& layout) : layout_(layout), readings_(), last_command_() {
    layout_.validate();
    readings_ = SensorReadings(layout_);
    last_command_ = JointCommands(layout_);
  }

  const HalLayout& layout() const noexcept override { return layout_; }

  HalStatus read(SensorReadings& out) noexcept override {
    ++num_reads_;
    if (read_status_ != HalStatus::kOk) return read_status_;
    out = readings_;
    return HalStatus::kOk;
  }

  HalStatus write(const JointCommands& cmd) noexcept override {
    if (cmd.num_joints != layout_.num_joints) return HalStatus::kInvalidCommand;
    for (int i = 0; i < cmd.num_joints; ++i) {
      if (!std::isfinite(cmd.positions[static_cast<std::size_t>(i)])) {
        return HalStatus::kInvalidCommand;
      }
    }
    if (write_status_ != HalStatus::kOk) return write_status_;
    last_command_ = cmd;
    ++num_writes_;
    return HalStatus::kOk;
  }

  /// The readings the next read() returns (edit freely).
  SensorReadings& readings() noexcept { return readings_; }
  /// Advances readings().stamp by dt [s].
  void advance(double dt) noexcept { readings_.stamp += dt; }
  /// Status returned by the next reads / writes (kOk restores normal behaviour).
  void set_read_status(HalStatus s) noexcept { read_status_ = s; }
  void set_write_status(HalStatus s) noexcept { write_status_ = s; }

  /// Last accepted command and counters.
  const JointCommands& last_command() const noexcept { return last_command_; }
  std::size_t num_writes() const noexcept { return num_writes_; }
  std::size_t num_reads() const noexcept { return num_reads_; }

 private:
  HalLayout layout_;
  SensorReadings readings_;
  JointCommands last_command_;
  HalStatus read_status_ = HalStatus::kOk;
  HalStatus write_status_ = HalStatus::kOk;
  std::size_t num_writes_ = 0;
  std::size_t num_reads_ = 0;
};

}  // namespace mcpc
