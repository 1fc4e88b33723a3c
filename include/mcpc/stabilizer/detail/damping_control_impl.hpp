// Damping control of the limb ends, eq. (15)-(16). See include/mcpc/stabilizer/damping_control.hpp.
#pragma once
#include "mcpc/stabilizer/damping_control.hpp"

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "mcpc/config/params.hpp"
#include "mcpc/math/so3.hpp"

namespace mcpc {

namespace detail {

MCPC_INLINE Vector3d clamp_norm(const Vector3d& v, double max_norm) noexcept {
  const double n = v.norm();
  return n > max_norm ? Vector3d(v * (max_norm / n)) : v;
}

// Everything but the rotation, which is_rotation() checks (false for a non-finite matrix too).
MCPC_INLINE bool finite_input(const DampingLimbInput& l) noexcept {
  return l.desired_position.allFinite() && l.measured_wrench.allFinite() &&
         l.desired_wrench.allFinite();
}

MCPC_INLINE void write_pose(const DampingLimbInput& in, const Vector6d& dr,
                            DampingLimbOutput& out) noexcept {
  out.displacement = dr;
  out.displacement_world.head<3>() = mat3_vec(in.desired_rotation, dr.data());
  out.displacement_world.tail<3>() = mat3_vec(in.desired_rotation, dr.data() + 3);
  out.compliance_position = in.desired_position + out.displacement_world.head<3>();
  out.compliance_rotation = mat3_mat3(in.desired_rotation, so3::exp(dr.tail<3>()));
}

}  // namespace detail
using namespace detail;

MCPC_COLD MCPC_INLINE void DampingGains::validate(const char* field) const {
  // Mixed units per entry ([N s/m] x3, [N m s/rad] x3 for kd): none in the message.
  param::all_positive(field, "kd", kd);
  param::all_non_negative(field, "ks", ks);
  param::all_non_negative(field, "kf", kf);
}

MCPC_COLD MCPC_INLINE void DampingControlParams::validate() const {
  constexpr const char* kOwner = "DampingControlParams";
  param::int_in(kOwner, "num_limbs", num_limbs, 0, kMaxLimbs);
  for (int i = 0; i < num_limbs; ++i) {
    const std::string base = "DampingControlParams.limbs[" + std::to_string(i) + "]";
    limbs[static_cast<std::size_t>(i)].contact.validate((base + ".contact").c_str());
    limbs[static_cast<std::size_t>(i)].non_contact.validate((base + ".non_contact").c_str());
  }
  // > 0, +inf allowed (no limit).
  param::above_zero(kOwner, "max_linear_displacement", max_linear_displacement, "m");
  param::above_zero(kOwner, "max_angular_displacement", max_angular_displacement, "rad");
}

MCPC_INLINE DampingControl::DampingControl(const DampingControlParams& params) : params_(params) {
  params_.validate();
  for (Matrix3d& r : checked_rotation_)
    r.setConstant(std::numeric_limits<double>::quiet_NaN());
  reset();
}

MCPC_INLINE bool DampingControl::rotation_ok(int limb, const Matrix3d& r) noexcept {
  Matrix3d& last = checked_rotation_[static_cast<std::size_t>(limb)];
  if (r == last) return true;  // never true while `last` is NaN
  if (!so3::is_rotation(r)) return false;
  last = r;
  return true;
}

MCPC_INLINE void DampingControl::reset() noexcept {
  for (Vector6d& d : displacement_)
    d.setZero();
}

MCPC_INLINE DampingGains DampingControl::effective_gains(int limb, bool in_contact,
                                                         int num_contacts) const noexcept {
  const DampingLimbParams& p = params_.limbs[static_cast<std::size_t>(limb)];
  if (!in_contact) return p.non_contact;
  DampingGains g = p.contact;
  if (params_.single_contact_rule && num_contacts == 1) {
    g.kd.head<3>() = p.non_contact.kd.head<3>();
    g.ks.head<3>() = p.non_contact.ks.head<3>();
    g.kf.head<3>() = p.non_contact.kf.head<3>();
  }
  return g;
}

MCPC_INLINE const DampingOutput& DampingControl::update(const DampingInput& in) noexcept {
  DampingOutput& out = out_;
  const int n = params_.num_limbs;
  out.status = DampingStatus::kOk;
  out.failed_limb = -1;
  out.num_contacts = 0;
  int bad_rotation = -1;
  std::array<bool, kMaxLimbs> pose_ok{};  // desired pose finite and R^d a rotation
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const DampingLimbInput& li = in.limbs[k];
    if (li.in_contact) ++out.num_contacts;
    const bool rotation_ok = this->rotation_ok(i, li.desired_rotation);
    if (out.failed_limb < 0 &&
        (!finite_input(li) || !(rotation_ok || li.desired_rotation.allFinite()))) {
      out.failed_limb = i;
    }
    if (bad_rotation < 0 && !rotation_ok) bad_rotation = i;
    pose_ok[k] = rotation_ok && li.desired_position.allFinite();
  }
  if (!std::isfinite(in.dt) || !(in.dt > 0.0)) {
    out.status = DampingStatus::kInvalidTimeStep;
  } else if (out.failed_limb >= 0) {
    out.status = DampingStatus::kNonFiniteInput;
  } else if (bad_rotation >= 0) {
    out.status = DampingStatus::kInvalidRotation;
    out.failed_limb = bad_rotation;
  }

  // eq. (16) for every limb into `next`; committed only if every result is finite, so a finite
  // but overflowing input (a wrench error of 1e300) cannot leave a NaN displacement behind.
  std::array<Vector6d, kMaxLimbs> next;
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const DampingLimbInput& li = in.limbs[k];
    DampingLimbOutput& lo = out.limbs[k];
    lo.gains = effective_gains(i, li.in_contact, out.num_contacts);
    const Vector6d& dr = displacement_[k];
    next[k] = dr;
    if (out.status != DampingStatus::kOk) continue;
    const DampingGains& g = lo.gains;
    // dr-dot = -K_s/K_d dr + K_f/K_d (w^a - w^d), element-wise (eq. 16).
    const Vector6d rate =
        (-g.ks.cwiseProduct(dr) + g.kf.cwiseProduct(li.measured_wrench - li.desired_wrench))
            .cwiseQuotient(g.kd);
    // (16a)
    next[k].head<3>() =
        clamp_norm(dr.head<3>() + in.dt * rate.head<3>(), params_.max_linear_displacement);
    // (16b): compose the increment on the left of the current displacement rotation.
    const Matrix3d composed = mat3_mat3(so3::exp(in.dt * rate.tail<3>()), so3::exp(dr.tail<3>()));
    next[k].tail<3>() = clamp_norm(so3::log(composed), params_.max_angular_displacement);
    if (!((next[k].array() * 0.0).sum() == 0.0)) {  // x * 0 is NaN exactly for non-finite x
      out.status = DampingStatus::kNonFiniteResult;
      out.failed_limb = i;
    }
  }
  for (int i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (out.status == DampingStatus::kOk) displacement_[k] = next[k];
    if (pose_ok[k]) write_pose(in.limbs[k], displacement_[k], out.limbs[k]);
  }
  return out;
}

}  // namespace mcpc
