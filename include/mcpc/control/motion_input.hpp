// A motion (contact sequence + reference rules) as the per-cycle input of the controllers: C^d(t)
// as a contact::ContactSet, the limb targets p^d, R^d (contact poses, swing samples, or none), and
// the reference source of the preview planner. Every contact is converted once at construction;
// update(t) is noexcept and allocates nothing, so it can run in the control loop.
#pragma once

#include "mcpc/config/abi.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <unordered_map>

#include "mcpc/contact/contact_set.hpp"
#include "mcpc/control/whole_body_controller.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/motion/motion.hpp"
#include "mcpc/motion/reference_rules.hpp"
#include "mcpc/motion/to_contact.hpp"

namespace mcpc::sim {

/// A motion's controller settings (motion::ControllerSettings, the motion file's `controller`
/// key) applied to the pipeline's parameters: first the preset (kLadder: the ladder's centroidal
/// feedback and hand K_d, kWall: the wall's hand K_d, kDefault: nothing), then every gain the
/// motion gives explicitly. Nothing here looks at the motion's name.
inline void apply_controller_settings(const motion::ControllerSettings& s, ControllerParams& p) {
  using Preset = motion::ControllerSettings::Preset;
  const std::size_t hand = static_cast<std::size_t>(to_index(Limb::kLeftHand));
  if (s.preset == Preset::kLadder) {
    p.feedback = CentroidalFeedbackParams::ladder();
    p.damping.set_hand_contact_linear_kd(DampingControlParams::ladder().limbs[hand].contact.kd(0));
  } else if (s.preset == Preset::kWall) {
    p.damping.set_hand_contact_linear_kd(
        DampingControlParams::wall_walking().limbs[hand].contact.kd(0));
  }
  if (std::isfinite(s.hand_contact_kd)) p.damping.set_hand_contact_linear_kd(s.hand_contact_kd);
  for (int i = 0; i < 6; ++i) {
    const std::size_t k = static_cast<std::size_t>(i);
    if (std::isfinite(s.feedback_kp[k])) p.feedback.kp(i) = s.feedback_kp[k];
    if (std::isfinite(s.feedback_kd[k])) p.feedback.kd(i) = s.feedback_kd[k];
  }
}

/// How a limb with no target reaches its first contact and leaves its last one (full body only;
/// the centroidal plan does not see it). A limb that is free before a contact phase gets an
/// approach: from its rest pose (MotionInput::set_rest_pose, held in the body frame, below) to a
/// pre-contact pose `clearance` off the contact (along the surface normal, or for a bar from the
/// bar into the palm: z of the contact frame) over the first 3/4 of the window (turning to the
/// contact's orientation in the first half of it, away from the surface), then straight onto the
/// contact; all minimum-jerk. After a contact phase followed by nothing, the limb backs off by
/// `clearance` over retreat_time. A first contact closer to the motion's start than
/// approach_time starts ready: the limb is at its pre-contact pose from the start (the initial
/// posture of a run puts it there).
///
/// approach_time is 2 s (it was 1 s): the hand of scaffold_wall that goes to the right wall
/// turns half a turn about its arm (hanging, the palm faces the thigh; on the wall it faces
/// out), in 3/8 of the window. In 0.375 s the arm's reaction yawed the humanoid on the 25 deg
/// boards, where holding the body on the slope already takes tan 25 deg = 0.47 of mu = 0.6: the
/// soles chattered (0 <-> 3.8 kN between cycles) and slid, and the hand hit the wall early (fall
/// at 5.5 s). 1.25 s still falls (8.5 s), 1.5 s and 2 s pass.
///
/// A limb that has a contact somewhere in the motion is never left without a target: while it is
/// free (before its approach, after its retreat) it holds its rest pose, and after a retreat it
/// returns there over return_time (minimum jerk, the path arcing away from the surface it left by
/// `clearance` at mid-way). The rest pose is held in the body frame
/// (set_body_frame: the controller's desired CoM and base orientation), so a free hand moves with
/// the body and the IK's CoM task cannot use that arm to shift the CoM (the reference c^ref, the
/// earlier frame, jumps at every contact switch). With no target after the retreat, the released
/// left hand of scaffold_wall moved with the arm the CoM task used, the body shifted 5.5 cm
/// toward the wall over the left foot and the fingers touched the wall (6.6 s; 10.3 s with the
/// approach from the body frame, a sole off its board). Limbs without any contact (the hands of
/// a walk) keep no target.
struct LimbApproachParams {
  double approach_time = 2.0;  ///< approach window before the contact phase [s]
  double retreat_time = 0.4;   ///< back-off after a contact phase that no swing follows [s]
  double clearance = 0.08;     ///< pre-contact / back-off distance [m]
  double return_time = 0.6;    ///< from the back-off pose to the rest pose [s]
  bool hold_rest = true;       ///< false: a free limb has no target (the posture moves it)
};

/// Distribution weights of the contacts (contact::Contact::set_weight; not in the paper): a
/// hand carries what the feet cannot (base weight `hand`), and a contact that ends while the
/// motion goes on is unloaded before it is released: its weight ramps (log-linearly) to
/// `release` over the last release_time of its phase, and a new contact takes its load over
/// engage_time after touchdown (from `release` down to its base weight). Feet ramp only with
/// ramp_feet (the walks are tuned without it).
struct ContactWeightParams {
  double foot = 1.0;
  double hand = 10.0;
  double release = 1000.0;
  double release_time = 0.3;  ///< [s]
  double engage_time = 0.2;   ///< [s]
  bool ramp_feet = false;
};

class MotionInput {
 public:
  /// Keeps a reference to `motion` (must outlive this); converts its contacts (allocates).
  explicit MotionInput(const motion::Motion& motion)
      : motion_(&motion),
        timeline_(motion.make_timeline()),
        set_(kMaxLimbs),
        references_(timeline_) {
    for (int l = 0; l < kMaxLimbs; ++l) {
      for (const motion::LimbPhase& ph : motion.sequence.phases(l)) {
        if (ph.kind != motion::PhaseKind::kContact) continue;
        contacts_[&ph.contact] = to_contact(ph.contact, l);
        if (l < kNumStandardLimbs) has_contact_[static_cast<std::size_t>(l)] = true;
      }
    }
    input_.contacts = &set_;
  }
  MotionInput(const MotionInput&) = delete;
  MotionInput& operator=(const MotionInput&) = delete;

  /// C^d and the limb targets at time t [s]. noexcept, allocation-free.
  const WholeBodyInput& update(double t) noexcept {
    const motion::ContactSequence& seq = motion_->sequence;
    const motion::ContactSet active = seq.contacts_at(t);
    mask_ = active.mask;
    set_.clear();
    for (int i = 0; i < active.count; ++i) {
      const motion::ActiveContact& ac = active.contacts[static_cast<std::size_t>(i)];
      const auto it = contacts_.find(ac.spec);
      if (it == contacts_.end()) continue;
      set_.add(it->second);
      if (environment_motion_known_) {
        set_.set_pose(ac.limb, ac.pose.rotation, ac.pose.position);  // moving floors (Fig. 4E)
      }
      set_.set_weight(ac.limb, weight(ac.limb, t));
    }
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const motion::LimbTarget tg = seq.limb_target(l, t);
      WholeBodyLimbTarget& lt = input_.limbs[static_cast<std::size_t>(l)];
      lt.active = tg.kind != motion::PhaseKind::kFree;
      lt.position = tg.sample.pose.position;
      lt.rotation = tg.sample.pose.rotation;
      const motion::PhaseInfo info = seq.phase(l, t);
      lt.grasp = info.contact != nullptr && info.contact->kind == motion::ContactKind::kGrasp;
      lt.free_rotation = info.contact != nullptr && info.contact->free_rotation;
      if (!environment_motion_known_ && tg.kind == motion::PhaseKind::kContact) {
        lt.position = info.contact->pose.position;  // the nominal pose only
        lt.rotation = info.contact->pose.rotation;
      }
      if (!lt.active && rest_set_[static_cast<std::size_t>(l)]) approach_or_retreat(l, t, lt);
    }
    return input_;
  }

  /// Rest pose of limb l's end frame and grasp frame relative to the reference frame (origin
  /// c^ref, axes R(alpha^ref)): where an approach starts (LimbApproachParams). Without it a limb
  /// that is free has no target until its contact phase begins.
  void set_rest_pose(int l, const robot::Pose& end_in_reference,
                     const robot::Pose& grasp_in_reference) noexcept {
    if (l < 0 || l >= kNumStandardLimbs) return;
    const std::size_t li = static_cast<std::size_t>(l);
    rest_end_[li] = end_in_reference;
    rest_grasp_[li] = grasp_in_reference;
    rest_set_[li] = true;
  }
  /// The body frame in which rest poses are held (origin: CoM [m], axes: base orientation, both
  /// world), e.g. the controller's desired CoM and orientation of the last cycle; call before
  /// update(). Until it is set, the reference (c^ref, R(alpha^ref)) is used.
  void set_body_frame(const Vector3d& com, const Matrix3d& rotation) noexcept {
    body_com_ = com;
    body_rotation_ = rotation;
    body_frame_set_ = true;
  }
  void set_approach_params(const LimbApproachParams& p) noexcept { approach_ = p; }
  void set_weight_params(const ContactWeightParams& p) noexcept { weights_ = p; }
  const ContactWeightParams& weight_params() const noexcept { return weights_; }

  /// Distribution weight of limb l's contact at time t (ContactWeightParams).
  double weight(int l, double t) const noexcept {
    const bool hand = is_hand(l);
    const double base = hand ? weights_.hand : weights_.foot;
    if (!hand && !weights_.ramp_feet) return base;
    const motion::PhaseInfo info = motion_->sequence.phase(l, t);
    if (info.kind != motion::PhaseKind::kContact) return base;
    double s = 0.0;  // 0: base weight, 1: release weight
    if (std::isfinite(info.end) && weights_.release_time > 0.0) {
      s = std::max(s, (t - (info.end - weights_.release_time)) / weights_.release_time);
    }
    if (std::isfinite(info.start) && weights_.engage_time > 0.0) {
      s = std::max(s, 1.0 - (t - info.start) / weights_.engage_time);
    }
    s = s < 0.0 ? 0.0 : (s > 1.0 ? 1.0 : s);
    return base * std::pow(weights_.release / base, s);
  }
  /// Whether C^d and the contact targets follow the contacts' PeriodicMotion (true, the
  /// default) or stay at their nominal poses while the environment moves (false: the paper's
  /// Fig. 4E, where the controller knows only the nominal poses).
  void set_environment_motion_known(bool known) noexcept { environment_motion_known_ = known; }
  const LimbApproachParams& approach_params() const noexcept { return approach_; }

  const WholeBodyInput& input() const noexcept { return input_; }
  const contact::ContactSet& contacts() const noexcept { return set_; }
  unsigned contact_mask() const noexcept { return mask_; }  ///< bit l: limb l in C^d
  /// The planner's reference source (the motion's rules, Sec. V-B, V-C).
  const CentroidalReferenceSource& references() const noexcept { return references_; }
  const motion::ReferenceTimeline& timeline() const noexcept { return timeline_; }
  double start_time() const noexcept { return motion_->sequence.start_time(); }
  double end_time() const noexcept { return motion_->sequence.end_time(); }

 private:
  static double min_jerk(double tau) noexcept {
    tau = tau < 0.0 ? 0.0 : (tau > 1.0 ? 1.0 : tau);
    return tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
  }
  // Direction in which a limb backs off a contact: z of the contact frame, the surface normal
  // into the limb, or for a bar the direction from the bar into the palm (the humanoid's grasp
  // frame convention, WholeBodyLimbFrames::grasp).
  static Vector3d away(const robot::Pose& pose) noexcept { return pose.rotation.col(2); }

  void approach_or_retreat(int l, double t, WholeBodyLimbTarget& lt) const noexcept {
    const auto& phases = motion_->sequence.phases(l);
    const motion::LimbPhase* prev = nullptr;  // last contact phase that ended at or before t
    const motion::LimbPhase* next = nullptr;  // first contact phase that starts after t
    for (const motion::LimbPhase& p : phases) {
      if (p.kind != motion::PhaseKind::kContact) continue;
      if (p.end <= t) prev = &p;
      if (p.start > t && next == nullptr) next = &p;
    }
    const double retreat_end = prev != nullptr ? prev->end + approach_.retreat_time : -1e300;
    if (next != nullptr) {
      const double t_a = std::max(next->start - approach_.approach_time, retreat_end);
      if (t >= t_a && next->start > t_a) {
        const robot::Pose goal = next->contact.pose_at(next->start);
        const bool grasp = next->contact.kind == motion::ContactKind::kGrasp;
        const Vector3d pre = goal.position + approach_.clearance * away(goal);
        // A window cut by the start of the motion starts ready: the limb begins at its
        // pre-contact pose (the initial posture puts it there) instead of its rest pose.
        const bool ready = prev == nullptr && next->start - approach_.approach_time <=
                                                  motion_->sequence.start_time() + 1e-9;
        robot::Pose rest = rest_at(l, t, grasp);
        if (ready) rest = robot::Pose{goal.rotation, pre};
        const double t_p = t_a + 0.75 * (next->start - t_a);
        const double s1 = min_jerk((t - t_a) / (t_p - t_a));
        const double s2 = min_jerk((t - t_p) / (next->start - t_p));
        lt.active = true;
        lt.grasp = grasp;
        lt.free_rotation = next->contact.free_rotation;
        // The rotation is done in the first half of the reach, far from the contact, so the
        // hand does not sweep its edges into the surface while it turns.
        const double r1 = min_jerk(2.0 * (t - t_a) / (t_p - t_a));
        lt.rotation =
            rest.rotation * so3::exp(r1 * so3::log(rest.rotation.transpose() * goal.rotation));
        lt.position = t < t_p ? Vector3d((1.0 - s1) * rest.position + s1 * pre)
                              : Vector3d(pre + s2 * (goal.position - pre));
        return;
      }
    }
    if (prev != nullptr && t < retreat_end) {
      const robot::Pose from = prev->contact.pose_at(prev->end);
      lt.active = true;
      lt.grasp = prev->contact.kind == motion::ContactKind::kGrasp;
      lt.free_rotation = prev->contact.free_rotation;
      lt.rotation = from.rotation;
      lt.position = from.position + min_jerk((t - prev->end) / approach_.retreat_time) *
                                        approach_.clearance * away(from);
      return;
    }
    if (!approach_.hold_rest || !has_contact_[static_cast<std::size_t>(l)]) return;
    // Free: at the rest pose (in the body frame), reached from the back-off pose after a retreat.
    lt.active = true;
    lt.grasp = false;
    lt.free_rotation = false;
    const robot::Pose rest = rest_at(l, t, false);
    lt.rotation = rest.rotation;
    lt.position = rest.position;
    if (prev != nullptr && t < retreat_end + approach_.return_time) {
      const robot::Pose c = prev->contact.pose_at(prev->end);
      const bool grasp = prev->contact.kind == motion::ContactKind::kGrasp;
      // The back-off pose of the frame the retreat moved (the grasp frame for a bar), carried to
      // the end frame by the rest poses' offset between the two frames.
      robot::Pose from{c.rotation, c.position + approach_.clearance * away(c)};
      if (grasp) {
        const std::size_t li = static_cast<std::size_t>(l);
        const Matrix3d grasp_to_end = rest_grasp_[li].rotation.transpose() * rest_end_[li].rotation;
        from.position += from.rotation * (rest_grasp_[li].rotation.transpose() *
                                          (rest_end_[li].position - rest_grasp_[li].position));
        from.rotation = from.rotation * grasp_to_end;
      }
      // The path arcs away from the surface it left (by the clearance at mid-way): straight, the
      // hand that let go of a support at hip height swept its edge (hands_support_swing).
      const double s = min_jerk((t - retreat_end) / approach_.return_time);
      lt.position = (1.0 - s) * from.position + s * rest.position +
                    4.0 * s * (1.0 - s) * approach_.clearance * away(c);
      lt.rotation =
          from.rotation * so3::exp(s * so3::log(from.rotation.transpose() * rest.rotation));
    }
  }

  robot::Pose rest_at(int l, double t, bool grasp) const noexcept {
    Vector3d com;
    Matrix3d rot;
    if (body_frame_set_) {
      com = body_com_;
      rot = body_rotation_;
    } else {
      const CentroidalReference r = timeline_.sample(t);
      com = r.com;
      rot = so3::from_euler_zyx(r.euler);
    }
    const robot::Pose& rel =
        grasp ? rest_grasp_[static_cast<std::size_t>(l)] : rest_end_[static_cast<std::size_t>(l)];
    robot::Pose p;
    p.rotation = rot * rel.rotation;
    p.position = com + rot * rel.position;
    return p;
  }

  const motion::Motion* motion_;
  motion::ReferenceTimeline timeline_;
  LimbApproachParams approach_;
  ContactWeightParams weights_;
  std::array<robot::Pose, kNumStandardLimbs> rest_end_{}, rest_grasp_{};
  std::array<bool, kNumStandardLimbs> rest_set_{};
  std::array<bool, kNumStandardLimbs> has_contact_{};
  Vector3d body_com_ = Vector3d::Zero();
  Matrix3d body_rotation_ = Matrix3d::Identity();
  bool body_frame_set_ = false;
  bool environment_motion_known_ = true;
  std::unordered_map<const motion::ContactSpec*, contact::Contact> contacts_;
  contact::ContactSet set_;
  WholeBodyInput input_;
  motion::TimelineReference references_;
  unsigned mask_ = 0;
};

}  // namespace mcpc::sim
