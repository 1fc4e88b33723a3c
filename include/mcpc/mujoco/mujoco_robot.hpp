// MuJoCo backend of the HAL: a simulated joint-position-controlled humanoid behind RobotInterface
// (encoders, one 6-axis F/T sensor per limb, a trunk IMU in; joint position targets out).
//
// F/T frame and sign. MuJoCo's force/torque sensor on a site reports the wrench w_pc that the
// PARENT body exerts on the CHILD body (the body holding the site), in the site frame, moment about
// the site origin; in the humanoid the child is the jointless body below the sensor (the sole
// plate, 0.6 kg, or the hand, 0.9 kg) and the parent is the limb above it. The HAL reading is the
// wrench the distal side (that body and whatever touches it) exerts on the proximal side, about the
// same point and in the same frame. Newton's third law at the sensor cut gives w_cp = -w_pc, so
//     ForceTorqueReading = -(MuJoCo force, MuJoCo torque).
// Standing still on one foot: plate at rest, f_contact + m_plate g_vec + f_pc = 0, so the reading
// -f_pc = f_contact + m_plate g_vec: the ground reaction MINUS the plate weight. The mass below the
// sensor is NOT compensated here (the controller does that, as on the real robot).
//
// IMU: orientation = the site's attitude (MuJoCo framequat, w x y z), what an attitude filter
// delivers; gyro = angular velocity of the site in the site frame [rad/s]; accelerometer =
// specific force (a - g_vec) in the site frame [m/s^2], +g up at rest.
//
// Timing. One advance() runs control_dt / physics_dt MuJoCo steps with the latest command as the
// servo target (the MJCF's position servos run at the physics rate), then mj_forward() at the new
// state, so that readings, contacts and ground truth all describe the state being reported (after
// mj_step, MuJoCo's acceleration-stage sensors would describe the state before the last
// integration). The first physics step of a cycle reuses that mj_forward (mj_step2 with the new
// ctrl; Euler integrator), so the extra forward costs less than one step per cycle.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "mcpc/hal/robot_interface.hpp"
#include "mcpc/math/types.hpp"
#include "mcpc/robot/configuration.hpp"
#include "mcpc/sim/sensor_noise.hpp"

namespace mcpc::sim {

/// Construction parameters (plain data; validated once).
struct MujocoRobotParams {
  std::string scene_path;  ///< MJCF file; used when scene_xml is empty
  /// MJCF text (used when non-empty); relative includes are resolved against asset_dir.
  std::string scene_xml;
  std::string asset_dir = ".";  ///< directory for scene_xml's relative includes and assets
  double physics_dt = 0.001;    ///< MuJoCo timestep [s] (overrides the model's); divides control_dt
  double control_dt = 0.002;    ///< one advance() [s]
  /// HAL joint order (the RobotModel's order); each one an MJCF hinge/slide joint driven by a
  /// position servo (`general` actuator with affine bias, ctrl = target) of the same name.
  std::vector<std::string> joint_names;
  /// F/T sites in limb order (mcpc::Limb): left foot, right foot, left hand, right hand. Each site
  /// needs a MuJoCo `force` and a `torque` sensor; "" = the limb has no sensor (its reading
  /// stays zero).
  std::array<std::string, kNumStandardLimbs> ft_sites = {"l_ankle_ft", "r_ankle_ft", "l_wrist_ft",
                                                         "r_wrist_ft"};
  /// Reported in layout(): each sensor's pose in its limb-end frame (the caller fills it from its
  /// RobotModel; the backend does not use it).
  std::array<SensorPlacement, kMaxLimbs> ft_placement{};
  /// IMU site; needs a framequat (objtype site), a gyro and an accelerometer sensor.
  std::string imu_site = "imu";
  /// Robot geoms allowed to touch the environment, per limb (ground truth contact bookkeeping).
  std::array<std::vector<std::string>, kNumStandardLimbs> limb_geoms = {
      {{"l_sole_geom"},
       {"r_sole_geom"},
       {"l_palm_geom", "l_finger_geom"},
       {"r_palm_geom", "r_finger_geom"}}};
  /// Multiplies the mass and the inertia of every body of the robot (model-error experiments;
  /// joint armature is left as it is) [-].
  double mass_scale = 1.0;
  ImuNoise imu_noise;
  FtNoise ft_noise;
  EncoderNoise encoder_noise;
  std::uint64_t seed = 1;  ///< noise generator seed

  /// Throws std::invalid_argument naming the field and the value.
  void validate() const;
};

/// What really happened (EVALUATION ONLY: never feed it to a controller). World frame.
struct GroundTruth {
  double time = 0.0;                                  ///< [s]
  double total_mass = 0.0;                            ///< robot mass [kg]
  Vector3d base_position = Vector3d::Zero();          ///< [m]
  Matrix3d base_rotation = Matrix3d::Identity();      ///< base -> world
  Vector3d base_linear_velocity = Vector3d::Zero();   ///< of the base origin [m/s]
  Vector3d base_angular_velocity = Vector3d::Zero();  ///< world frame [rad/s]
  Vector3d com = Vector3d::Zero();                    ///< [m]
  Vector3d com_velocity = Vector3d::Zero();           ///< [m/s]
  Vector3d angular_momentum = Vector3d::Zero();       ///< about the CoM [kg m^2/s]
  /// Per limb: [force; moment] the environment exerts on that limb's allowed geoms, summed over
  /// their contacts, world axes, moment about the limb's F/T site origin (without a sensor: the
  /// origin of the body of its first limb geom) [N, N m].
  std::array<Vector6d, kMaxLimbs> limb_contact_wrench{};
  std::array<int, kMaxLimbs> limb_contacts{};  ///< active contacts per limb
  /// Per limb: the part of limb_contact_wrench transmitted by engaged grasp welds (same axes and
  /// point) [N, N m], and how many welds are engaged.
  std::array<Vector6d, kMaxLimbs> limb_grasp_wrench{};
  std::array<int, kMaxLimbs> limb_grasps{};
  /// Contacts of the environment with robot geoms not listed in limb_geoms, plus robot self
  /// contacts.
  int foreign_contacts = 0;
  /// Name of the robot geom of the first foreign contact (static model string; "" when none or
  /// unnamed).
  const char* first_foreign_geom = "";
  /// The other geom of that contact (the environment's, or the robot's own in a self contact).
  const char* first_foreign_other = "";
  bool first_foreign_self = false;  ///< the first foreign contact is a self contact
  /// MuJoCo warnings raised since the last reset (bad qacc, contact buffer full, ...): non-zero
  /// means the simulation cannot be trusted.
  int physics_warnings = 0;
  int num_joints = 0;
  std::array<double, kMaxJoints> joint_positions{};   ///< HAL order [rad]
  std::array<double, kMaxJoints> joint_velocities{};  ///< HAL order [rad/s]
  /// Noise-free, undelayed readings at this state (what read() returns with all noise off).
  SensorReadings sensors;

  /// Base pose and joints as a Configuration (allocates).
  robot::Configuration configuration() const;
};

/// Called before every physics step with the model, the data and the user pointer (e.g. to move
/// mocap bodies of a moving environment). Must not throw.
using PreStepHook = void (*)(const mjModel* m, mjData* d, void* user);

/// Name suffix of the second connect equality of a hinge grasp (SceneOptions::grasp_hinge).
inline constexpr const char* kGraspHingeSuffix = "_b";

/// The simulated robot. Not copyable; owns its mjModel and mjData.
class MujocoRobot final : public RobotInterface {
 public:
  /// Loads the scene and maps joints, actuators, sites and sensors. Throws std::invalid_argument
  /// (bad params, a missing joint / actuator / site / geom / sensor, naming it and the scene) or
  /// std::runtime_error (the MJCF does not load: MuJoCo's message with the file).
  explicit MujocoRobot(const MujocoRobotParams& params);
  ~MujocoRobot() override;
  MujocoRobot(const MujocoRobot&) = delete;
  MujocoRobot& operator=(const MujocoRobot&) = delete;

  const HalLayout& layout() const noexcept override { return layout_; }
  /// Latest readings (noise, bias, quantization and delay applied). Always kOk.
  HalStatus read(SensorReadings& out) noexcept override;
  /// Stores the position targets for the next advance(); kInvalidCommand (command ignored) on a
  /// size mismatch or a non-finite value. MuJoCo clamps the targets to the actuators' ctrlrange.
  HalStatus write(const JointCommands& cmd) noexcept override;

  /// Steps the physics for control_dt and takes the sensor sample of the new state.
  void advance() noexcept;
  /// Base pose and joints (HAL order; other MJCF joints at their qpos0), zero velocity, time 0,
  /// servo targets = the joints, MuJoCo warnings cleared, sensors valid for read(). Throws
  /// std::invalid_argument for a wrong joint count or non-finite values.
  void reset(const robot::Configuration& q);
  /// Instantaneous change dv [m/s] of the CoM velocity (added to every body's linear velocity via
  /// the free joint); angular momentum unchanged. Ground truth is updated at once, the sensor
  /// sample at the next advance().
  void apply_push(const Vector3d& dv_world) noexcept;
  /// Applies a force [N] at the base body's CoM and a torque [N m] (world frame) for `duration`
  /// [s] from now (physics steps starting before now + duration). Replaces a previous one.
  void set_external_wrench(const Vector3d& force, const Vector3d& torque, double duration) noexcept;
  /// Hook run before every physics step (nullptr = none).
  void set_pre_step_hook(PreStepHook hook, void* user) noexcept {
    hook_ = hook;
    hook_user_ = user;
  }

  /// Grasp welds: MuJoCo weld or connect equalities whose body1 is the body of one of a limb's
  /// limb_geoms (the scene generator writes one grasp per grasp phase, inactive). A hinge grasp
  /// (SceneOptions::grasp_hinge) is a pair of connects, the second named like the first plus
  /// kGraspHingeSuffix; it is addressed by the first one's id and engaged, released and
  /// measured as one grasp. find_weld returns that id, or -1 when there is no such grasp.
  int find_weld(const std::string& name) const noexcept;
  int weld_limb(int eq) const noexcept;  ///< limb of a grasp weld, -1 if `eq` is none
  bool weld_active(int eq) const noexcept;
  /// Whether grasp `eq` is a hinge (connect equalities) rather than a weld.
  bool weld_is_hinge(int eq) const noexcept;
  /// Engages a grasp weld at the current relative pose of its bodies (nothing moves), recomputes
  /// the state (mj_forward) and the ground truth. A hinge is placed on the axis through `point`
  /// along `axis` (world, the hand's grip axis), its two anchors `half_width` [m] either side of
  /// `point` (a weld ignores the three). False if `eq` is not a grasp weld, or for a hinge whose
  /// axis is not a finite non-zero vector or whose half width is not > 0.
  bool engage_weld(int eq, const Vector3d& point, const Vector3d& axis, double half_width) noexcept;
  /// engage_weld for a weld (false for a hinge: it needs an axis).
  bool engage_weld(int eq) noexcept;
  /// Releases an engaged grasp weld (no-op otherwise) and recomputes the state.
  void release_weld(int eq) noexcept;
  /// Wrench of an engaged grasp weld on the limb [f; moment about the limb's F/T site], world
  /// axes [N, N m], at the current state (zero when not engaged). Allocation-free.
  Vector6d weld_wrench(int eq) const noexcept;
  /// Whether environment geom `geom` collides (true: as the model says; false: with nothing).
  /// The simulated grip sets a held bar off (GraspManager): the grip is the hand's whole
  /// contact with it. False for a geom that is not the environment's. reset() sets every geom
  /// back.
  bool set_environment_geom_collides(int geom, bool collides) noexcept;
  /// A lower bound of the distance between limb `limb`'s geoms and geom `geom` [m]: per limb
  /// geom, the distance of its centre from `geom`'s axis segment (a capsule; any other type:
  /// its centre) less both bounding radii (MuJoCo's geom_rbound; a capsule's radius), the
  /// smallest. > 0: they cannot touch. +inf for a limb without geoms.
  double limb_clearance(int limb, int geom) const noexcept;

  /// EVALUATION ONLY: never feed this to a controller.
  /// The text of the first kind of MuJoCo warning raised since the last reset ("" if none).
  /// The robot installs a MuJoCo warning handler that prints to stderr (not stdout, and no
  /// MUJOCO_LOG.TXT) unless the program set its own mju_user_warning first.
  std::string last_warning() const;
  const GroundTruth& ground_truth() const noexcept { return truth_; }
  double time() const noexcept;  ///< simulation time [s]
  const MujocoRobotParams& params() const noexcept { return params_; }

  /// The Configuration stored in an MJCF keyframe (e.g. "crouch"), HAL joint order. Throws
  /// std::invalid_argument for an unknown key.
  robot::Configuration keyframe_configuration(const std::string& key) const;
  /// The ctrl of an MJCF keyframe as a command in HAL order. Throws for an unknown key.
  JointCommands keyframe_command(const std::string& key) const;

  /// For rendering and evaluation.
  const mjModel* model() const noexcept { return m_; }
  mjData* data() noexcept { return d_; }
  const mjData* data() const noexcept { return d_; }

 private:
  void load_model();
  void map_model();
  void physics_step(bool first) noexcept;  // first physics step of a cycle
  void update_truth_and_sample() noexcept;
  Vector3d limb_point(int limb) const noexcept;  // F/T site (or limb body) origin, world
  int keyframe_id(const std::string& key) const;

  MujocoRobotParams params_;
  mjModel* m_ = nullptr;
  mjData* d_ = nullptr;
  HalLayout layout_;
  int substeps_ = 1;
  std::string source_;  // scene file or "<scene_xml>" for messages

  int root_body_ = -1;
  int root_qpos_ = 0;
  int root_dof_ = 0;
  std::vector<int> joint_qpos_, joint_dof_, actuator_;
  std::array<int, kNumStandardLimbs> ft_site_{}, ft_body_{}, force_adr_{}, torque_adr_{};
  std::array<int, kNumStandardLimbs> limb_body_{};  // body of the limb's first geom (or root)
  int imu_site_ = -1, imu_quat_adr_ = -1, gyro_adr_ = -1, acc_adr_ = -1;
  // Per geom: limb index, kRobotOther for other robot geoms, kEnvironment otherwise.
  std::vector<int> geom_class_;
  std::vector<int> geom_contype_, geom_conaffinity_;  // as loaded (set_environment_geom_collides)
  std::vector<int> weld_limb_;     // per equality: limb of a grasp weld, -1 otherwise
  std::vector<int> weld_partner_;  // per equality: second connect of a hinge grasp, -1 otherwise
  mutable std::vector<mjtNum> efc_work_, qfrc_work_;  // weld_wrench() workspaces (njmax, nv)

  JointCommands command_;
  Vector3d ext_force_ = Vector3d::Zero();
  Vector3d ext_torque_ = Vector3d::Zero();
  double ext_until_ = -1.0;
  PreStepHook hook_ = nullptr;
  void* hook_user_ = nullptr;
  bool forward_valid_ = false;  // pos/vel stages of d_ computed at the current state and ctrl

  std::unique_ptr<SensorNoiseModel> noise_;
  GroundTruth truth_;
};

}  // namespace mcpc::sim
