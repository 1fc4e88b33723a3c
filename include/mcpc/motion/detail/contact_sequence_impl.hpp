#pragma once
#include "mcpc/motion/contact_sequence.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace mcpc::motion {
namespace detail {

constexpr double kInf = std::numeric_limits<double>::infinity();

[[noreturn]] MCPC_COLD MCPC_INLINE void reject(int limb, int index, double time,
                                               const std::string& what) {
  std::ostringstream os;
  os << "contact sequence: " << (limb >= 0 ? limb_name(limb) : "motion") << " at t = " << time
     << " s";
  if (index >= 0) os << " (phase " << index << ")";
  os << ": " << what;
  throw SequenceError(os.str(), limb, index, time);
}

MCPC_INLINE void check_limb(int limb) {
  if (limb < 0 || limb >= kMaxLimbs) {
    throw std::invalid_argument("ContactSequence: limb = " + std::to_string(limb) +
                                ": must be in [0, kMaxLimbs)");
  }
}

const std::vector<LimbPhase> kNoPhases;

}  // namespace detail
using namespace detail;

MCPC_INLINE void ContactSequence::add_contact_phase(int limb, double start, double end,
                                                    const ContactSpec& contact) {
  check_limb(limb);
  LimbPhase p;
  p.kind = PhaseKind::kContact;
  p.start = start;
  p.end = end;
  p.contact = contact;
  phases_[static_cast<size_t>(limb)].push_back(p);
  finalized_ = false;
}

MCPC_INLINE void ContactSequence::add_swing_phase(int limb, double start, double end,
                                                  const SwingParams& swing) {
  check_limb(limb);
  LimbPhase p;
  p.kind = PhaseKind::kSwing;
  p.start = start;
  p.end = end;
  p.swing = swing;
  phases_[static_cast<size_t>(limb)].push_back(p);
  finalized_ = false;
}

MCPC_INLINE void ContactSequence::finalize() {
  finalized_ = false;
  boundaries_.clear();
  start_time_ = kInf;
  end_time_ = -kInf;
  for (int l = 0; l < kMaxLimbs; ++l) {
    const auto& ph = phases_[static_cast<size_t>(l)];
    auto& sw = swings_[static_cast<size_t>(l)];
    sw.assign(ph.size(), SwingTrajectory());
    for (size_t i = 0; i < ph.size(); ++i) {
      const LimbPhase& p = ph[i];
      const int ii = static_cast<int>(i);
      if (!std::isfinite(p.start) || !std::isfinite(p.end)) {
        reject(l, ii, p.start, "phase times must be finite");
      }
      if (!(p.end > p.start)) {
        std::ostringstream os;
        os << "time goes backwards: phase ends at " << p.end << " s, not after its start";
        reject(l, ii, p.start, os.str());
      }
      if (i > 0 && p.start < ph[i - 1].end) {
        std::ostringstream os;
        os << "overlaps the previous phase, which ends at " << ph[i - 1].end << " s";
        reject(l, ii, p.start, os.str());
      }
      if (p.kind == PhaseKind::kContact) {
        try {
          p.contact.validate();
        } catch (const std::invalid_argument& e) {
          reject(l, ii, p.start, e.what());
        }
      } else {
        if (i + 1 >= ph.size() || ph[i + 1].kind != PhaseKind::kContact ||
            ph[i + 1].start != p.end) {
          reject(l, ii, p.end, "swing without a target: no contact phase starts when it ends");
        }
        if (i == 0 || ph[i - 1].kind != PhaseKind::kContact || ph[i - 1].end != p.start) {
          reject(l, ii, p.start, "swing without a source: no contact phase ends when it starts");
        }
        try {
          const ContactSpec& from = ph[i - 1].contact;
          const ContactSpec& to = ph[i + 1].contact;
          sw[i] =
              SwingTrajectory(from.pose_at(p.start), to.pose_at(p.end), p.start, p.end, p.swing);
        } catch (const std::invalid_argument& e) {
          reject(l, ii, p.start, e.what());
        }
      }
      boundaries_.push_back(p.start);
      boundaries_.push_back(p.end);
      start_time_ = std::min(start_time_, p.start);
      end_time_ = std::max(end_time_, p.end);
    }
  }
  if (boundaries_.empty()) reject(-1, -1, 0.0, "empty: no phase at all");
  std::sort(boundaries_.begin(), boundaries_.end());
  boundaries_.erase(std::unique(boundaries_.begin(), boundaries_.end()), boundaries_.end());
  // Support: every elementary interval between boundaries has a contact (its mid point).
  finalized_ = true;
  for (size_t i = 0; i + 1 < boundaries_.size(); ++i) {
    const double mid = 0.5 * (boundaries_[i] + boundaries_[i + 1]);
    if (contacts_at(mid).count == 0) {
      finalized_ = false;
      std::ostringstream os;
      os << "no limb is in contact from " << boundaries_[i] << " s to " << boundaries_[i + 1]
         << " s, but the motion claims support over [" << start_time_ << ", " << end_time_ << "] s";
      reject(-1, -1, boundaries_[i], os.str());
    }
  }
}

MCPC_INLINE int ContactSequence::find_phase(int limb, double t) const noexcept {
  if (!finalized_ || limb < 0 || limb >= kMaxLimbs) return -1;
  const auto& ph = phases_[static_cast<size_t>(limb)];
  if (ph.empty()) return -1;
  // Last phase with start <= t.
  auto it = std::upper_bound(ph.begin(), ph.end(), t,
                             [](double v, const LimbPhase& p) { return v < p.start; });
  if (it == ph.begin()) {
    // Before the first phase: held only if it is a contact starting at the motion's start.
    const LimbPhase& f = ph.front();
    return (f.kind == PhaseKind::kContact && f.start == start_time_) ? 0 : -1;
  }
  const int i = static_cast<int>(it - ph.begin()) - 1;
  const LimbPhase& p = ph[static_cast<size_t>(i)];
  if (t < p.end) return i;
  if (p.kind == PhaseKind::kContact && p.end == end_time_ && i + 1 == static_cast<int>(ph.size())) {
    return i;  // held after the motion
  }
  return -1;
}

MCPC_INLINE PhaseInfo ContactSequence::phase(int limb, double t) const noexcept {
  PhaseInfo info;
  const int i = find_phase(limb, t);
  if (i < 0) return info;
  const auto& ph = phases_[static_cast<size_t>(limb)];
  const LimbPhase& p = ph[static_cast<size_t>(i)];
  info.kind = p.kind;
  info.index = i;
  info.start =
      (i == 0 && p.kind == PhaseKind::kContact && p.start == start_time_) ? -kInf : p.start;
  info.end =
      (i + 1 == static_cast<int>(ph.size()) && p.kind == PhaseKind::kContact && p.end == end_time_)
          ? kInf
          : p.end;
  if (p.kind == PhaseKind::kContact) {
    info.contact = &p.contact;
  } else {
    info.contact = &ph[static_cast<size_t>(i) + 1].contact;
    info.previous = &ph[static_cast<size_t>(i) - 1].contact;
    const double r = (t - p.start) / (p.end - p.start);
    info.progress = r < 0.0 ? 0.0 : (r > 1.0 ? 1.0 : r);
  }
  return info;
}

MCPC_INLINE const ContactSpec* ContactSequence::next_contact(int limb, double t) const noexcept {
  if (!finalized_ || limb < 0 || limb >= kMaxLimbs) return nullptr;
  for (const LimbPhase& p : phases_[static_cast<size_t>(limb)]) {
    if (p.kind == PhaseKind::kContact && p.start > t) return &p.contact;
  }
  return nullptr;
}

MCPC_INLINE double ContactSequence::next_contact_time(int limb, double t) const noexcept {
  if (!finalized_ || limb < 0 || limb >= kMaxLimbs) return kInf;
  for (const LimbPhase& p : phases_[static_cast<size_t>(limb)]) {
    if (p.kind == PhaseKind::kContact && p.start > t) return p.start;
  }
  return kInf;
}

MCPC_INLINE ContactSet ContactSequence::contacts_at(double t) const noexcept {
  ContactSet set;
  for (int l = 0; l < kMaxLimbs; ++l) {
    const int i = find_phase(l, t);
    if (i < 0) continue;
    const LimbPhase& p = phases_[static_cast<size_t>(l)][static_cast<size_t>(i)];
    if (p.kind != PhaseKind::kContact) continue;
    ActiveContact& a = set.contacts[static_cast<size_t>(set.count++)];
    a.limb = l;
    a.spec = &p.contact;
    a.pose = p.contact.pose_at(t);
    set.mask |= 1u << l;
  }
  return set;
}

MCPC_INLINE LimbTarget ContactSequence::limb_target(int limb, double t) const noexcept {
  LimbTarget out;
  const int i = find_phase(limb, t);
  if (i < 0) return out;
  const LimbPhase& p = phases_[static_cast<size_t>(limb)][static_cast<size_t>(i)];
  out.kind = p.kind;
  if (p.kind == PhaseKind::kContact) {
    out.sample.pose = p.contact.pose_at(t);
    const Vector6d v = p.contact.velocity_at(t);
    out.sample.linear_velocity = v.head<3>();
    out.sample.angular_velocity = v.tail<3>();
  } else {
    out.sample = swings_[static_cast<size_t>(limb)][static_cast<size_t>(i)].evaluate(t);
  }
  return out;
}

MCPC_INLINE double ContactSequence::next_switch_time(double t) const noexcept {
  auto it = std::upper_bound(boundaries_.begin(), boundaries_.end(), t);
  return it == boundaries_.end() ? kInf : *it;
}

MCPC_INLINE const std::vector<LimbPhase>& ContactSequence::phases(int limb) const noexcept {
  if (limb < 0 || limb >= kMaxLimbs) return kNoPhases;
  return phases_[static_cast<size_t>(limb)];
}

MCPC_INLINE std::vector<double> ContactSequence::switch_times() const { return boundaries_; }

MCPC_INLINE const SwingTrajectory* ContactSequence::swing_trajectory(int limb,
                                                                     int index) const noexcept {
  if (!finalized_ || limb < 0 || limb >= kMaxLimbs || index < 0) return nullptr;
  const auto& ph = phases_[static_cast<size_t>(limb)];
  if (index >= static_cast<int>(ph.size())) return nullptr;
  if (ph[static_cast<size_t>(index)].kind != PhaseKind::kSwing) return nullptr;
  return &swings_[static_cast<size_t>(limb)][static_cast<size_t>(index)];
}

}  // namespace mcpc::motion
