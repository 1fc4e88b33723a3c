#pragma once
#include "mcpc/motion/swing_trajectory.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "mcpc/config/params.hpp"
#include "mcpc/math/so3.hpp"

namespace mcpc::motion {

// Bezier mid point: B(1/2) = (b0 + 3 b1 + 3 b2 + b3) / 8; with b1 = b0 + d n, b2 = b3 + d n
// and coplanar b0, b3 the offset along n is 6 d / 8 = 0.75 d.
constexpr double kApexRatio = 0.75;

MCPC_COLD MCPC_INLINE void SwingParams::validate() const {
  param::non_negative("SwingParams", "height", height, "m");
  param::all_finite("SwingParams", "mid_offset", mid_offset, "m");
}

MCPC_INLINE SwingTrajectory::SwingTrajectory(const robot::Pose& start, const robot::Pose& target,
                                             double t_start, double t_end,
                                             const SwingParams& params)
    : start_(start), target_(target), t_start_(t_start), t_end_(t_end) {
  params.validate();
  if (!(t_end > t_start) || !std::isfinite(t_start) || !std::isfinite(t_end)) {
    std::ostringstream os;
    os << "SwingTrajectory: t_end = " << t_end << " must be after t_start = " << t_start;
    throw std::invalid_argument(os.str());
  }
  const double d = params.height / kApexRatio;
  b1_ = start.position + d * start.rotation.col(2) + params.mid_offset;
  b2_ = target.position + d * target.rotation.col(2) + params.mid_offset;
  rot_log_ = so3::log(start.rotation.transpose() * target.rotation);
}

namespace detail {

struct Scaling {
  double s, ds, dds;  // s, ds/dt, d2s/dt2
};

MCPC_INLINE Scaling min_jerk(double t, double t0, double t1) noexcept {
  const double dur = t1 - t0;
  double tau = (t - t0) / dur;
  tau = tau < 0.0 ? 0.0 : (tau > 1.0 ? 1.0 : tau);
  const double t2 = tau * tau, t3 = t2 * tau;
  Scaling sc;
  sc.s = t3 * (10.0 - 15.0 * tau + 6.0 * t2);
  sc.ds = 30.0 * t2 * (1.0 - 2.0 * tau + t2) / dur;                  // 30 tau^2 (1 - tau)^2
  sc.dds = 60.0 * tau * (1.0 - 3.0 * tau + 2.0 * t2) / (dur * dur);  // 60 tau (1-tau)(1-2tau)
  return sc;
}

}  // namespace detail
using namespace detail;

MCPC_INLINE robot::Pose SwingTrajectory::pose_at(double t) const noexcept {
  const Scaling sc = min_jerk(t, t_start_, t_end_);
  const double s = sc.s, u = 1.0 - s;
  robot::Pose out;
  out.position = (u * u * u) * start_.position + (3.0 * u * u * s) * b1_ + (3.0 * u * s * s) * b2_ +
                 (s * s * s) * target_.position;
  out.rotation = start_.rotation * so3::exp(s * rot_log_);
  return out;
}

MCPC_INLINE SwingSample SwingTrajectory::evaluate(double t) const noexcept {
  const Scaling sc = min_jerk(t, t_start_, t_end_);
  const double s = sc.s, u = 1.0 - s;
  SwingSample out;
  out.pose.position = (u * u * u) * start_.position + (3.0 * u * u * s) * b1_ +
                      (3.0 * u * s * s) * b2_ + (s * s * s) * target_.position;
  out.pose.rotation = start_.rotation * so3::exp(s * rot_log_);
  // dB/ds and d2B/ds2 of the cubic Bezier.
  const Vector3d d1 = 3.0 * (u * u) * (b1_ - start_.position) + 6.0 * (u * s) * (b2_ - b1_) +
                      3.0 * (s * s) * (target_.position - b2_);
  const Vector3d d2 = 6.0 * u * (b2_ - 2.0 * b1_ + start_.position) +
                      6.0 * s * (target_.position - 2.0 * b2_ + b1_);
  out.linear_velocity = d1 * sc.ds;
  out.linear_acceleration = d2 * (sc.ds * sc.ds) + d1 * sc.dds;
  // R = R0 exp(s phi): body angular velocity phi s', world R phi s' = R0 phi s'.
  out.angular_velocity = start_.rotation * rot_log_ * sc.ds;
  return out;
}

}  // namespace mcpc::motion
