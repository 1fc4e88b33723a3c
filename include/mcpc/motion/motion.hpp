// A motion: a finalized contact sequence and its reference rules, as a motion file describes it
// (motion/motion_file.hpp loads one) or as code builds it.
#pragma once

#include "mcpc/config/abi.hpp"

#include <array>
#include <limits>
#include <string>

#include "mcpc/motion/contact_sequence.hpp"
#include "mcpc/motion/reference_rules.hpp"

namespace mcpc::motion {

/// What a motion asks of its controller beyond Tables I-III: the paper's own exceptions (Sec. V:
/// the hand damping on walls and on the ladder, the ladder's centroidal feedback), declared by
/// the motion (motion file key `controller`) rather than recognized by its name. Plain numbers:
/// the control layer applies them (sim::apply_controller_settings, control/motion_input.hpp).
struct ControllerSettings {
  enum class Preset : int {
    kDefault,  ///< Tables I-III
    kLadder,   ///< Sec. V, Fig. 4C: hand K_d 50000 N s/m, K_P / K_D of the ladder (Table III note)
    kWall,     ///< Sec. V: hand K_d 1000 N s/m (hands on a wall)
  };
  Preset preset = Preset::kDefault;
  /// Linear K_d of the hands in the contact phase [N s/m] (> 0); NaN: the preset's.
  double hand_contact_kd = std::numeric_limits<double>::quiet_NaN();
  /// K_P [N/m, N m/rad] and K_D [N s/m, N m s/rad] of the centroidal feedback, eq. (11), linear
  /// x, y, z then angular (>= 0); NaN entries: the preset's.
  std::array<double, 6> feedback_kp = nan6();
  std::array<double, 6> feedback_kd = nan6();

  static constexpr std::array<double, 6> nan6() noexcept {
    constexpr double n = std::numeric_limits<double>::quiet_NaN();
    return {n, n, n, n, n, n};
  }
};

/// A loaded motion: the finalized contact sequence and the reference rule parameters.
struct Motion {
  std::string name;
  std::string description;
  ContactSequence sequence;       ///< finalized
  ReferenceRuleParams reference;  ///< validated
  /// True when only centroidal trajectory generation is meant (the cartwheel, Fig. 8).
  bool centroidal_only = false;
  /// The controller settings the motion declares (none: Tables I-III).
  ControllerSettings controller;
  /// Builds the reference timeline of this motion (allocates).
  ReferenceTimeline make_timeline() const { return ReferenceTimeline(sequence, reference); }
};

}  // namespace mcpc::motion
