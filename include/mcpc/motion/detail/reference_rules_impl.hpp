#pragma once
#include "mcpc/motion/reference_rules.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "mcpc/config/params.hpp"

namespace mcpc::motion {
MCPC_COLD MCPC_INLINE void ReferenceRuleParams::validate() const {
  constexpr const char* kOwner = "ReferenceRuleParams";
  param::finite(kOwner, "vertical_offset", vertical_offset, "m");
  param::finite(kOwner, "inward_offset", inward_offset, "m");
  param::all_finite(kOwner, "ladder_centre", ladder_centre, "m");
  param::all_finite(kOwner, "ladder_forward", ladder_forward);
  if (ladder_forward.norm() < 1e-9) {
    param::fail(kOwner, "ladder_forward.norm()", ladder_forward.norm(), "a nonzero direction");
  }
  param::finite(kOwner, "ladder_behind", ladder_behind, "m");
  param::finite(kOwner, "ladder_forward_offset", ladder_forward_offset, "m");
  for (size_t i = 0; i < euler_keyframes.size(); ++i) {
    const EulerKeyframe& k = euler_keyframes[i];
    const std::string at = "euler_keyframes[" + std::to_string(i) + "]";
    if (!std::isfinite(k.time)) param::fail(kOwner, (at + ".time").c_str(), k.time, "finite", "s");
    if (!k.euler.allFinite()) param::all_finite(kOwner, (at + ".euler").c_str(), k.euler, "rad");
    if (i > 0 && !(k.time > euler_keyframes[i - 1].time)) {
      param::fail(
          kOwner, (at + ".time").c_str(), k.time,
          "> the previous keyframe's time " + param::format_value(euler_keyframes[i - 1].time),
          "s");
    }
  }
}

MCPC_INLINE bool ReferenceTimeline::com_rule(const ContactSet& contacts,
                                             const ReferenceRuleParams& params, bool hand_swinging,
                                             Vector3d& com) noexcept {
  if (contacts.count == 0) return false;
  int n_feet = 0;
  Vector3d feet = Vector3d::Zero();
  Vector3d all = Vector3d::Zero();
  int single_foot = -1;
  const ContactSpec* single_spec = nullptr;
  for (int i = 0; i < contacts.count; ++i) {
    const ActiveContact& a = contacts.contacts[static_cast<size_t>(i)];
    const Vector3d c = a.spec->nominal_centre();
    all += c;
    if (is_foot(a.limb)) {
      feet += c;
      ++n_feet;
      single_foot = a.limb;
      single_spec = a.spec;
    }
  }
  const Vector3d centre = n_feet > 0 ? Vector3d(feet / n_feet) : Vector3d(all / contacts.count);
  com.z() = centre.z() + params.vertical_offset;
  switch (params.horizontal) {
    case HorizontalRule::kSupportCentre:
      com.head<2>() = centre.head<2>();
      break;
    case HorizontalRule::kHandrailInward: {
      com.head<2>() = centre.head<2>();
      if (n_feet == 1) {
        Eigen::Vector2d lateral = single_spec->pose.rotation.col(1).head<2>();  // foot's left
        const double len = lateral.norm();
        if (len > 1e-9) {
          lateral /= len;
          const double sign = single_foot == to_index(Limb::kLeftFoot) ? -1.0 : 1.0;
          com.head<2>() += sign * params.inward_offset * lateral;
        }
      }
      break;
    }
    case HorizontalRule::kLadder: {
      const Eigen::Vector2d fwd = params.ladder_forward.normalized();
      double along = -params.ladder_behind;
      if (!params.ladder_offset_on_hand_swing_only || hand_swinging) {
        along += params.ladder_forward_offset;
      }
      com.head<2>() = params.ladder_centre + along * fwd;
      break;
    }
  }
  return true;
}

MCPC_INLINE ReferenceTimeline::ReferenceTimeline(const ContactSequence& sequence,
                                                 const ReferenceRuleParams& params)
    : params_(params) {
  params_.validate();
  if (!sequence.finalized()) {
    throw std::invalid_argument("ReferenceTimeline: the contact sequence is not finalized");
  }
  const std::vector<double> b = sequence.switch_times();
  starts_.push_back(-std::numeric_limits<double>::infinity());
  starts_.insert(starts_.end(), b.begin(), b.end());
  coms_.assign(starts_.size(), Vector3d::Zero());
  std::vector<bool> ok(starts_.size(), false);
  for (size_t k = 0; k < starts_.size(); ++k) {
    double t;
    if (k == 0) {
      t = b.front() - 1.0;
    } else if (k + 1 == starts_.size()) {
      t = b.back() + 1.0;
    } else {
      t = 0.5 * (starts_[k] + starts_[k + 1]);
    }
    bool hand_swinging = false;
    for (int l = 0; l < kMaxLimbs; ++l) {
      if (is_hand(l) && sequence.phase(l, t).kind == PhaseKind::kSwing) hand_swinging = true;
    }
    const ContactSet set = sequence.contacts_at(t);
    ok[k] = com_rule(set, params_, hand_swinging, coms_[k]);
    // No foot in contact (both feet swinging, Fig. 4D; the cartwheel, Fig. 8): the paper's
    // vertical rule (offset over the mean foot contact height) is undefined; hold the height.
    const bool foot_contact =
        set.has(to_index(Limb::kLeftFoot)) || set.has(to_index(Limb::kRightFoot));
    if (ok[k] && !foot_contact && k > 0 && ok[k - 1]) coms_[k].z() = coms_[k - 1].z();
  }
  // Yaw of the feet in contact: circular mean of their headings, unwrapped, held without feet.
  yaws_.assign(starts_.size(), 0.0);
  std::vector<bool> has_yaw(starts_.size(), false);
  for (size_t k = 0; k < starts_.size(); ++k) {
    double t;
    if (k == 0) {
      t = b.front() - 1.0;
    } else if (k + 1 == starts_.size()) {
      t = b.back() + 1.0;
    } else {
      t = 0.5 * (starts_[k] + starts_[k + 1]);
    }
    const ContactSet set = sequence.contacts_at(t);
    Eigen::Vector2d heading = Eigen::Vector2d::Zero();
    for (int i = 0; i < set.count; ++i) {
      const ActiveContact& a = set.contacts[static_cast<size_t>(i)];
      if (!is_foot(a.limb)) continue;
      const Eigen::Vector2d x = a.spec->pose.rotation.col(0).head<2>();
      if (x.norm() > 1e-6) heading += x.normalized();
    }
    const double previous = k > 0 ? yaws_[k - 1] : 0.0;
    if (heading.norm() > 1e-6) {
      const double yaw = std::atan2(heading.y(), heading.x());
      yaws_[k] = previous + std::remainder(yaw - previous, 2.0 * M_PI);
      has_yaw[k] = true;
    } else {
      yaws_[k] = previous;
    }
  }
  // Leading segments without feet take the first foot heading.
  for (size_t k = has_yaw.size(); k-- > 1;) {
    if (!has_yaw[k - 1] && has_yaw[k]) {
      yaws_[k - 1] = yaws_[k];
      has_yaw[k - 1] = true;
    }
  }
  // Segments without contacts (only possible outside the motion) copy their neighbour.
  for (size_t k = 1; k < coms_.size(); ++k) {
    if (!ok[k] && ok[k - 1]) {
      coms_[k] = coms_[k - 1];
      ok[k] = true;
    }
  }
  for (size_t k = coms_.size() - 1; k > 0; --k) {
    if (!ok[k - 1] && ok[k]) {
      coms_[k - 1] = coms_[k];
      ok[k - 1] = true;
    }
  }
}

MCPC_INLINE CentroidalReference ReferenceTimeline::sample(double t) const noexcept {
  CentroidalReference ref;
  if (!starts_.empty()) {
    auto it = std::upper_bound(starts_.begin(), starts_.end(), t);
    const size_t k = it == starts_.begin() ? 0 : static_cast<size_t>(it - starts_.begin()) - 1;
    ref.com = coms_[k];
    if (params_.euler_keyframes.empty() && params_.yaw_from_feet) ref.euler.z() = yaws_[k];
  }
  const auto& kf = params_.euler_keyframes;
  if (!kf.empty()) {
    if (t <= kf.front().time) {
      ref.euler = kf.front().euler;
    } else if (t >= kf.back().time) {
      ref.euler = kf.back().euler;
    } else {
      auto it = std::upper_bound(kf.begin(), kf.end(), t,
                                 [](double v, const EulerKeyframe& e) { return v < e.time; });
      const EulerKeyframe& b = *it;
      const EulerKeyframe& a = *(it - 1);
      const double r = (t - a.time) / (b.time - a.time);
      ref.euler = (1.0 - r) * a.euler + r * b.euler;
    }
  }
  return ref;
}

}  // namespace mcpc::motion
