// Limb identifiers shared by every module (HAL, stabilizer, contact, motion, controller).
//
// The paper's robot has four limb ends that make contact: two feet and two hands (Sec. V). Extra
// contact points (knees, elbows, a tool) use the slots kNumStandardLimbs .. kMaxLimbs-1 and are
// addressed by their int index. Modules that tag contacts with an `int` limb id use to_index().
#pragma once

namespace mcpc {

/// The four standard limb ends. The underlying value is the limb index used in every per-limb
/// array of the library (sensor readings, damping control, plant inputs).
enum class Limb : int { kLeftFoot = 0, kRightFoot = 1, kLeftHand = 2, kRightHand = 3 };

/// Number of standard limbs (the enumerators of Limb).
inline constexpr int kNumStandardLimbs = 4;

/// Compile-time capacity of every per-limb array; a configuration may use fewer limbs.
inline constexpr int kMaxLimbs = 8;

/// Index of a limb in per-limb arrays.
constexpr int to_index(Limb limb) noexcept { return static_cast<int>(limb); }

/// True for indices of standard hands.
constexpr bool is_hand(int limb) noexcept {
  return limb == to_index(Limb::kLeftHand) || limb == to_index(Limb::kRightHand);
}

/// True for indices of standard feet.
constexpr bool is_foot(int limb) noexcept {
  return limb == to_index(Limb::kLeftFoot) || limb == to_index(Limb::kRightFoot);
}

/// Static name of a limb index ("left_foot", ..., "extra_4" ...); "invalid" outside [0, kMaxLimbs).
constexpr const char* limb_name(int limb) noexcept {
  constexpr const char* kNames[kMaxLimbs] = {"left_foot", "right_foot", "left_hand", "right_hand",
                                             "extra_4",   "extra_5",    "extra_6",   "extra_7"};
  return (limb >= 0 && limb < kMaxLimbs) ? kNames[limb] : "invalid";
}

}  // namespace mcpc
