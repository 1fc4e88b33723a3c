// Centroidal feedback control, eq. (11)-(12) of the paper (Sec. IV-A):
//
//   dw = [ K_PL (c^d - c^a) + K_DL (c-dot^d - c-dot^a)                 ]   (11b)
//        [ K_PA log(R^d R^a^T) + K_DA (alpha-dot^d - alpha-dot^a)       ]
//   w_bar^d = w_bar^p' + dw                                                (12)
//
// All quantities are in the world frame; dw = [force [N]; moment [N m]], the moment part about the
// CoM (it corrects the resultant moment n_bar = n - c x f of eq. 2b).
//
// The angular D term. The paper damps the ZYX Euler-angle rates alpha-dot (its planner works in
// Euler coordinates, eq. 7). That is the default here (AngularDamping::kEulerRates). The
// alternative kAngularVelocity uses the world angular velocities, K_DA (omega^d - omega^a). We
// think the latter is the better choice for large orientations: log(R^d R^a^T) is a rotation
// vector along physical world axes, and omega lives on the same axes, so P and D act about the
// same axes and the pair is a proper PD on SO(3); Euler rates are not along those axes (they
// differ from omega by K_Euler(alpha), Sec. V-F) and blow up at pitch = +-pi/2. For the paper's
// motions (small roll/pitch) both agree to first order. omega^d follows from the planner's
// (alpha^d, alpha-dot^d) via CentroidalState::from_euler.
#pragma once

#include "mcpc/config/abi.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "mcpc/config/params.hpp"
#include "mcpc/hal/centroidal_state.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/math/types.hpp"

namespace mcpc {

/// Which rate the angular D term of eq. (11b) uses.
enum class AngularDamping : int {
  kEulerRates = 0,       ///< K_DA (alpha-dot^d - alpha-dot^a), as in the paper
  kAngularVelocity = 1,  ///< K_DA (omega^d - omega^a), world frame
};

/// Gains of eq. (11). Defaults: Table III.
struct CentroidalFeedbackParams {
  /// K_P diagonal: [K_PL [N/m] x3; K_PA [N m/rad] x3].
  Vector6d kp = (Vector6d() << 2000.0, 2000.0, 2000.0, 0.0, 0.0, 0.0).finished();
  /// K_D diagonal: [K_DL [N s/m] x3; K_DA [N m s/rad] x3].
  Vector6d kd = (Vector6d() << 666.0, 666.0, 666.0, 0.0, 0.0, 0.0).finished();
  AngularDamping angular_damping = AngularDamping::kEulerRates;

  /// Table III (bipedal walking and every multi-contact motion except the ladder).
  static CentroidalFeedbackParams paper_default() noexcept { return {}; }

  /// Sec. V, vertical ladder: K_P = diag(3000 x3, 1000 x3), K_D = diag(1000 x3, 333 x3).
  static CentroidalFeedbackParams ladder() noexcept {
    CentroidalFeedbackParams p;
    p.kp << 3000.0, 3000.0, 3000.0, 1000.0, 1000.0, 1000.0;
    p.kd << 1000.0, 1000.0, 1000.0, 333.0, 333.0, 333.0;
    return p;
  }

  /// Gains must be finite and >= 0. Throws std::invalid_argument naming the field and value.
  void validate() const {
    // Mixed units per entry (see kp, kd): none in the message.
    param::all_non_negative("CentroidalFeedbackParams", "kp", kp);
    param::all_non_negative("CentroidalFeedbackParams", "kd", kd);
    if (angular_damping != AngularDamping::kEulerRates &&
        angular_damping != AngularDamping::kAngularVelocity) {
      param::fail_int("CentroidalFeedbackParams", "angular_damping",
                      static_cast<int>(angular_damping),
                      "an AngularDamping: kEulerRates (0) or kAngularVelocity (1)");
    }
  }
};

enum class FeedbackStatus : int {
  kOk = 0,
  kNonFiniteInput,  ///< some input was NaN/inf: dw = 0 and w_bar^d = w_bar^p' (if finite, else 0)
};

/// "ok", "non-finite input" ("unknown" otherwise).
constexpr const char* to_string(FeedbackStatus s) noexcept {
  switch (s) {
    case FeedbackStatus::kOk:
      return "ok";
    case FeedbackStatus::kNonFiniteInput:
      return "non-finite input";
  }
  return "unknown";
}

/// Input of one cycle of eq. (11)-(12). Only com, com_velocity, rotation and euler_rate (or
/// angular_velocity, see AngularDamping) of the two states are read.
struct CentroidalFeedbackInput {
  CentroidalState desired;  ///< r^d (from integrating the projected plan)
  CentroidalState actual;   ///< r^a (the state estimate)
  /// w_bar^p' of eq. (10), moment about the CoM [N; N m].
  Vector6d projected_resultant_wrench = Vector6d::Zero();
};

/// Output of one cycle of eq. (11)-(12).
struct CentroidalFeedbackOutput {
  FeedbackStatus status = FeedbackStatus::kOk;
  Vector6d delta_wrench = Vector6d::Zero();              ///< dw of eq. (11) [N; N m]
  Vector6d desired_resultant_wrench = Vector6d::Zero();  ///< w_bar^d of eq. (12) [N; N m]
  Vector3d orientation_error = Vector3d::Zero();         ///< log(R^d R^a^T) [rad], world
};

/// The name of CentroidalFeedbackOutput before 0.2 (per-cycle blocks return an XOutput now).
using CentroidalFeedbackResult [[deprecated("use CentroidalFeedbackOutput")]] =
    CentroidalFeedbackOutput;

/// The PD of eq. (11)-(12): stateless but for its last output.
class CentroidalFeedback {
 public:
  /// Throws std::invalid_argument for invalid params.
  explicit CentroidalFeedback(const CentroidalFeedbackParams& params = {}) : params_(params) {
    params_.validate();
  }

  /// One cycle of eq. (11)-(12); the output is also kept in output(). noexcept, no allocation.
  const CentroidalFeedbackOutput& update(const CentroidalFeedbackInput& in) noexcept {
    evaluate(in.desired, in.actual, in.projected_resultant_wrench, out_);
    return out_;
  }

  /// The output of the last update().
  const CentroidalFeedbackOutput& output() const noexcept { return out_; }

  /// eq. (11)-(12) before 0.2: the same as update({desired, actual, projected_resultant_wrench})
  /// but const (output() is not changed) and without copying the states into an input.
  [[deprecated("use update(const CentroidalFeedbackInput&)")]] CentroidalFeedbackOutput compute(
      const CentroidalState& desired, const CentroidalState& actual,
      const Vector6d& projected_resultant_wrench) const noexcept {
    CentroidalFeedbackOutput out;
    evaluate(desired, actual, projected_resultant_wrench, out);
    return out;
  }

  const CentroidalFeedbackParams& params() const noexcept { return params_; }

 private:
  void evaluate(const CentroidalState& desired, const CentroidalState& actual,
                const Vector6d& projected_resultant_wrench,
                CentroidalFeedbackOutput& out) const noexcept {
    out = CentroidalFeedbackOutput{};
    const bool use_omega = params_.angular_damping == AngularDamping::kAngularVelocity;
    const Vector3d& rate_d = use_omega ? desired.angular_velocity : desired.euler_rate;
    const Vector3d& rate_a = use_omega ? actual.angular_velocity : actual.euler_rate;
    if (!(desired.com.allFinite() && desired.com_velocity.allFinite() &&
          desired.rotation.allFinite() && rate_d.allFinite() && actual.com.allFinite() &&
          actual.com_velocity.allFinite() && actual.rotation.allFinite() && rate_a.allFinite() &&
          projected_resultant_wrench.allFinite())) {
      out.status = FeedbackStatus::kNonFiniteInput;
      if (projected_resultant_wrench.allFinite()) {
        out.desired_resultant_wrench = projected_resultant_wrench;
      }
      return;
    }
    out.orientation_error = so3::log(detail::mat3_mat3t(desired.rotation, actual.rotation));
    out.delta_wrench.head<3>() =
        params_.kp.head<3>().cwiseProduct(desired.com - actual.com) +
        params_.kd.head<3>().cwiseProduct(desired.com_velocity - actual.com_velocity);
    out.delta_wrench.tail<3>() = params_.kp.tail<3>().cwiseProduct(out.orientation_error) +
                                 params_.kd.tail<3>().cwiseProduct(rate_d - rate_a);
    out.desired_resultant_wrench = projected_resultant_wrench + out.delta_wrench;
  }

  CentroidalFeedbackParams params_;
  CentroidalFeedbackOutput out_;
};

}  // namespace mcpc
