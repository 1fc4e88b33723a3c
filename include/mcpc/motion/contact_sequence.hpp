// Contact sequence C^d of a motion (paper Sec. II, V): per limb a timeline of phases, each either
// in contact (a ContactSpec held over [start, end)) or swinging toward the limb's next contact.
//
// Time convention: a phase covers [start, end). The motion spans [start_time(), end_time()],
// the earliest phase start and the latest phase end over all limbs. A contact phase that begins
// at start_time() is held for all earlier times, and one that ends at end_time() is held for all
// later times, so the planner can preview beyond the motion's ends (it looks 2 s ahead). Outside
// its phases a limb is free (not in contact, no target): e.g. a hand that never touches anything.
//
// Build with add_contact_phase() / add_swing_phase() (in time order per limb), then call
// finalize(), which validates and precomputes the swing trajectories. Queries are noexcept and
// allocate nothing; before a successful finalize() they report no contact.
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include <array>
#include <stdexcept>
#include <string>
#include <vector>

#include "mcpc/hal/limb.hpp"
#include "mcpc/motion/contact_spec.hpp"
#include "mcpc/motion/swing_trajectory.hpp"

namespace mcpc::motion {

enum class PhaseKind : int {
  kFree,     ///< no phase of this limb at this time
  kContact,  ///< holding a contact
  kSwing,    ///< moving from the previous contact to the next one
};

/// Rejection of an invalid sequence: what is wrong, for which limb, at which time.
class SequenceError : public std::invalid_argument {
 public:
  SequenceError(const std::string& what, int limb, int phase_index, double time)
      : std::invalid_argument(what), limb_(limb), phase_index_(phase_index), time_(time) {}
  int limb() const noexcept { return limb_; }  ///< limb index, -1 if none
  /// Index of the offending phase in the limb's timeline (add order), -1 if none.
  int phase_index() const noexcept { return phase_index_; }
  double time() const noexcept { return time_; }  ///< [s]

 private:
  int limb_;
  int phase_index_;
  double time_;
};

/// One phase of one limb.
struct LimbPhase {
  PhaseKind kind = PhaseKind::kContact;
  double start = 0.0;   ///< [s]
  double end = 0.0;     ///< [s]
  ContactSpec contact;  ///< the held contact (kContact); unused for kSwing
  SwingParams swing;    ///< swing shape (kSwing)
};

/// What a limb does at one time.
struct PhaseInfo {
  PhaseKind kind = PhaseKind::kFree;
  int index = -1;         ///< phase index in the limb's timeline, -1 when free
  double start = 0.0;     ///< phase start [s] (-inf when held before the motion)
  double end = 0.0;       ///< phase end [s] (+inf when held after the motion)
  double progress = 0.0;  ///< (t - start) / (end - start) in [0, 1] for swings, 0 otherwise
  /// The held contact (kContact), the swing's target (kSwing); nullptr when free.
  const ContactSpec* contact = nullptr;
  /// The contact the swing left (kSwing); nullptr otherwise.
  const ContactSpec* previous = nullptr;
};

/// One active contact at a time.
struct ActiveContact {
  int limb = -1;
  const ContactSpec* spec = nullptr;  ///< points into the sequence (valid while it lives)
  Pose pose;                          ///< world pose at the queried time (moving floors)
};

/// The contact set C^d(t): fixed capacity kMaxLimbs, ordered by limb index.
struct ContactSet {
  int count = 0;
  std::array<ActiveContact, kMaxLimbs> contacts{};
  /// Bit i set when limb i is in contact.
  unsigned mask = 0;
  bool has(int limb) const noexcept { return limb >= 0 && limb < kMaxLimbs && (mask >> limb) & 1u; }
};

/// Where a limb end should be at one time.
struct LimbTarget {
  PhaseKind kind = PhaseKind::kFree;
  SwingSample sample;  ///< pose and velocity (contact pose and its velocity when in contact)
};

class ContactSequence {
 public:
  /// Appends a contact phase [start, end) [s] to `limb` (0 .. kMaxLimbs-1). Not real-time.
  /// Throws std::invalid_argument for an invalid limb index.
  void add_contact_phase(int limb, double start, double end, const ContactSpec& contact);
  void add_contact_phase(Limb limb, double start, double end, const ContactSpec& contact) {
    add_contact_phase(to_index(limb), start, end, contact);
  }
  /// Appends a swing phase [start, end) [s]; its target is the limb's next phase, which must be
  /// a contact phase starting at `end`, and it must follow a contact phase ending at `start`.
  void add_swing_phase(int limb, double start, double end, const SwingParams& swing = {});
  void add_swing_phase(Limb limb, double start, double end, const SwingParams& swing = {}) {
    add_swing_phase(to_index(limb), start, end, swing);
  }

  /// Validates and precomputes. Throws SequenceError naming the limb and the time for:
  /// a phase whose time goes backwards (end <= start or not finite), phases of one limb that
  /// overlap, a swing without a previous contact or without a target contact, an invalid contact
  /// or swing parameter, an empty sequence, and any interval of [start_time(), end_time()] in
  /// which no limb is in contact (the motion claims support throughout).
  void finalize();
  bool finalized() const noexcept { return finalized_; }

  double start_time() const noexcept { return start_time_; }  ///< [s]
  double end_time() const noexcept { return end_time_; }      ///< [s]

  // ---- queries: noexcept, no allocation ---------------------------------------------------
  /// Phase of `limb` at time t [s].
  PhaseInfo phase(int limb, double t) const noexcept;
  bool in_contact(int limb, double t) const noexcept {
    return phase(limb, t).kind == PhaseKind::kContact;
  }
  /// The first contact phase of `limb` starting after t (strictly), nullptr if none. During a
  /// swing this is the swing's target.
  const ContactSpec* next_contact(int limb, double t) const noexcept;
  /// Start time [s] of next_contact(limb, t), +inf if none.
  double next_contact_time(int limb, double t) const noexcept;
  /// C^d(t): every limb in contact at t, with its contact pose at t.
  ContactSet contacts_at(double t) const noexcept;
  /// Target of the limb end at t: the contact pose (and the environment's velocity) when in
  /// contact, the swing sample when swinging, kind kFree (identity pose) otherwise.
  LimbTarget limb_target(int limb, double t) const noexcept;
  /// The earliest phase boundary of any limb strictly after t [s], +inf if none. Use it to
  /// switch damping-control phases and support regions.
  double next_switch_time(double t) const noexcept;

  // ---- inspection -------------------------------------------------------------------------
  /// Phases of `limb` in time order (empty for an unused limb or an invalid index).
  const std::vector<LimbPhase>& phases(int limb) const noexcept;
  /// Every phase boundary of every limb, sorted and unique [s] (allocates).
  std::vector<double> switch_times() const;
  /// The swing trajectory of phase `index` of `limb` (must be a swing phase of a finalized
  /// sequence); nullptr otherwise.
  const SwingTrajectory* swing_trajectory(int limb, int index) const noexcept;

 private:
  int find_phase(int limb, double t) const noexcept;  // -1 when none
  std::array<std::vector<LimbPhase>, kMaxLimbs> phases_{};
  std::array<std::vector<SwingTrajectory>, kMaxLimbs> swings_{};  // one per phase (swings only)
  std::vector<double> boundaries_;
  double start_time_ = 0.0;
  double end_time_ = 0.0;
  bool finalized_ = false;
};

}  // namespace mcpc::motion

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/motion/detail/contact_sequence_impl.hpp"
#endif
