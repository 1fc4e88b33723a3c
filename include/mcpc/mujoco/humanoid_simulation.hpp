// Full-body simulation of a motion on the mcpc humanoid in MuJoCo: the scene generated from the
// motion, the robot driven through the HAL (mcpc::sim::MujocoRobot) by a WholeBodyController that
// sees only encoders, F/T sensors and the IMU. Ground truth is read only to evaluate the run.
// What mcpc-sim runs, and what the tests and the README's figures come from. Not real-time code
// (it logs into vectors); the controller it drives is.
#pragma once

#include "mcpc/config/abi.hpp"

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mcpc/control/motion_input.hpp"
#include "mcpc/control/whole_body_controller.hpp"
#include "mcpc/motion/motion_file.hpp"
#include "mcpc/mujoco/joint_limits.hpp"
#include "mcpc/mujoco/terrain.hpp"
#include "mcpc/robot/robot_description.hpp"
#include "mcpc/robot/robot_model.hpp"

namespace mcpc {
class MpcReferenceSource;  // mcpc/control/mpc_reference.hpp
class MpcPlanner;          // mcpc/control/mpc_planner.hpp
}  // namespace mcpc

namespace mcpc::sim {

/// The centroidal planner of a run (HumanoidSimOptions::planner).
enum class CentroidalPlannerKind {
  kPreview,  ///< the paper's preview control (eq. 5) and projection (eq. 9)
  kMpc,      ///< the constrained centroidal MPC in its place (Sec. V-G, control/mpc_planner.hpp)
};
/// "preview", "mpc" ("unknown" otherwise).
constexpr const char* to_string(CentroidalPlannerKind k) noexcept {
  switch (k) {
    case CentroidalPlannerKind::kPreview:
      return "preview";
    case CentroidalPlannerKind::kMpc:
      return "mpc";
  }
  return "unknown";
}

/// Where the humanoid's files are: `dir`/mcpc_humanoid.urdf and `dir`/mcpc_humanoid_robot.xml.
/// The default is the source tree's examples/models when it exists, else the installed copy
/// (share/mcpc/models); the environment variable MCPC_MODEL_DIR overrides both.
std::string default_model_dir();

struct MujocoRobotParams;

/// The sensor noise and bias set of `--noise` (docs/mujoco.md): F/T 2 N / 0.2 N m noise and a few N
/// of bias, IMU attitude 2 mrad noise and 3 mrad bias with 1 mrad/s yaw drift, gyro 0.01 rad/s,
/// 17-bit encoders.
void realistic_sensor_noise(MujocoRobotParams& params);

/// A sensor fault injected into the readings the controller gets (the physics is untouched).
struct SensorFault {
  enum class Kind : int {
    kNone,
    kFtSpike,        ///< `magnitude` N added to the z force of limb `index`'s F/T sensor
    kImuNan,         ///< every IMU channel NaN
    kFrozenEncoder,  ///< joint `index` reports its value at the fault's start
    kDroppedCycles,  ///< RobotInterface::read returns kNotReady: the previous readings stay
    kEncoderBias,    ///< joint `index` reports its value plus `magnitude` rad
  };
  Kind kind = Kind::kNone;
  double time = 0.0;      ///< start [s] (motion time)
  double duration = 0.0;  ///< [s]; cycles whose time lies in [time, time + duration)
  int index = 0;          ///< limb (F/T spike) or HAL joint (frozen encoder, encoder bias)
  double magnitude = 0.0;
};

/// "ft_spike", "imu_nan", "frozen_encoder", "dropped_cycles", "encoder_bias" (throws
/// std::invalid_argument).
SensorFault::Kind sensor_fault_kind(const std::string& name);

struct HumanoidSimOptions {
  static constexpr double kMaxDuration = 3600.0;  ///< longest run [s]
  static constexpr double kMaxPush = 10.0;        ///< largest push [m/s]

  std::string model_dir = default_model_dir();
  /// The robot: a robot description file (docs/robots.md); empty: the mcpc humanoid's,
  /// `model_dir`/../robots/mcpc_humanoid.yaml. Its frames, posture, planner inertia, gain scale,
  /// motion fit and MuJoCo model replace the humanoid's; `controller.limbs` and
  /// `controller.estimator.imu_frame` are taken from it.
  std::string robot;
  double physics_dt = 0.001;  ///< [s]; must divide the control period
  /// The whole-body controller; `humanoid_controller_params(motion)` applies the motion's settings.
  WholeBodyControllerParams controller;
  double push_time = -1.0;           ///< [s]; < 0: no push
  Vector3d push = Vector3d::Zero();  ///< CoM velocity change [m/s] applied at push_time
  /// Relative error of the controller's mass: the controller plans with (1 + mass_error) m while
  /// the simulated robot keeps m.
  double mass_error = 0.0;
  bool sensor_noise = false;  ///< the realistic noise and bias set of docs/mujoco.md
  std::uint64_t seed = 1;
  double duration = -1.0;       ///< simulated time from the motion's start [s]; < 0: end + 1.5 s
  double settle_time = 0.3;     ///< [s] holding the initial posture before the controller starts
  double fall_tilt_deg = 30.0;  ///< base tilt counted as a fall [deg]
  SensorFault fault;            ///< one injected sensor fault (none by default)
  /// The simulated hands' grip on bars (mcpc/mujoco/grasp.hpp): capture distance and angle,
  /// slip force. A slip or a missed grasp ends the run as a fall.
  double grasp_capture_distance = 0.03;  ///< [m]
  double grasp_force_limit = 800.0;      ///< [N]
  /// The grip turns freely about the bar (SceneOptions::grasp_hinge); false: a 6-DoF weld.
  bool grasp_hinge = true;
  /// How free hands reach their first contact and leave their last one (MotionInput).
  LimbApproachParams approach;
  /// Distribution weights of the contacts (hands carry what the feet cannot; unloading before
  /// a release), MotionInput.
  ContactWeightParams contact_weights;
  /// Moving environments (PeriodicMotion): the scene moves in any case; the controller gets only
  /// the nominal contact poses (false, the paper's Fig. 4E) or the moving ones (true).
  bool controller_knows_environment_motion = false;
  /// Uneven floors (SceneOptions::terrain, docs/mujoco.md): the scene's foothold supports moved
  /// at random, the controller keeping the motion's nominal contacts. Off by default.
  TerrainOptions terrain;
  /// Optional pictures: a filmstrip PNG of `filmstrip_frames` frames, and an mp4.
  std::string filmstrip_path;
  int filmstrip_frames = 6;
  std::string video_path;
  int video_fps = 30;
  /// The log keeps at most this many cycles (about 1.4 kB each): a longer run logs every k-th
  /// cycle (HumanoidRunResult::log_every), so memory stays bounded whatever the duration.
  std::size_t max_log_samples = 50000;
  /// Frames per second of a browser replay (HumanoidRunResult::replay, mcpc/mujoco/replay.hpp,
  /// docs/viewer.md), rounded to a whole number of control periods; 0: none.
  double replay_rate = 0.0;
  /// The centroidal planner. kMpc: the constrained MPC plans in place of the preview planner
  /// (control/mpc_planner.hpp, docs/mpc.md), replanned every control period (mpc_rate = 0) or
  /// at mpc_rate (1 / mpc_rate at most mpc_horizon), at every change of C^d, from r^d.
  CentroidalPlannerKind planner = CentroidalPlannerKind::kPreview;
  /// planner = kPreview: > 0: the constrained centroidal MPC, replanned at this rate [Hz] and at
  /// every change of C^d from the planner's state, feeds the preview planner's references (the
  /// paper's future work: control/mpc_reference.hpp, docs/mpc.md); 0: the motion's references
  /// (the paper). planner = kMpc: the MPC planner's rate (above).
  double mpc_rate = 0.0;
  int mpc_steps = 20;        ///< the MPC's intervals N, in [1, 250]
  double mpc_horizon = 3.0;  ///< the MPC's horizon [s], N intervals of mpc_horizon / N

  /// Throws std::invalid_argument naming the field and the value
  /// ("HumanoidSimOptions.<field> = <value>: must be <rule>") for non-finite or out-of-range
  /// values: duration in (0, kMaxDuration] or < 0, |push| <= kMaxPush, ...
  void validate() const;
  /// validate(), and what only the motion and the robot decide: a push or a fault inside the run,
  /// a fault's limb with an F/T sensor (`has_ft`) or its joint below `num_joints`.
  void validate_for(const motion::Motion& motion, int num_joints,
                    const std::array<bool, kNumStandardLimbs>& has_ft) const;
  /// The run's last time [s]: the motion's start + duration, or its end + 1.5 s.
  double end_time(const motion::Motion& motion) const;
};

/// The controller settings for a motion on the humanoid: Tables I-III, with what the motion
/// declares in its file (motion::Motion::controller: the paper's ladder and wall exceptions, or
/// explicit gains; sim::apply_controller_settings). The motion's name plays no part.
WholeBodyControllerParams humanoid_controller_params(const motion::Motion& motion);

/// What a run shows, from the best to the worst (mcpc-sim's exit status follows it).
enum class HumanoidOutcome : int {
  kPerformed,     ///< no fall, the whole run, final |c - c^ref| within the tolerance, all finite
  kFell,          ///< a fall (HumanoidRunResult::fall_reason)
  kNotPerformed,  ///< standing, but the CoM ended too far from the reference or a figure is NaN
  kDiverged,      ///< the simulation diverged (HumanoidRunResult::diverged_reason)
};
const char* to_string(HumanoidOutcome outcome) noexcept;

/// The outcome of `r`, with `com_tolerance` [m] the largest final |c - c^ref| of a performed motion
/// (0.05 m: the README's pass criterion).
struct HumanoidRunResult;
HumanoidOutcome humanoid_outcome(const HumanoidRunResult& r, double com_tolerance = 0.05) noexcept;

namespace detail {
/// An array of zero vectors (Eigen's default constructor leaves them uninitialized, also in a
/// value-initialized std::array).
template <class V, std::size_t N>
std::array<V, N> zero_array() {
  std::array<V, N> a;
  for (V& v : a)
    v.setZero();
  return a;
}
}  // namespace detail

/// One control cycle of the log (every field zero until written; limb slots past the robot's
/// limbs stay zero).
struct HumanoidSample {
  double t = 0.0;
  Vector3d com_ref = Vector3d::Zero(), com_planned = Vector3d::Zero();
  Vector3d com_desired = Vector3d::Zero(), com_estimated = Vector3d::Zero();
  Vector3d com_true = Vector3d::Zero();  ///< ground truth (evaluation only)
  Vector3d euler_true = Vector3d::Zero();
  double tilt_deg = 0.0;  ///< base tilt, ground truth
  /// ZMPs on the plane of the feet in contact: from the planned resultant, the distributed
  /// desired wrenches and the measured F/T wrenches (NaN without a horizontal foot contact).
  Vector3d zmp_planned = Vector3d::Zero(), zmp_desired = Vector3d::Zero();
  Vector3d zmp_measured = Vector3d::Zero();
  unsigned contact_mask = 0;
  std::array<Vector3d, kNumStandardLimbs> limb_target =
      detail::zero_array<Vector3d, kNumStandardLimbs>();  ///< p^d [m]
  std::array<Vector3d, kNumStandardLimbs> limb_true =
      detail::zero_array<Vector3d, kNumStandardLimbs>();  ///< limb-end position, ground truth [m]
  std::array<Vector3d, kNumStandardLimbs> limb_compliance =
      detail::zero_array<Vector3d, kNumStandardLimbs>();  ///< p^c - p^d (damping) [m]
  std::array<Vector6d, kMaxLimbs> limb_desired =
      detail::zero_array<Vector6d, kMaxLimbs>();  ///< w_i^d, limb-end frame
  std::array<Vector6d, kMaxLimbs> limb_measured =
      detail::zero_array<Vector6d, kMaxLimbs>();  ///< w_i^a, limb-end frame
  /// Force of the environment on each limb (contacts and grasp welds), world [N], ground truth.
  std::array<Vector3d, kNumStandardLimbs> limb_force_true =
      detail::zero_array<Vector3d, kNumStandardLimbs>();
  WholeBodyStatus status = WholeBodyStatus::kOk;
  WholeBodyStageTimes times;
};

struct ReplayLog;

struct HumanoidRunResult {
  std::string name;
  bool fell = false;
  std::string fall_reason;  ///< empty, or what touched / how far it tilted
  double fall_time = 0.0;   ///< [s]
  /// The physics stopped being trustworthy (a MuJoCo warning: bad qacc, a full contact buffer,
  /// ...; or a non-finite state): the run stopped there and its figures mean nothing.
  bool diverged = false;
  std::string diverged_reason;
  double diverged_time = 0.0;  ///< [s]
  bool reached_end = false;    ///< the run lasted its whole duration (no fall, no divergence)
  int log_every = 1;           ///< the log holds every log_every-th cycle
  double max_tilt_deg = 0.0;
  double final_com_error = 0.0;     ///< |c^true - c^ref| at the end [m]
  double max_com_error = 0.0;       ///< max |c^true - c^d| [m]
  double max_estimate_error = 0.0;  ///< max |c^a (estimate) - c^true| [m]
  /// RMS over the cycles in contact of |f^d - f^a| per limb [N] (0 for a limb never in contact).
  std::array<double, kNumStandardLimbs> wrench_rms{};
  double sim_time = 0.0;         ///< [s]
  double realtime_factor = 0.0;  ///< simulated time / wall time (physics, control, logging)
  double update_p50 = 0.0, update_p99 = 0.0, update_max = 0.0;  ///< update() [us]
  int not_ok = 0;                                               ///< cycles whose status was not kOk
  int holding = 0;  ///< cycles that held the last command
  /// Cycles with a kDegraded / kHolding status while the fault was active or within 0.1 s of
  /// its end, and the first message of such a cycle (static text) ("" without a fault).
  int fault_degraded = 0, fault_holding = 0;
  std::string fault_message;
  /// Per limb: peak |f| of the environment on the limb (contacts and grasp welds, ground truth)
  /// [N]; for the hands, the peak normal force (surface contacts: along the contact normal;
  /// grasps: the whole grip force) [N].
  std::array<double, kNumStandardLimbs> peak_force{};
  std::array<double, kNumStandardLimbs> peak_normal_force{};
  int grasps = 0, grasp_slips = 0, grasp_misses = 0;  ///< engaged / slipped / missed grasps
  double max_grasp_release_force = 0.0;  ///< largest grip force at a planned release [N]
  /// Largest distance of a hand's grasp site from its bar's contact frame when its grip engaged
  /// [m] (GraspOptions::capture_distance is the limit; a grip that starts held counts 0).
  double max_grasp_engage_distance = 0.0;
  /// Per limb: its grasps held the other way round along their bars (MotionFit::reverse_grasps),
  /// because no start was found with them as the motion writes them.
  std::array<bool, kNumStandardLimbs> grasps_reversed{};
  /// Paper Sec. V-F, means over the run from the ground truth (q, qdot of MuJoCo) [kg m^2/s]:
  /// |I_base w - I w|, |I_all qdot - I w| and |I w - I alphadot|, with w the base angular
  /// velocity (world), I_all the angular rows of the centroidal momentum matrix, I_base its base
  /// block, I = diag(controller.planner.inertia) and alphadot the ZYX Euler-angle rates.
  double momentum_base_error = 0.0, momentum_all_error = 0.0, momentum_euler_error = 0.0;
  /// |I_all qdot - I w| of the IK's commanded motion (q_cmd over one control period) [kg m^2/s].
  double momentum_commanded_error = 0.0;
  /// Paper Sec. V-G, means over the run: |w^p - w^p'| of the planned resultant wrench's
  /// projection and the same for the desired resultant (force [N], moment [N m]).
  double planned_projection_force = 0.0, planned_projection_moment = 0.0;
  double desired_projection_force = 0.0, desired_projection_moment = 0.0;
  /// Sec. V-G, means over the run: |dw| of the centroidal feedback (eq. 11; force [N], moment
  /// [N m]), |c''^d| [m/s^2] and |I alpha'^d| (the angular momentum of r^d under the
  /// approximation (6)) [kg m^2/s].
  double mean_feedback_force = 0.0, mean_feedback_moment = 0.0;
  double mean_com_acceleration = 0.0, mean_angular_momentum = 0.0;
  /// Time per cycle of the planner stage (ControllerOutput::times.reference + preview: the
  /// preview planner's pull and step, or the MPC planner's plan() with its solve) p50 and max
  /// [us] and its sum [s]; and of the centroidal control (times.total, Table IV) p50 [us].
  double planner_p50 = 0.0, planner_max = 0.0, planner_total = 0.0, control_p50 = 0.0;
  /// The planner (HumanoidSimOptions::planner).
  CentroidalPlannerKind planner = CentroidalPlannerKind::kPreview;
  /// HumanoidSimOptions::mpc_rate > 0 or planner = kMpc: MPC solves, those that did not
  /// converge (the motion's references, or the MPC planner's last converged plan, were used
  /// until the next one), time per solve p50 and max [us], total [s], and the largest relative
  /// KKT error of the converged solves (planner = kMpc).
  int mpc_updates = 0, mpc_failures = 0;
  double mpc_update_p50 = 0.0, mpc_update_max = 0.0, mpc_total = 0.0, mpc_max_kkt_error = 0.0;
  /// The joints that met their force or position limits (JointLimitMonitor, ground truth), the
  /// longest torque saturation first (then the longest stay on the range).
  std::vector<JointLimitHits> joint_limits;
  std::vector<HumanoidSample> log;
  /// The browser replay's recording (HumanoidSimOptions::replay_rate > 0), else nullptr.
  std::shared_ptr<const ReplayLog> replay;
};

class MujocoRobot;
class GraspManager;

/// The closed loop of one run without its logging: the model, the robot in the scene generated
/// from the motion, the whole-body controller reset on the robot standing in its first contacts.
/// step() is one control cycle (push when due, read, C^d and limb targets from the motion, update,
/// write, advance) and allocates nothing, like the controller it drives.
class HumanoidLoop {
 public:
  /// Builds and settles everything (allocates). Throws like run_humanoid().
  HumanoidLoop(const motion::Motion& motion, const HumanoidSimOptions& options);
  ~HumanoidLoop();
  HumanoidLoop(const HumanoidLoop&) = delete;
  HumanoidLoop& operator=(const HumanoidLoop&) = delete;

  /// One control period. noexcept, allocation-free.
  const WholeBodyOutput& step() noexcept;

  double time() const noexcept { return t_; }  ///< time of the next step's C^d [s]
  double start_time() const noexcept { return t0_; }
  const robot::RobotModel& model() const noexcept { return *model_; }
  MujocoRobot& robot() noexcept { return *robot_; }
  const WholeBodyController& controller() const noexcept { return *wbc_; }
  const WholeBodyInput& input() const noexcept;
  const contact::ContactSet& contacts() const noexcept;
  unsigned contact_mask() const noexcept;
  const motion::ReferenceTimeline& timeline() const noexcept;
  /// The motion as it runs: the input fitted to the robot (DescribedRobot::motion_fit()).
  const motion::Motion& motion() const noexcept { return *motion_; }
  const robot::DescribedRobot& robot_description() const noexcept { return *described_; }
  const WholeBodyControllerParams& params() const noexcept { return params_; }
  /// The simulated grips (nullptr when the motion has no grasp).
  const GraspManager* grasps() const noexcept;
  /// The MPC feeding the planner's references (nullptr unless HumanoidSimOptions::mpc_rate > 0),
  /// and the time of each of its solves so far [us].
  const MpcReferenceSource* mpc() const noexcept;
  /// The MPC planning in place of the preview planner (nullptr unless HumanoidSimOptions::planner
  /// is kMpc).
  const MpcPlanner* mpc_planner() const noexcept;
  /// The time of each MPC solve so far, of either of the two above [us].
  const std::vector<double>& mpc_update_times() const noexcept;
  /// The start: the configuration the initial posture search solved (CoM and base orientation
  /// of the first reference, the first contacts and ready hands on their targets within 0.1 mm
  /// and 0.1 mrad), which the robot is set to and settles in before the first step.
  const robot::Configuration& start_configuration() const noexcept;
  /// Per limb: true when its grasps are held the other way round along their bars (no start was
  /// found with the bars held as the motion writes them; MotionFit::reverse_grasps).
  bool grasps_reversed(int limb) const noexcept;

 private:
  struct Impl;

  const motion::Motion* motion_;
  HumanoidSimOptions options_;
  WholeBodyControllerParams params_;
  std::unique_ptr<robot::DescribedRobot> described_;
  std::shared_ptr<const robot::RobotModel> model_;
  std::unique_ptr<Impl> impl_;
  std::unique_ptr<MujocoRobot> robot_;
  std::unique_ptr<WholeBodyController> wbc_;
  SensorReadings sensors_;
  double t0_ = 0.0, t_ = 0.0, dt_ = 0.002;
  bool pushed_ = false;
  double frozen_value_ = 0.0;
  bool frozen_set_ = false;
};

/// Runs `motion` on the humanoid. Throws std::invalid_argument / std::runtime_error for a motion
/// it cannot run (a centroidal-only motion, missing model files, a scene MuJoCo rejects).
HumanoidRunResult run_humanoid(const motion::Motion& motion, const HumanoidSimOptions& options);

/// The log as CSV (header row names the columns). Throws std::runtime_error on I/O errors.
void write_humanoid_csv(const HumanoidRunResult& result, const std::string& path);

/// The summary as one JSON object (the keys of mcpc-sim's output, docs/mujoco.md): valid JSON
/// whatever the motion's name holds, null for a non-finite figure, "outcome" from
/// humanoid_outcome(result, com_tolerance).
std::string humanoid_summary_json(const HumanoidRunResult& result, double com_tolerance = 0.05);

}  // namespace mcpc::sim
