// Conversion of DCM proportional-feedback gains to the linear gains of eq. (11), Appendix A:
//
//   K_PL = m omega^2 K_xi,   K_DL = m omega K_xi      (19)
//
// where omega = sqrt(g / h) is the LIPM natural frequency for a CoM height h. The appendix derives
// (19) for the horizontal axes of bipedal walking; the vertical gain is free (the same K_xi is a
// reasonable choice, which is what the paper's Table III roughly does).
#pragma once

#include "mcpc/config/abi.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "mcpc/math/types.hpp"
#include "mcpc/stabilizer/centroidal_feedback.hpp"

namespace mcpc {

/// LIPM natural frequency omega = sqrt(g / h) [1/s] for CoM height h [m] (g = 9.80665 unless
/// given). Throws std::invalid_argument unless h > 0 and g > 0.
inline double lipm_omega(double com_height, double gravity = kGravity) {
  if (!(com_height > 0.0) || !std::isfinite(com_height)) {
    throw std::invalid_argument("lipm_omega: com_height = " + std::to_string(com_height) +
                                " must be finite and > 0");
  }
  if (!(gravity > 0.0) || !std::isfinite(gravity)) {
    throw std::invalid_argument("lipm_omega: gravity = " + std::to_string(gravity) +
                                " must be finite and > 0");
  }
  return std::sqrt(gravity / com_height);
}

/// Linear gains of eq. (11b) from DCM gains.
struct LinearFeedbackGains {
  Vector3d kp = Vector3d::Zero();  ///< K_PL diagonal [N/m]
  Vector3d kd = Vector3d::Zero();  ///< K_DL diagonal [N s/m]
};

/// eq. (19): K_PL = m omega^2 K_xi, K_DL = m omega K_xi (per axis). mass [kg], omega [1/s],
/// k_xi [-] per axis (x, y, z). Throws std::invalid_argument for non-positive / non-finite input.
inline LinearFeedbackGains linear_gains_from_dcm(double mass, double omega, const Vector3d& k_xi) {
  if (!(mass > 0.0) || !std::isfinite(mass)) {
    throw std::invalid_argument("linear_gains_from_dcm: mass = " + std::to_string(mass) +
                                " must be finite and > 0");
  }
  if (!(omega > 0.0) || !std::isfinite(omega)) {
    throw std::invalid_argument("linear_gains_from_dcm: omega = " + std::to_string(omega) +
                                " must be finite and > 0");
  }
  for (int i = 0; i < 3; ++i) {
    if (!(k_xi[i] >= 0.0) || !std::isfinite(k_xi[i])) {
      throw std::invalid_argument("linear_gains_from_dcm: k_xi[" + std::to_string(i) +
                                  "] = " + std::to_string(k_xi[i]) + " must be finite and >= 0");
    }
  }
  LinearFeedbackGains g;
  g.kp = mass * omega * omega * k_xi;
  g.kd = mass * omega * k_xi;
  return g;
}

/// Feedback params whose linear part comes from eq. (19); the angular part is kept from `base`.
inline CentroidalFeedbackParams feedback_params_from_dcm(
    double mass, double omega, const Vector3d& k_xi, const CentroidalFeedbackParams& base = {}) {
  const LinearFeedbackGains g = linear_gains_from_dcm(mass, omega, k_xi);
  CentroidalFeedbackParams p = base;
  p.kp.head<3>() = g.kp;
  p.kd.head<3>() = g.kd;
  p.validate();
  return p;
}

}  // namespace mcpc
