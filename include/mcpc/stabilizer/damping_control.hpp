// Damping control of the limb ends, eq. (15)-(16) of the paper (Sec. IV-C):
//
//   K_d dr-dot + K_s dr = K_f (w^a - w^d)                                           (15)
//   dr_L[k+1] = dr_L[k] + dt dr-dot_L[k]                                             (16a)
//   dr_A[k+1] = log( exp(dt dr-dot_A[k] x) exp(dr_A[k] x) )                          (16b)
//   dr-dot[k] = -K_s/K_d dr[k] + K_f/K_d (w^a[k] - w^d[k])   (element-wise)
//
// Frames (a choice the paper leaves implicit). The diagonal gains of Table II single out the 6th
// axis (K_s = 2000 and K_f = 0 only there): that is the rotation about the contact normal, which is
// the z axis of the limb-end/contact frame (Fig. 2, Fig. 5 show contact forces in each limb-end
// frame). So the gains are diagonal in the limb-end frame at the desired pose, and:
//   * w^a and w^d are given in the limb-end frame at the desired pose (R^d), moment about the
//     limb-end origin p^d, as [force; moment]. F/T readings become this via ft_to_limb_frame()
//     (the sensor rotates with the actual limb end; the actual-vs-desired frame difference is the
//     compliance displacement itself, small, and is neglected as in the paper). The Controller
//     passes w_i^d already in this frame (ControllerLimbOutput::desired_wrench_local); a wrench
//     with its moment about the world origin converts with world_wrench_to_limb_frame() below
//     (contact::ContactWrench::world has its moment about the contact origin: shift it first).
//   * The displacement is stored in that frame: dr = [R^d^T (p^c - p^d); log(R^d^T R^c)], and
//     p^c = p^d + R^d dr_L, R^c = R^d exp(dr_A). The paper's world-frame displacement
//     [p^c - p^d; log(R^c R^d^T)] = [R^d dr_L; R^d dr_A] is reported as displacement_world.
//     Because R^d exp(a) R^d^T = exp(R^d a), (16b) has the same form in both frames.
// The limb-end frame's z axis points from the contact surface into the robot (out of the
// surface), so a measured normal force above the desired one moves the limb end back (+z).
//
// A phase change (contact <-> non-contact, single-contact rule) only changes the gains: the
// displacement state is kept, so the compliance pose does not jump.
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include <array>
#include <limits>

#include "mcpc/hal/limb.hpp"
#include "mcpc/math/types.hpp"

namespace mcpc {

/// Diagonals of K_d, K_s, K_f for one phase; element order [linear x y z; angular x y z] of the
/// limb-end frame.
struct DampingGains {
  Vector6d kd = Vector6d::Ones();  ///< damper [N s/m] x3, [N m s/rad] x3; must be > 0
  Vector6d ks = Vector6d::Zero();  ///< spring [N/m] x3, [N m/rad] x3; >= 0
  Vector6d kf = Vector6d::Zero();  ///< wrench gain [-]; >= 0

  /// Table II, contact phase: K_d = diag(1e4 x3, 100 x3), K_s = diag(0 x5, 2000), K_f = diag(1 x5,
  /// 0).
  static DampingGains contact_phase() noexcept {
    DampingGains g;
    g.kd << 10000.0, 10000.0, 10000.0, 100.0, 100.0, 100.0;
    g.ks << 0.0, 0.0, 0.0, 0.0, 0.0, 2000.0;
    g.kf << 1.0, 1.0, 1.0, 1.0, 1.0, 0.0;
    return g;
  }
  /// Table II, non-contact phase: K_d = diag(300 x3, 40 x3), K_s = diag(2250 x3, 400 x3), K_f = 0.
  static DampingGains non_contact_phase() noexcept {
    DampingGains g;
    g.kd << 300.0, 300.0, 300.0, 40.0, 40.0, 40.0;
    g.ks << 2250.0, 2250.0, 2250.0, 400.0, 400.0, 400.0;
    g.kf.setZero();
    return g;
  }
  /// Throws std::invalid_argument naming `field` and the offending element.
  void validate(const char* field) const;
};

/// Gains of one limb for both phases.
struct DampingLimbParams {
  DampingGains contact = DampingGains::contact_phase();
  DampingGains non_contact = DampingGains::non_contact_phase();
};

/// Parameters of the damping control of all limbs. Defaults: Table II for every limb.
struct DampingControlParams {
  int num_limbs = kNumStandardLimbs;  ///< limbs updated by update(), <= kMaxLimbs
  std::array<DampingLimbParams, kMaxLimbs> limbs{};
  /// Sec. V, Table II note: when exactly one limb end is in contact, the linear elements (first
  /// three) of its gains take the non-contact values.
  bool single_contact_rule = true;
  /// Safety caps on the displacement (not in the paper; default: off) [m], [rad] (<= pi).
  double max_linear_displacement = std::numeric_limits<double>::infinity();
  double max_angular_displacement = std::numeric_limits<double>::infinity();

  /// Table II for every limb.
  static DampingControlParams paper_default() noexcept { return {}; }
  /// Sec. V: linear K_d of the hands in the contact phase = 1000 (walking with hands on a wall).
  static DampingControlParams wall_walking() noexcept {
    DampingControlParams p;
    p.set_hand_contact_linear_kd(1000.0);
    return p;
  }
  /// Sec. V: linear K_d of the hands in the contact phase = 50000 (vertical ladder).
  static DampingControlParams ladder() noexcept {
    DampingControlParams p;
    p.set_hand_contact_linear_kd(50000.0);
    return p;
  }
  /// Per-limb override of the contact-phase linear K_d of Limb::kLeftHand and kRightHand [N s/m].
  void set_hand_contact_linear_kd(double kd) noexcept {
    for (Limb l : {Limb::kLeftHand, Limb::kRightHand}) {
      limbs[static_cast<std::size_t>(to_index(l))].contact.kd.head<3>().setConstant(kd);
    }
  }
  /// Throws std::invalid_argument naming the field and value.
  void validate() const;
};

/// Per-limb input of one cycle.
struct DampingLimbInput {
  bool in_contact = false;                           ///< phase of this limb in C^d(t)
  Vector3d desired_position = Vector3d::Zero();      ///< p^d, world [m]
  Matrix3d desired_rotation = Matrix3d::Identity();  ///< R^d (limb end to world)
  /// w^a and w^d in the limb-end frame at the desired pose, moment about p^d [N; N m].
  Vector6d measured_wrench = Vector6d::Zero();
  Vector6d desired_wrench = Vector6d::Zero();
};

/// Per-limb output of one cycle.
struct DampingLimbOutput {
  Vector3d compliance_position = Vector3d::Zero();      ///< p^c, world [m]
  Matrix3d compliance_rotation = Matrix3d::Identity();  ///< R^c
  Vector6d displacement = Vector6d::Zero();        ///< dr in the desired limb-end frame [m; rad]
  Vector6d displacement_world = Vector6d::Zero();  ///< the paper's dr: [p^c - p^d; log(R^c R^d^T)]
  DampingGains gains;                              ///< gains used in this cycle
};

enum class DampingStatus : int {
  kOk = 0,
  kInvalidTimeStep,  ///< dt not finite or <= 0: state held
  kNonFiniteInput,   ///< some limb input not finite: state held (see DampingOutput::failed_limb)
  kInvalidRotation,  ///< a desired_rotation is not a rotation matrix: state held (failed_limb)
  /// The update would make a displacement non-finite (a finite input so large that the rate
  /// overflows): state held (failed_limb).
  kNonFiniteResult,
};

/// "ok", "invalid time step", "non-finite input", "invalid rotation", "non-finite result"
/// ("unknown" otherwise).
constexpr const char* to_string(DampingStatus s) noexcept {
  switch (s) {
    case DampingStatus::kOk:
      return "ok";
    case DampingStatus::kInvalidTimeStep:
      return "invalid time step";
    case DampingStatus::kNonFiniteInput:
      return "non-finite input";
    case DampingStatus::kInvalidRotation:
      return "invalid rotation";
    case DampingStatus::kNonFiniteResult:
      return "non-finite result";
  }
  return "unknown";
}

/// Input of all limbs (the first params.num_limbs entries are used).
struct DampingInput {
  double dt = 0.0;  ///< control period [s]
  std::array<DampingLimbInput, kMaxLimbs> limbs{};
};

/// Output of all limbs.
struct DampingOutput {
  DampingStatus status = DampingStatus::kOk;
  int failed_limb = -1;  ///< first limb with an invalid input or result, -1 if none
  int num_contacts = 0;  ///< limbs with in_contact
  std::array<DampingLimbOutput, kMaxLimbs> limbs{};
};

/// Damping control of every limb end (eq. 15-16). Holds the displacement of each limb.
/// Limb indices (to_index(Limb) or an extra slot) must be in [0, params().num_limbs).
class DampingControl {
 public:
  /// Throws std::invalid_argument for invalid params.
  explicit DampingControl(const DampingControlParams& params = {});

  /// One cycle of eq. (16) for all limbs; the status is output().status. On an invalid input
  /// (non-finite, or a desired_rotation that is not a rotation) or a result that would not be
  /// finite, no displacement changes and the outputs are the compliance poses of the held
  /// displacements about the given desired poses (for limbs whose desired pose is valid; the
  /// others keep the previous cycle's). noexcept, no allocation.
  const DampingOutput& update(const DampingInput& in) noexcept;
  /// The output of the last update().
  const DampingOutput& output() const noexcept { return out_; }
  /// update() before 0.2: the same cycle, its output copied into `out`, its status returned.
  [[deprecated("use const DampingOutput& update(const DampingInput&)")]] DampingStatus update(
      const DampingInput& in, DampingOutput& out) noexcept {
    out = update(in);
    return out.status;
  }

  /// Gains of `limb` for a phase, with the single-contact rule given the number of contacts.
  DampingGains effective_gains(int limb, bool in_contact, int num_contacts) const noexcept;

  /// Current displacement of a limb (desired limb-end frame) [m; rad].
  const Vector6d& displacement(int limb) const noexcept {
    return displacement_[static_cast<std::size_t>(limb)];
  }
  /// Sets the displacement of a limb (e.g. to start from a measured offset).
  void set_displacement(int limb, const Vector6d& dr) noexcept {
    displacement_[static_cast<std::size_t>(limb)] = dr;
  }
  /// Zeroes every displacement.
  void reset() noexcept;

  const DampingControlParams& params() const noexcept { return params_; }

 private:
  // Whether R^d of `limb` is a rotation; the last R^d that passed is remembered, so a contact
  // limb, whose R^d stays the same, costs a comparison instead of a check per cycle.
  bool rotation_ok(int limb, const Matrix3d& r) noexcept;

  DampingControlParams params_;
  DampingOutput out_;
  std::array<Vector6d, kMaxLimbs> displacement_{};
  std::array<Matrix3d, kMaxLimbs> checked_rotation_;  // NaN until a rotation passed
};

/// A world wrench [f; n] with the moment about the world origin (eq. 8/14 convention) expressed in
/// a limb-end frame (origin p, rotation R: limb to world), moment about p:
/// f_l = R^T f, n_l = R^T (n - p x f).
inline Vector6d world_wrench_to_limb_frame(const Vector6d& w_world, const Vector3d& p,
                                           const Matrix3d& r) noexcept {
  const Vector3d n = w_world.tail<3>() - p.cross(w_world.head<3>());
  return detail::join6(detail::mat3t_vec(r, w_world.data()), detail::mat3t_vec(r, n.data()));
}

/// Inverse of world_wrench_to_limb_frame(): f = R f_l, n = R n_l + p x f.
inline Vector6d limb_wrench_to_world_frame(const Vector6d& w_limb, const Vector3d& p,
                                           const Matrix3d& r) noexcept {
  const Vector3d f = detail::mat3_vec(r, w_limb.data());
  return detail::join6(f, detail::mat3_vec(r, w_limb.data() + 3) + p.cross(f));
}

}  // namespace mcpc

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/stabilizer/detail/damping_control_impl.hpp"
#endif
