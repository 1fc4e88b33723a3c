// The paper's Fig. 1 end to end for a joint-position-controlled humanoid: sensor readings in,
// joint position commands out, one update() per control period.
//
//   SensorReadings (encoders, 6-axis F/T per limb, trunk IMU)
//   -> validation (SensorValidator)
//   -> F/T: sensor frame -> limb-end frame, weight of the links below the sensor removed
//   -> r^a: KinematicStateEstimator, its base position anchored on the limbs of C^d
//   -> Controller::update (preview planning, projection, feedback, distribution, damping)
//   -> WholeBodyIk: CoM and base orientation of r^d, compliance poses p^c, R^c of the limbs with
//      a target (contact or swing), posture; joint velocity limits at the control period
//   -> JointCommands
//
// update() is noexcept and allocates nothing. It reports the time of every stage and a status
// that says what it did: kOk; kDegraded when it ran but something was off (a stage degraded, the
// IK could not meet a target, or a sensor reading was rejected and the previous estimate used);
// kHolding when it sent the last command again instead (too many rejected readings in a row, a
// controller input it could not use, or an IK failure).
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include <Eigen/Dense>
#include <array>
#include <string>
#include <vector>

#include "mcpc/contact/contact_set.hpp"
#include "mcpc/control/controller.hpp"
#include "mcpc/hal/types.hpp"
#include "mcpc/hal/validator.hpp"
#include "mcpc/robot/kinematics.hpp"
#include "mcpc/robot/robot_model.hpp"
#include "mcpc/robot/state_estimator.hpp"
#include "mcpc/robot/whole_body_ik.hpp"

namespace mcpc {

/// Model frames of one limb. An empty name means "not present" (e.g. no F/T sensor).
struct WholeBodyLimbFrames {
  std::string end;  ///< limb-end (contact) frame: the frame p^d, R^d and the IK task refer to
  std::string ft;   ///< frame of the 6-axis F/T sensor
  /// Frames whose mass lies between the sensor and the environment (distal to the sensor): their
  /// weight is removed from the reading. URDF links with mass (Frame::has_inertial, mass > 0): a
  /// frame without mass is an error at construction.
  std::vector<std::string> payload;
  /// Frame a grasp target refers to (origin on the held bar's axis, y along it: the ContactSpec
  /// grasp convention); "" = the limb does not grasp (a grasp target then uses `end`).
  std::string grasp;
  /// The limb takes the rotation its target leaves free (WholeBodyLimbTarget::free_rotation);
  /// false: it holds the target's full rotation (robot::LimbDescription::free_rotation).
  bool free_rotation = false;
};

/// Every parameter; defaults are the paper's (Tables I-III) and the mcpc humanoid's frames.
struct WholeBodyControllerParams {
  ControllerParams controller;  ///< the centroidal pipeline; controller.planner.control_dt = period
  robot::StateEstimatorParams estimator;  ///< estimator.dt is set to the control period
  /// ik.dt is set to the control period (velocity limits), ik.max_iterations to
  /// ik_max_iterations and ik.max_solves to ik_max_solves.
  robot::WholeBodyIkParams ik;
  /// IK steps per cycle (>= 1), in place of the IK's offline 30: in the loop the IK starts each
  /// cycle from the last command and converges in 1-2 steps; a cycle that needs more (a target at
  /// the edge of reach) took up to 30 steps of ~15 us (0.47 ms, mcpc-latency --whole-body on the
  /// ladder). Capped, the rest is taken in the next cycles and the cycle reports kDegraded.
  int ik_max_iterations = 4;
  /// Linear solves of the IK per cycle (>= 1; robot::WholeBodyIkParams::max_solves): one per
  /// step and one per joint that blocks a step at its velocity or position limit. With
  /// ik_max_iterations it bounds the IK's work per cycle, and so the worst cycle (docs/
  /// whole_body.md, "Worst case"); a cycle that runs out reports kDegraded (IK iteration limit)
  /// and the next cycles, which start from its command, take the rest.
  int ik_max_solves = 6;
  SensorValidatorParams validator;
  /// Per limb (mcpc::Limb order): left foot, right foot, left hand, right hand.
  std::array<WholeBodyLimbFrames, kNumStandardLimbs> limbs = {{
      {"l_sole", "l_ankle_ft", {"l_sole"}, ""},
      {"r_sole", "r_ankle_ft", {"r_sole"}, ""},
      {"l_palm", "l_wrist_ft", {"l_hand"}, "l_grasp"},
      {"r_palm", "r_wrist_ft", {"r_hand"}, "r_grasp"},
  }};
  /// IK task weights (the IK meets every reachable target to its tolerance; the weights decide
  /// the compromise when a target is out of reach): CoM [1/m^2], base orientation [1/rad^2],
  /// limbs in contact and swinging limbs [1/m^2, 1/rad^2] in the target frame.
  Vector3d com_weight = Vector3d::Constant(10.0);
  Vector3d base_orientation_weight = Vector3d::Constant(10.0);
  Vector6d contact_weight = Vector6d::Constant(1000.0);
  Vector6d swing_weight = Vector6d::Constant(100.0);
  /// A hand's target while not in contact (approach, retreat, swing between holds): below the
  /// CoM and base weights, so that a hand target out of reach never moves the body.
  Vector6d hand_swing_weight = Vector6d::Constant(1.0);
  /// Weight of the IK's angular momentum task (WholeBodyIk::add_angular_momentum_task, paper
  /// Sec. V-F) per world axis [1/(kg m^2/s)^2]: makes the robot's centroidal angular momentum
  /// I_all qdot follow the I omega of eq. (6) that the plan assumes (I =
  /// controller.planner.inertia). 0 (the default, the paper's main results) adds no task; the
  /// paper's "with the angular momentum task" row uses angular_momentum_task_weight().
  Vector3d angular_momentum_weight = Vector3d::Zero();
  /// The weight used for the Sec. V-F comparison (docs/whole_body.md): strong enough to cancel
  /// the joints' angular momentum in the freedom the limb tasks leave, far below the limb and
  /// CoM weights so that reachable targets stay met.
  static Vector3d angular_momentum_task_weight() noexcept { return Vector3d::Constant(1e-4); }
  /// Nominal joint positions of the IK posture task; empty = the joints commanded at reset().
  Eigen::VectorXd posture;
  /// Base-position anchor (see docs/whole_body.md): each limb of C^d votes with the weight
  /// max(|f_i|, 0) of its measured force [N]; when the votes sum to less than this fraction of
  /// m g, equal votes make up the difference so the anchor stays defined and continuous.
  double anchor_min_force_fraction = 0.05;
  /// Touchdown detection for the footholds (see docs/whole_body.md): a limb of C^d counts as
  /// touched once its measured force exceeds this fraction of m g.
  double touchdown_force_fraction = 0.05;
  /// The IK target of a limb is p^c + o, with o following its goal (foothold - p^d in contact
  /// after touchdown, 0 otherwise) as a first-order lag of this time constant [s], so the IK's
  /// world moves to the real one without a jump at touchdown or lift-off.
  double foothold_time_constant = 0.1;
  /// Early touchdown detection: a foot out of C^d touches when its measured force exceeds
  /// max(this fraction of m g, kSwingLoadFactor times its payload's weight). Higher than
  /// touchdown_force_fraction: a swinging foot's sensor reads its payload's inertia m_p a, which
  /// the static payload compensation leaves in (up to 20 / 58 / 31 N measured on the mcpc
  /// humanoid / Atlas v3 / DRC-HUBO, 0.02-0.07 m g; at 0.05 m g the 44 kg HUBO took a swing for a
  /// touch and its estimate jumped 0.30 m at the landing). In (0, 1).
  double early_touchdown_force_fraction = 0.15;
  /// Early touchdown: a foot out of C^d that has been unloaded and then measures more than
  /// the early-touchdown force above (a floor higher than planned) is not driven on into what it
  /// touched: its IK target keeps its swing path but passes the plane of the touch (through the
  /// target of that cycle, normal to the target's z axis) by at most this depth [m]. A landing on
  /// time touches 1-3 mm before the path ends (servo lag, contact penetration); the depth leaves
  /// those as they were. >= 0; infinity: off (docs/whole_body.md).
  double early_touchdown_depth = 0.005;
  /// A limb target that appears (inactive -> active: a hand that starts its approach) starts
  /// where the commanded limb is: the IK target is the input target plus the offset of the
  /// commanded pose from it at that cycle, decaying with this time constant [s]. Without it the
  /// first approach target (the rest pose, held relative to c^ref) was up to 8 cm and 0.4 rad from
  /// the hand, and the IK's compromise drove the knees at their velocity limit (scaffold_wall,
  /// 4.9 s: the feet chattered on the boards and slid).
  double activation_time_constant = 0.15;
  /// Grasp placement: while a limb's target is a grasp (WholeBodyLimbTarget::grasp) and no
  /// contact holds the limb yet (a hand reaching for a bar, or in C^d before touchdown), its IK
  /// target x is moved to where the IK's own base must put it for the robot's measured base to
  /// reach x: by d = p_b + R_b R_c^T (x - p_c) - x (p_c, R_c the IK's base, p_b, R_b the
  /// estimate's: IMU, encoders, anchor), followed as a first-order lag of this time constant
  /// [s]. The two bases differ by the servos' deflection under load: while a ladder hand moves,
  /// the other arm, the waist and the legs give 20-60 mrad, the robot's base sits 25 mm behind
  /// and 24 mrad back from the IK's, and the hand stopped 30 mm from its rung, the grip's capture
  /// distance. A surface contact needs no such aim (the limb's foothold is where it lands); a
  /// grip does. After touchdown d fades with foothold_time_constant (the foothold takes over).
  double grasp_placement_time_constant = 0.1;
  /// Bound of |d| [m]; 0 turns the grasp placement off.
  double max_grasp_placement = 0.05;
  /// Rejected sensor readings in a row that are bridged with the previous estimate (kDegraded)
  /// before the controller holds its last command (kHolding).
  int max_bridged_readings = 10;
  /// A joint whose encoder differs from the last command by more than this [rad] makes the
  /// cycle kDegraded (a frozen or failing encoder; the position servos track within a few mrad).
  double max_joint_tracking_error = 0.3;

  /// Throws std::invalid_argument naming the field and value.
  void validate() const;
};

/// Where a limb end should be this cycle.
struct WholeBodyLimbTarget {
  /// False: no target (a hand that touches nothing): no IK task, the posture moves it.
  bool active = false;
  Vector3d position = Vector3d::Zero();      ///< p^d [m], world
  Matrix3d rotation = Matrix3d::Identity();  ///< R^d, limb end -> world
  /// The pose is for the limb's grasp frame (a held bar, WholeBodyLimbFrames::grasp) rather than
  /// its end frame; the measured wrench and the compliance then refer to the grasp frame too.
  bool grasp = false;
  /// The rotation about the target's z axis (a surface: its normal) or, with `grasp`, its y axis
  /// (the bar) is left free: the limb's IK task does not hold it
  /// (motion::ContactSpec::free_rotation).
  bool free_rotation = false;
};

/// What the motion layer gives each cycle.
struct WholeBodyInput {
  const contact::ContactSet* contacts = nullptr;  ///< C^d(t); its limbs' targets are their contacts
  std::array<WholeBodyLimbTarget, kMaxLimbs> limbs{};
};

enum class WholeBodyStatus {
  kOk,
  kDegraded,       ///< commands computed, but something was off (see message)
  kHolding,        ///< the last command was sent again (see message)
  kNotInitialized  ///< reset() was never called (or failed)
};

inline const char* to_string(WholeBodyStatus s) noexcept {
  switch (s) {
    case WholeBodyStatus::kOk:
      return "ok";
    case WholeBodyStatus::kDegraded:
      return "degraded";
    case WholeBodyStatus::kHolding:
      return "holding";
    case WholeBodyStatus::kNotInitialized:
      return "not initialized";
  }
  return "unknown";
}

/// Time of each stage of one update() [us].
struct WholeBodyStageTimes {
  double validation = 0.0;  ///< SensorValidator::check
  double estimation = 0.0;  ///< F/T compensation, anchor and KinematicStateEstimator
  double controller = 0.0;  ///< Controller::update (its own stages in ControllerOutput::times)
  double ik = 0.0;          ///< WholeBodyIk::solve
  double total = 0.0;       ///< whole update()
};

struct WholeBodyOutput {
  WholeBodyStatus status = WholeBodyStatus::kNotInitialized;
  /// Static text, or the validator's message (valid until the next update()).
  const char* message = "reset() not called";
  JointCommands command;   ///< joint position targets to send
  CentroidalState actual;  ///< r^a (estimate)
  /// Measured limb wrenches w_i^a, limb-end frame, moment about the limb-end origin [N, N m],
  /// weight of the payload removed.
  std::array<Vector6d, kMaxLimbs> measured_wrench{};
  /// Same in world axes, moment about the limb-end origin [N, N m].
  std::array<Vector6d, kMaxLimbs> measured_wrench_world{};
  robot::IkResult ik;
  /// max_j |encoder_j - last command_j| of this cycle [rad].
  double max_joint_tracking_error = 0.0;
  SensorCheckResult sensors;  ///< the validator's verdict on this cycle's reading
  int bridged_readings = 0;   ///< rejected readings in a row bridged so far
  WholeBodyStageTimes times;
};

class WholeBodyController {
 public:
  /// Keeps a reference to `model` (must outlive this). Validates the params, resolves every frame
  /// name and allocates all workspaces. Throws std::invalid_argument naming the field, frame or
  /// value (unknown frame, layout with another joint count than the model, ...).
  WholeBodyController(const robot::RobotModel& model, const HalLayout& layout,
                      const WholeBodyControllerParams& params = {});

  /// Starts from the robot at rest: estimates r^a from `sensors` (anchored on input's contacts),
  /// resets the controller to it at time t0 [s] and seeds the IK with `commanded_joints` (the
  /// joint targets the robot holds now; empty = the encoder readings). Returns false (and stays
  /// uninitialized) when the readings or the input cannot be used; message() says why.
  bool reset(const SensorReadings& sensors, const WholeBodyInput& input, double t0,
             const Eigen::VectorXd& commanded_joints = Eigen::VectorXd()) noexcept;
  /// The same, and pulls the planner's whole horizon from `references` now (Controller::reset
  /// with a source): the first update() then pulls one sample like every other cycle instead of
  /// N_h + 1 (401 at Table I's N_h, about 20 us of walk_flat's first cycle). Every output is the
  /// same as with the reset above. noexcept; no allocation as long as the source allocates none.
  bool reset(const SensorReadings& sensors, const WholeBodyInput& input, double t0,
             const CentroidalReferenceSource& references,
             const Eigen::VectorXd& commanded_joints = Eigen::VectorXd()) noexcept;

  /// One control period. noexcept, allocation-free.
  const WholeBodyOutput& update(const SensorReadings& sensors, const WholeBodyInput& input,
                                const CentroidalReferenceSource& references) noexcept;
  /// The same with `plans` in place of the preview planner (Controller::update with a plan
  /// source). noexcept, allocation-free if plans.plan() is.
  const WholeBodyOutput& update(const SensorReadings& sensors, const WholeBodyInput& input,
                                CentroidalPlanSource& plans) noexcept;

  const WholeBodyOutput& output() const noexcept { return out_; }
  const ControllerOutput& controller_output() const noexcept { return controller_.output(); }
  const Controller& controller() const noexcept { return controller_; }
  const WholeBodyControllerParams& params() const noexcept { return params_; }
  /// The IK's configuration: the commanded robot (virtual floating base) [m, rad].
  const robot::Configuration& commanded_configuration() const noexcept { return q_cmd_; }
  /// The estimator's configuration: base pose from the IMU and the anchor, encoder joints.
  const robot::Configuration& estimated_configuration() const noexcept {
    return estimator_.configuration();
  }
  int limb_frame(int limb) const noexcept { return end_frame_[static_cast<std::size_t>(limb)]; }

 private:
  /// Both update()s: exactly one of `references` and `plans` is non-null.
  const WholeBodyOutput& update_with(const SensorReadings& sensors, const WholeBodyInput& input,
                                     const CentroidalReferenceSource* references,
                                     CentroidalPlanSource* plans) noexcept;
  /// Both reset()s: `references` may be null (the horizon is then pulled by the first update).
  bool reset_from(const SensorReadings& sensors, const WholeBodyInput& input, double t0,
                  const CentroidalReferenceSource* references,
                  const Eigen::VectorXd& commanded_joints) noexcept;
  /// F/T compensation and r^a; returns nullptr or the reason it failed.
  const char* estimate(const SensorReadings& sensors, const WholeBodyInput& input) noexcept;
  /// Footholds of the limbs of C^d after a new estimate (touchdown detection).
  void update_footholds(const WholeBodyInput& input) noexcept;
  void select_frames(const WholeBodyInput& input) noexcept;  // frame_ from the targets
  const char* check_input(const WholeBodyInput& input) const noexcept;
  void hold(const char* why) noexcept;

  // The timed stages of update_with(), in order. A stage that returns false has held the
  // output (hold()): the cycle ends there.
  // Always inlined into update_with(), as the Controller's stages are.
  /// Validation: the targets checked, the limb frames selected, the readings validated.
  bool validation_stage(const SensorReadings& sensors, const WholeBodyInput& input) noexcept;
  /// Estimation: F/T compensation, r^a and the footholds (or the previous estimate bridged),
  /// then the encoders against the last command; `degraded` is set to why the cycle is
  /// degraded, if it is. False after more than max_bridged_readings bridged readings.
  bool estimation_stage(const SensorReadings& sensors, const WholeBodyInput& input,
                        const char*& degraded) noexcept;
  /// Controller: the limb targets to the centroidal controller, and its update.
  const ControllerOutput& controller_stage(const WholeBodyInput& input,
                                           const CentroidalReferenceSource* references,
                                           CentroidalPlanSource* plans) noexcept;
  /// IK: the limb target offsets (footholds, grasp placement, early touchdown, activation) and
  /// the whole-body IK from the previous commanded configuration to out_.ik and q_cmd_.
  void ik_stage(const WholeBodyInput& input, const ControllerOutput& co) noexcept;
  // The parts of ik_stage(), in order.
  /// IK offsets toward the footholds of limbs in contact (foothold_time_constant).
  void blend_footholds(const WholeBodyInput& input, double blend) noexcept;
  /// Grasp targets moved into the IK's world (grasp_placement_time_constant).
  void place_grasps(const WholeBodyInput& input, const ControllerOutput& co, double blend) noexcept;
  /// A swing foot that has touched down early keeps to the near side of the touch.
  void hold_early_touchdowns(const WholeBodyInput& input, const ControllerOutput& co) noexcept;
  /// Targets that appear start at the commanded limb pose (activation_time_constant).
  void fade_in_targets(const WholeBodyInput& input) noexcept;
  /// The IK's tasks set from the targets and offsets, and the solve.
  void solve_ik(const WholeBodyInput& input, const ControllerOutput& co) noexcept;
  /// After a solved IK: the joint command, its stamp and the cycle's status.
  void send_command(const SensorReadings& sensors, const char* degraded) noexcept;

  const robot::RobotModel* model_;
  HalLayout layout_;
  WholeBodyControllerParams params_;
  SensorValidator validator_;
  robot::KinematicStateEstimator estimator_;
  robot::Kinematics kin_;  // joints only (base at the origin): base-frame quantities
  Controller controller_;
  robot::WholeBodyIk ik_;
  int num_limbs_;
  int imu_frame_;
  std::array<int, kNumStandardLimbs> end_frame_{};
  std::array<int, kNumStandardLimbs> ft_frame_{};
  std::array<int, kNumStandardLimbs> ik_task_{};
  std::array<int, kNumStandardLimbs> grasp_frame_{};  // -1: none
  std::array<int, kNumStandardLimbs> grasp_task_{};
  std::array<int, kNumStandardLimbs> frame_{};  // this cycle's limb frame (end or grasp)
  std::array<double, kNumStandardLimbs> payload_mass_{};
  std::array<std::vector<int>, kNumStandardLimbs> payload_frames_;
  int com_task_ = -1;
  int base_task_ = -1;
  int momentum_task_ = -1;
  robot::Configuration q_local_;             // base at the origin, encoder joints
  robot::Configuration q_cmd_;               // IK state
  robot::StateEstimatorInput estimator_in_;  // encoder joints (sized), IMU, anchor
  Vector3d base_position_ = Vector3d::Zero();
  /// Footholds: where each limb of C^d actually is (world), measured at touchdown.
  // Foothold offsets: where a limb of C^d was at touchdown minus its p^d then (world) [m]; the
  // foothold is p^d(t) + offset, so it follows a moving contact.
  std::array<Vector3d, kNumStandardLimbs> foothold_{};
  std::array<bool, kNumStandardLimbs> touched_{};
  std::array<Vector3d, kNumStandardLimbs> ik_offset_{};  // o of foothold_time_constant
  std::array<bool, kNumStandardLimbs> was_active_{};     // target active in the last cycle
  std::array<Vector3d, kNumStandardLimbs> placement_{};  // d of grasp_placement (world)
  // Early touchdown of a foot out of C^d (early_touchdown_depth): kIdle until it is unloaded,
  // kArmed until it measures a touch, then kTouched with the plane it must not pass.
  enum class EarlyTouch : unsigned char { kIdle, kArmed, kTouched };
  std::array<EarlyTouch, kNumStandardLimbs> early_touch_{};
  std::array<double, kNumStandardLimbs> unloaded_time_{};  // [s] below the touchdown force
  static constexpr double kEarlyTouchArmTime = 0.1;        // [s]
  // A swinging foot's payload reads m_p a with a up to about 3 g on the three robots measured
  // (early_touchdown_force_fraction); a touch must exceed 5 m_p g whatever the robot's mass.
  static constexpr double kSwingLoadFactor = 5.0;
  std::array<Vector3d, kNumStandardLimbs> touch_point_{}, touch_normal_{};
  // Offsets of activation_time_constant: position [m] and rotation vector [rad] (world).
  std::array<Vector3d, kNumStandardLimbs> start_offset_p_{}, start_offset_r_{};
  ControllerInput cin_;
  WholeBodyOutput out_;
  bool initialized_ = false;
};

}  // namespace mcpc

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/control/detail/whole_body_controller_impl.hpp"
#endif
