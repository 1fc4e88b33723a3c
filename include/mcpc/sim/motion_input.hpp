// A motion (contact sequence + reference rules) as the per-cycle input of the controllers: C^d(t)
// as a contact::ContactSet, the limb targets p^d, R^d (contact poses, swing samples, or none), and
// the reference source of the preview planner. Every contact is converted once at construction;
// update(t) is noexcept and allocates nothing, so it can run in the control loop.
#pragma once

#include "mcpc/abi.hpp"

#include <unordered_map>

#include "mcpc/contact/contact_set.hpp"
#include "mcpc/motion/motion_file.hpp"
#include "mcpc/sim/scenario_simulation.hpp"
#include "mcpc/whole_body_controller.hpp"

namespace mcpc::sim {

class MotionInput {
 public:
  /// Keeps a reference to `motion` (must outlive this); converts its contacts (allocates).
  explicit MotionInput(const motion::Motion& motion)
      : motion_(&motion), timeline_(motion.make_timeline()), set_(kMaxLimbs) {
    for (int l = 0; l < kMaxLimbs; ++l) {
      for (const motion::LimbPhase& ph : motion.sequence.phases(l)) {
        if (ph.kind == motion::PhaseKind::kContact)
          contacts_[&ph.contact] = to_contact(ph.contact, l);
      }
    }
    references_.timeline = &timeline_;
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
      set_.set_pose(ac.limb, ac.pose.rotation, ac.pose.position);  // moving floors (Fig. 4E)
    }
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const motion::LimbTarget tg = seq.limb_target(l, t);
      WholeBodyLimbTarget& lt = input_.limbs[static_cast<std::size_t>(l)];
      lt.active = tg.kind != motion::PhaseKind::kFree;
      lt.position = tg.sample.pose.position;
      lt.rotation = tg.sample.pose.rotation;
    }
    return input_;
  }

  const WholeBodyInput& input() const noexcept { return input_; }
  const contact::ContactSet& contacts() const noexcept { return set_; }
  unsigned contact_mask() const noexcept { return mask_; }  ///< bit l: limb l in C^d
  /// The planner's reference source (the motion's rules, Sec. V-B, V-C).
  const CentroidalReferenceSource& references() const noexcept { return references_; }
  const motion::ReferenceTimeline& timeline() const noexcept { return timeline_; }
  double start_time() const noexcept { return motion_->sequence.start_time(); }
  double end_time() const noexcept { return motion_->sequence.end_time(); }

 private:
  struct Reference final : CentroidalReferenceSource {
    const motion::ReferenceTimeline* timeline = nullptr;
    CentroidalReference reference(double t) const noexcept override { return timeline->sample(t); }
  };
  const motion::Motion* motion_;
  motion::ReferenceTimeline timeline_;
  std::unordered_map<const motion::ContactSpec*, contact::Contact> contacts_;
  contact::ContactSet set_;
  WholeBodyInput input_;
  Reference references_;
  unsigned mask_ = 0;
};

}  // namespace mcpc::sim
