// Rough centroidal references of the paper (Sec. V-B, V-C): piecewise-constant CoM references
// switched with the contacts, zero orientation and zero wrench references. They are what the
// preview planner tracks (eq. 4: the reference force is always zero).
//
// Horizontal CoM rules (all computed from the nominal contact poses, so moving floors, Fig. 4E,
// do not make the reference move; the paper's rule is rough by design):
// - kSupportCentre (walking, Fig. 3; Fig. 4A/D): the centre of the supporting feet: one foot in
//   single support, the mean of both in double support. When no foot is in contact, the mean of
//   every contact in contact (e.g. the hands of a cartwheel, Fig. 8).
// - kHandrailInward (Fig. 4B): kSupportCentre, and in single support offset by inward_offset
//   (50 mm) along the supporting foot's lateral axis toward the other foot's side, so the hands
//   take part of the weight.
// - kLadder (Fig. 4C): ladder_centre - ladder_behind * ladder_forward + ladder_forward_offset *
//   ladder_forward (0.4 m behind, 0.1 m forward). The paper says the forward offset reduces the
//   pitch moment "during the hand contact transitions"; with ladder_offset_on_hand_swing_only
//   it is applied only while a hand swings, otherwise always (default; the paper's sentence
//   reads both ways).
// Vertical (all motions): vertical_offset + the mean height of the feet in contact. When no foot
// is in contact the previous segment's height is held (the paper's rule is undefined there; a
// segment with no earlier one uses the mean height of all contacts).
// Orientation: piecewise-linear keyframes when the motion gives them (the cartwheel, Fig. 8);
// otherwise roll and pitch zero (the paper's "reference base link orientations are all set to
// zero") and, with yaw_from_feet (default), the yaw the feet in contact face: the circular mean
// of their contact frames' heading, piecewise-constant per switch interval, unwrapped so it never
// jumps by 2 pi, held while no foot is in contact. For the paper's motions the feet face +x and
// this is the paper's zero; it departs from the paper only for a motion that turns, where a zero
// yaw reference would twist the legs past their limits after a few steps.
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include <Eigen/Dense>
#include <vector>

#include "mcpc/motion/contact_sequence.hpp"
#include "mcpc/preview/centroidal_planner.hpp"
#include "mcpc/preview/reference_source.hpp"

namespace mcpc::motion {

enum class HorizontalRule : int { kSupportCentre, kHandrailInward, kLadder };

/// One orientation keyframe: ZYX Euler angles [rad] at time [s].
struct EulerKeyframe {
  double time = 0.0;
  Vector3d euler = Vector3d::Zero();
};

struct ReferenceRuleParams {
  HorizontalRule horizontal = HorizontalRule::kSupportCentre;
  /// CoM height over the mean foot contact height [m] (HRP-5P-like: 0.95 m over flat ground).
  double vertical_offset = 0.95;
  double inward_offset = 0.05;  ///< kHandrailInward: lateral offset in single support [m]
  Eigen::Vector2d ladder_centre = Eigen::Vector2d::Zero();    ///< kLadder: (x, y) [m]
  Eigen::Vector2d ladder_forward = Eigen::Vector2d::UnitX();  ///< kLadder: facing the ladder
  double ladder_behind = 0.4;          ///< kLadder: distance behind the ladder centre [m]
  double ladder_forward_offset = 0.1;  ///< kLadder: forward offset [m]
  bool ladder_offset_on_hand_swing_only = false;
  /// Orientation reference keyframes (time-sorted); empty = zero roll and pitch (the paper's
  /// rule) and the yaw of yaw_from_feet.
  std::vector<EulerKeyframe> euler_keyframes;
  /// Without keyframes: yaw reference = the heading of the feet in contact (true), or 0 (false,
  /// the paper's literal rule).
  bool yaw_from_feet = true;

  /// Throws std::invalid_argument naming the field and value (negative offsets allowed for
  /// inward/forward offsets; vertical_offset must be finite; ladder_forward nonzero; keyframes
  /// time-sorted).
  void validate() const;
};

/// The references of a whole motion, precomputed once: one constant CentroidalReference per
/// interval between consecutive contact switches, plus the orientation keyframes.
/// sample(t) is noexcept, allocation-free, O(log segments) and thread-safe (const).
class ReferenceTimeline {
 public:
  ReferenceTimeline() = default;
  /// Evaluates the rules on every switch interval of a finalized sequence (allocates). Throws
  /// std::invalid_argument when the params are invalid or the sequence is not finalized.
  ReferenceTimeline(const ContactSequence& sequence, const ReferenceRuleParams& params);

  /// The reference sample at time t [s] (piecewise-constant CoM, interpolated Euler angles,
  /// zero wrench). Before the first / after the last switch the first / last segment holds.
  CentroidalReference sample(double t) const noexcept;

  /// Segment start times [s] (the first is -inf) and their CoM references [m].
  const std::vector<double>& segment_starts() const noexcept { return starts_; }
  const std::vector<Vector3d>& segment_coms() const noexcept { return coms_; }
  /// Yaw reference per segment [rad] (used when there are no keyframes and yaw_from_feet).
  const std::vector<double>& segment_yaws() const noexcept { return yaws_; }
  const ReferenceRuleParams& params() const noexcept { return params_; }

  /// The rule applied to one contact set (also usable without a timeline). `hand_swinging`
  /// matters only for kLadder with ladder_offset_on_hand_swing_only. Returns false (and leaves
  /// com unchanged) when the set is empty.
  static bool com_rule(const ContactSet& contacts, const ReferenceRuleParams& params,
                       bool hand_swinging, Vector3d& com) noexcept;

 private:
  ReferenceRuleParams params_;
  std::vector<double> starts_;
  std::vector<Vector3d> coms_;
  std::vector<double> yaws_;
};

/// The timeline as the controllers' reference source. Keeps a reference to `timeline`, which
/// must outlive it.
class TimelineReference final : public CentroidalReferenceSource {
 public:
  explicit TimelineReference(const ReferenceTimeline& timeline) : timeline_(timeline) {}
  CentroidalReference reference(double t) const noexcept override { return timeline_.sample(t); }

 private:
  const ReferenceTimeline& timeline_;
};

/// Pushes every sample the planner needs now: the caller loop of centroidal_planner.hpp.
/// Works with any planner type offering needs_reference / next_reference_time /
/// push_reference. noexcept, no allocation.
template <class Planner>
void fill_references(Planner& planner, const ReferenceTimeline& timeline) noexcept {
  while (planner.needs_reference()) {
    if (!planner.push_reference(timeline.sample(planner.next_reference_time()))) break;
  }
}

}  // namespace mcpc::motion

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/motion/detail/reference_rules_impl.hpp"
#endif
