// The control pipeline of the paper's Fig. 1 at the centroidal level, one update() per period:
//
//   reference samples -> preview planning (eq. 3-7) -> wrench projection (eq. 9-10)
//   -> integration to r^d -> centroidal feedback (eq. 11-12) -> distribution about c^a
//   (eq. 13-14) -> damping control of every limb end (eq. 15-16)
//
// and returns what the caller's whole-body IK needs: r^d (CoM and base orientation with their
// velocities), the compliance pose of each limb end, the desired limb wrenches, every stage's
// status and the time of each stage (the columns of the paper's Table IV).
//
// update() is noexcept and allocates nothing. On invalid input (non-finite actual state, limb
// poses or wrench readings, a rotation that is not a rotation matrix, or an empty contact
// pointer) it holds the last output, advances nothing and says which input was bad. No output
// is ever non-finite: a cycle whose results would be is rolled back and reported as degraded.
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include <array>

#include "mcpc/contact/contact_set.hpp"
#include "mcpc/contact/wrench_distribution.hpp"
#include "mcpc/hal/centroidal_state.hpp"
#include "mcpc/hal/limb.hpp"
#include "mcpc/math/types.hpp"
#include "mcpc/preview/centroidal_planner.hpp"
#include "mcpc/preview/reference_source.hpp"
#include "mcpc/stabilizer/centroidal_feedback.hpp"
#include "mcpc/stabilizer/damping_control.hpp"

namespace mcpc {

/// Every parameter of the pipeline; defaults are the paper's (Tables I-III, Sec. IV-B).
struct ControllerParams {
  CentroidalPlannerParams planner;    ///< Table I; planner.control_dt is the update() period [s]
  CentroidalFeedbackParams feedback;  ///< Table III (CentroidalFeedbackParams::ladder() for 4C)
  DampingControlParams damping;       ///< Table II (wall_walking(), ladder() presets)
  contact::ContactWrenchSolverParams projection;    ///< NNLS of eq. (9)
  contact::ContactWrenchSolverParams distribution;  ///< NNLS of eq. (13)
  /// Moment point of the distribution: c^a (true, the paper's choice: "the stability performance
  /// is improved by using c^a instead of c^d", Sec. IV-B) or c^d.
  bool distribute_about_actual_com = true;
  /// Turn the centroidal feedback off (dw = 0) to measure what the stabilizer adds.
  bool feedback_enabled = true;
  /// Integral of the CoM error added to the force of eq. (11), K_I int (c^d - c^a) dt
  /// [N/(m s)] per axis. Not in the paper (0 = off, the default): the PD of eq. (11) leaves a
  /// static CoM offset dF / K_PL under a model error dF (10 % mass error: 0.1 m g / 2000 N/m =
  /// 5 cm in z) which a joint-position-controlled robot hides kinematically but a force-driven
  /// plant shows. 2000 (time constant K_PL / K_I = 1 s) removes it.
  Vector3d com_integral_gain = Vector3d::Zero();
  /// Anti-windup: each component of the integral force is clamped to +- this [N].
  double com_integral_limit = 200.0;
  /// Largest relative residual of the projection (eq. 9), |w^p - G lambda| / |w^p| in the
  /// projection's W metric, that still counts as a plan the contacts can follow [-], in (0, 1].
  /// Above it the cycle is kDegraded and r^d is held at rest instead of integrating a wrench
  /// that has little to do with the plan: a reference the contacts cannot support (a CoM
  /// reference beyond the sole, a 1e4 N wrench reference) otherwise sent r^d tens of metres
  /// away, every cycle kOk. The paper's motions stay below 0.14 (cartwheel; walking 0.005), a
  /// plan falling off a sole edge passes 0.25 within about 0.3 s. 1 disables the check (the
  /// ratio never exceeds 1). Not in the paper.
  double max_projection_residual = 0.25;
  /// Largest |c^a - c^d| of a kOk cycle [m] (docs/whole_body.md, "What kOk promises"). Beyond it
  /// the cycle is kDegraded: the estimate shows the robot off its plan (falling, or a biased
  /// encoder or IMU making it look so). 0.2 m is where the P term of eq. (11) with the stiffest
  /// gains the paper uses (the ladder's K_PL = 3000 N/m) asks for 0.6 m g (105 kg: 618 N) of
  /// corrective force, all the friction mu = 0.6 contacts have: beyond it the feedback cannot
  /// be realized, whatever the gains. The shipped motions in MuJoCo stay below 0.03 m, 0.08 m with
  /// sensor noise; a humanoid tipping about its feet (CoM 0.95 m up) passes 0.2 m at 12 deg.
  /// +inf disables the check.
  double max_com_divergence = 0.2;
  /// Largest angle of R^d R^a^T of a kOk cycle [rad]; beyond it kDegraded. With the limbs of
  /// C^d held at their contact poses, a base attitude off R^d by theta means the robot turned
  /// rigidly on its contacts: a 0.24 m sole tilted by 0.3 rad (17 deg) stands on its edge, 7 cm
  /// of it in the air, and the contact polygons the distribution uses no longer exist. Catches
  /// what the CoM bound does not see (a turn about the vertical; an IMU error of the attitude
  /// alone). The shipped motions in MuJoCo stay below 0.06 rad, 0.09 rad with sensor noise.
  /// +inf disables the check.
  double max_attitude_divergence = 0.3;

  /// Throws std::invalid_argument naming the field (delegates to the components).
  void validate() const;
};

/// Per-limb input of one cycle.
struct ControllerLimbInput {
  /// Desired limb-end pose p^d, R^d (the contact pose while in contact, the swing pose otherwise)
  /// in world [m]; rotation limb end -> world.
  Vector3d desired_position = Vector3d::Zero();
  Matrix3d desired_rotation = Matrix3d::Identity();
  /// Measured wrench w^a of the limb's F/T sensor, expressed in the limb-end frame with the moment
  /// about the limb-end origin (use ft_to_limb_frame() for a sensor placed elsewhere) [N, N m].
  Vector6d measured_wrench = Vector6d::Zero();
};

struct ControllerInput {
  CentroidalState actual;                              ///< r^a from the state estimator
  const contact::ContactSet* contacts = nullptr;       ///< C^d(t); limbs in it are in contact
  std::array<ControllerLimbInput, kMaxLimbs> limbs{};  ///< first damping.num_limbs entries used
};

enum class ControllerStatus {
  kOk,
  kDegraded,       ///< ran, but a stage reported a problem (see the stage statuses)
  kInvalidInput,   ///< non-finite input or no contact set: last output held, nothing advanced
  kNotInitialized  ///< reset() was never called, or it refused the state (see the message)
};

inline const char* to_string(ControllerStatus s) noexcept {
  switch (s) {
    case ControllerStatus::kOk:
      return "ok";
    case ControllerStatus::kDegraded:
      return "degraded";
    case ControllerStatus::kInvalidInput:
      return "invalid input";
    case ControllerStatus::kNotInitialized:
      return "not initialized";
  }
  return "unknown";
}

/// Time of each stage of one update() [us]; the first four are the columns of Table IV.
struct StageTimes {
  double reference = 0.0;     ///< pulling newly visible samples ("Calculate reference")
  double preview = 0.0;       ///< eq. (5) and integration ("Preview control")
  double projection = 0.0;    ///< eq. (9)-(10) ("Project planned wrench")
  double distribution = 0.0;  ///< eq. (13)-(14) ("Distribute desired wrench")
  double feedback = 0.0;      ///< eq. (11)-(12) and the r^d integration
  double damping = 0.0;       ///< eq. (15)-(16)
  double total = 0.0;         ///< whole update() ("Total control")
};

struct ControllerLimbOutput {
  bool in_contact = false;
  /// w_i^d of eq. (14): world axes, moment about the limb-end (desired) origin [N, N m].
  Vector6d desired_wrench_world = Vector6d::Zero();
  /// The same in the limb-end frame (what the F/T reading is compared with) [N, N m].
  Vector6d desired_wrench_local = Vector6d::Zero();
  Vector3d compliance_position = Vector3d::Zero();      ///< p^c for the IK [m]
  Matrix3d compliance_rotation = Matrix3d::Identity();  ///< R^c for the IK
};

struct ControllerOutput {
  ControllerStatus status = ControllerStatus::kNotInitialized;
  const char* message = "reset() not called";  ///< static text: the reason of a non-ok status
  double time = 0.0;                           ///< time of r^d [s]
  CentroidalPlanState planned;                 ///< r^p (before projection)
  CentroidalState desired;  ///< r^d for the IK: CoM, base orientation, velocities
  Vector3d desired_com_acceleration = Vector3d::Zero();  ///< c-dot-dot^d [m/s^2]
  Vector6d planned_wrench = Vector6d::Zero();    ///< w-bar^p [N, N m] (moment about the CoM)
  Vector6d projected_wrench = Vector6d::Zero();  ///< w-bar^p' of eq. (10)
  Vector6d feedback_wrench = Vector6d::Zero();   ///< dw of eq. (11)
  Vector6d desired_wrench = Vector6d::Zero();    ///< w-bar^d of eq. (12)
  /// Resultant the distribution achieved, w-bar form (G lambda - [m g; 0]) [N, N m].
  Vector6d distributed_wrench = Vector6d::Zero();
  std::array<ControllerLimbOutput, kMaxLimbs> limbs{};
  int num_contacts = 0;
  PlannerStatus planner_status = PlannerStatus::kOk;
  contact::WrenchStatus projection_status = contact::WrenchStatus::kNoContact;
  contact::WrenchStatus distribution_status = contact::WrenchStatus::kNoContact;
  FeedbackStatus feedback_status = FeedbackStatus::kOk;
  DampingStatus damping_status = DampingStatus::kOk;
  int projection_iterations = 0;
  int distribution_iterations = 0;
  StageTimes times;
};

class Controller {
 public:
  /// Validates every parameter and allocates every workspace. Throws std::invalid_argument.
  explicit Controller(const ControllerParams& params = {});

  /// Starts at `initial` (r^d = r^p = r^a = initial) at time t0 [s]. Returns false, and leaves
  /// the controller not initialized (update() then returns kNotInitialized with the reason in
  /// the message), when `initial` is not finite, its rotation is not a rotation matrix, its
  /// rotation and Euler angles (or Euler rates and angular velocity) disagree, or t0 is not
  /// finite: a NaN CoM made every later update degraded, t0 = NaN gave kOk with time NaN, and
  /// Euler angles of 1e300 beside an identity rotation gave kOk with a 3e300 N force.
  bool reset(const CentroidalState& initial, double t0 = 0.0) noexcept;
  /// The same, and pulls the whole horizon from `references` now (N_h + 1 samples), so the first
  /// update() costs what every other one does: with the reset above it pulls them itself (401
  /// samples at Table I's N_h = 400, 15-25 us for a motion file's rules, several times a normal
  /// cycle). The samples and so every output are the same as with the reset above. noexcept,
  /// no allocation as long as the source's reference() allocates nothing.
  bool reset(const CentroidalState& initial, const CentroidalReferenceSource& references,
             double t0 = 0.0) noexcept;

  /// After a reset: solves the projection once, outside the loop, for the wrench that holds the
  /// reset state still (m g upward, no moment, about its CoM) on `contacts`, the contact set of
  /// the first update(). Its solver then starts that update() from this support instead of cold
  /// (the distribution starts from the projection's support whenever its layout is new): on the
  /// ladder set C one Newton step instead of 3, and the first cycle costs what the others do
  /// instead of about 3 x as much. Every output stays the same to the solver's tolerance (a warm
  /// start changes the path, not the solution); projection() shows this solve until the first
  /// update(). Returns whether it converged; false, and nothing done, when the controller is not
  /// initialized. noexcept, allocation-free.
  bool warm_start(const contact::ContactSet& contacts) noexcept;

  /// One control period (params().planner.control_dt). noexcept, allocation-free.
  const ControllerOutput& update(const ControllerInput& input,
                                 const CentroidalReferenceSource& references) noexcept;
  /// One control period with `plans` in place of the preview planner (steps 1-2 of the file
  /// comment): its plan from r^d over the period is projected, integrated and stabilized as the
  /// preview plan is. The preview planner is not stepped (planner().state() follows r^d,
  /// planner().time() stays at the reset's). noexcept, allocation-free if plans.plan() is.
  const ControllerOutput& update(const ControllerInput& input,
                                 CentroidalPlanSource& plans) noexcept;

  const ControllerOutput& output() const noexcept { return out_; }
  const ControllerParams& params() const noexcept { return params_; }
  const CentroidalPlanner& planner() const noexcept { return planner_; }
  const contact::WrenchResult& projection() const noexcept { return projector_.result(); }
  const contact::WrenchResult& distribution() const noexcept { return distributor_.result(); }

  /// Re-tune for a new mass [kg] (e.g. a picked-up load): planner gains and gravity terms.
  /// Not for the loop (Riccati solves). Throws std::invalid_argument on an invalid mass.
  void set_mass(double mass);

 private:
  const char* check(const ControllerInput& input) noexcept;
  /// Both update()s: exactly one of `references` (preview planner) and `plans` is non-null.
  const ControllerOutput& update_with(const ControllerInput& input,
                                      const CentroidalReferenceSource* references,
                                      CentroidalPlanSource* plans) noexcept;
  /// Pulls the samples the planner needs; the first after a reset also puts the planner's Euler
  /// angles on the branch of that sample (each angle moved by a multiple of 2 pi, the same
  /// rotation): a heading near +-180 deg read as -pi + e against a reference of pi - e made the
  /// plan turn the robot a whole turn about the vertical.
  void pull_references(const CentroidalReferenceSource& references) noexcept;

  // The stages of update_with(), in order (steps 1-7 of the file comment; step 1, the reference
  // stage, is pull_references() above; steps 4 and 5 are timed together as the feedback).
  // Always inlined into update_with(): a call per stage made BM_ControllerUpdate 2-4 % slower.
  /// What the damping stage leaves for the output, or for the rollback of a non-finite cycle.
  struct DampedLimbs {
    std::array<Vector6d, kMaxLimbs> limb_world;             // w_i^d, moment about p^d
    std::array<Vector6d, kMaxLimbs> previous_displacement;  // before this cycle's update
    int num_contacts = 0;
    DampingStatus status = DampingStatus::kOk;
    bool finite = false;  // every value the output carries is finite
  };
  /// Step 2: the preview planner's step (eq. 5), or the plan source's plan from r^d.
  const PlannerOutput& preview_stage(const CentroidalReferenceSource* references,
                                     CentroidalPlanSource* plans) noexcept;
  /// Step 3: the projection of the plan (eq. 9-10); `projected` is its w-bar^p'.
  const contact::WrenchResult& projection_stage(const contact::ContactSet& contacts,
                                                const PlannerOutput& plan,
                                                Vector6d& projected) noexcept;
  /// Step 4: r^d integrated over the period with the projected wrench, or held (then
  /// `projected` is zeroed); `plan_infeasible` when the contacts cannot produce the plan.
  /// Returns r^d, which lives in the feedback's input (feedback_in_.desired).
  const CentroidalState& desired_stage(const contact::WrenchResult& proj, Vector6d& projected,
                                       bool& plan_infeasible) noexcept;
  /// Step 5: the centroidal feedback (eq. 11-12) with its integral term.
  CentroidalFeedbackOutput feedback_stage(const ControllerInput& in, const CentroidalState& r_d,
                                          const Vector6d& projected) noexcept;
  /// Step 6: the distribution of the desired wrench over the contacts (eq. 13-14).
  const contact::WrenchResult& distribution_stage(const ControllerInput& in,
                                                  const CentroidalState& r_d,
                                                  const CentroidalFeedbackOutput& fb,
                                                  const contact::WrenchResult& proj) noexcept;
  /// Step 7: the damping control of each limb (eq. 15-16) and the finiteness probe.
  DampedLimbs damping_stage(const ControllerInput& in, const CentroidalState& r_d,
                            const CentroidalFeedbackOutput& fb,
                            const contact::WrenchResult& dist) noexcept;
  /// After a non-finite cycle: r^d, the integral term and the limb displacements as before it.
  void roll_back(const CentroidalPlanState& previous_desired, const Vector3d& previous_integral,
                 const std::array<Vector6d, kMaxLimbs>& previous_displacement) noexcept;
  /// Writes every stage's result to the output (all but its status and message).
  void write_output(const PlannerOutput& plan, const contact::WrenchResult& proj,
                    const Vector6d& projected, const CentroidalState& r_d,
                    const CentroidalFeedbackOutput& fb, const contact::WrenchResult& dist,
                    const DampedLimbs& damped) noexcept;
  /// The first problem of the cycle in pipeline order, each with its own text; null: none.
  const char* first_problem(const ControllerInput& in, const PlannerOutput& plan,
                            const contact::WrenchResult& proj, bool plan_infeasible,
                            const CentroidalState& r_d, const CentroidalFeedbackOutput& fb,
                            const contact::WrenchResult& dist,
                            DampingStatus damping_status) const noexcept;

  ControllerParams params_;
  CentroidalPlanner planner_;
  contact::ContactWrenchSolver projector_;
  contact::ContactWrenchSolver distributor_;
  CentroidalFeedback feedback_;
  CentroidalFeedbackInput feedback_in_;  // r^d, r^a and w-bar^p' of the cycle
  DampingControl damping_;
  DampingInput damping_in_;
  PlannerOutput source_plan_;    // the plan source's plan of the cycle (update() with plans)
  CentroidalPlanState desired_;  // r^d with its (projected) acceleration
  Vector3d com_integral_ = Vector3d::Zero();  // integral force [N]
  ControllerOutput out_;
  bool initialized_ = false;
  bool align_euler_ = false;  // the next pulled sample sets the Euler branch (reset)
  double reset_time_ = 0.0;
  const char* not_initialized_ = "reset() not called";  // why update() refuses to run
  // The last desired limb rotation that passed so3::is_rotation, per limb (NaN: none): a contact
  // limb's R^d stays the same, so the check is a comparison on most cycles.
  std::array<Matrix3d, kMaxLimbs> checked_rotation_;
};

}  // namespace mcpc

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/control/detail/controller_impl.hpp"
#endif
