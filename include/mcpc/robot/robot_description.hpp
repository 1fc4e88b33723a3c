// Robot description files: what makes a URDF a robot mcpc can run (format, field by field:
// docs/robots.md). The URDF gives the links, joints and masses; the description says which links
// are the limb ends and where their contact frames, F/T sensors, grasp frames and the IMU are, the
// nominal posture, the joints to lock, the servo gains of the simulated robot, the contact
// parameters, and how the paper's motions are fitted to the robot's size.
//
// Two layers:
// - RobotDescription: the file's content, parsed and checked on its own (types, ranges, unknown
//   keys). Parsing lives in src/io/robot_description.cpp; yaml-cpp is not exposed.
// - DescribedRobot: the description resolved against its URDF: the RobotModel (with the
//   description's frames added and its locked joints made rigid), the nominal posture, and the
//   quantities the controller and the simulation take from the robot (mass, composite inertia,
//   payload masses below each F/T sensor, the gain scale). Unknown joint or link names are
//   errors that name the description's file, line and key, never skipped.
#pragma once

#include "mcpc/config/abi.hpp"

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "mcpc/hal/limb.hpp"
#include "mcpc/math/pose.hpp"
#include "mcpc/math/types.hpp"
#include "mcpc/robot/robot_model.hpp"

namespace mcpc::robot {

/// Largest robot description accepted [bytes] (a humanoid's is 2-5 KB).
inline constexpr std::size_t kMaxRobotDescriptionBytes = 1u << 20;

/// A malformed or inconsistent robot description. what() reads "<file>:<line>: <key>: <message>"
/// (line 1-based, 0 when unknown), like the motion files' errors.
class RobotDescriptionError : public std::runtime_error {
 public:
  RobotDescriptionError(const std::string& what, int line, const std::string& key)
      : std::runtime_error(what), line_(line), key_(key) {}
  int line() const noexcept { return line_; }
  const std::string& key() const noexcept { return key_; }

 private:
  int line_;
  std::string key_;
};

/// Where a value came from in the description (for errors found after parsing).
struct DescriptionKey {
  int line = 0;     ///< 1-based, 0 when unknown
  std::string key;  ///< key path, e.g. "limbs.left_foot.ft.link"
};

/// A frame of the description: a pose in a URDF link.
struct FrameSpec {
  bool present = false;
  std::string link;  ///< URDF link
  Pose pose;         ///< link frame -> this frame
  /// Name of the frame in the RobotModel: the link itself when the pose is the identity and no
  /// name was given, otherwise `name` (default "<limb>_<role>", e.g. "left_foot_end").
  std::string name;
  DescriptionKey at;  ///< the `link` key
};

/// One limb end (mcpc::Limb order).
struct LimbDescription {
  bool present = false;
  /// Contact frame: origin at the sole or palm centre, z along the contact normal pointing from
  /// the environment into the limb (the ContactSpec convention).
  FrameSpec end;
  /// Contact polygon (sole, palm) in the end frame's xy plane, counter-clockwise [m]; empty when
  /// the description gives none (no collision box, no motion fit of this limb's polygons).
  std::vector<Eigen::Vector2d> contact;
  DescriptionKey contact_at;
  /// 6-axis F/T sensor frame (absent: no sensor on this limb).
  FrameSpec ft;
  /// Links whose weight the sensor carries (between the sensor and the environment), all with
  /// mass; `payload_subtree`: every link with mass in the subtree of ft.link (ft.link included).
  std::vector<std::string> payload;
  bool payload_subtree = false;
  DescriptionKey payload_at;
  /// Grasp frame (origin on the axis of a held bar, y along it, z from the bar into the hand:
  /// the ContactSpec grasp convention); absent: the limb does not grasp.
  FrameSpec grasp;
  /// Width of the grip along the bar [m] (the simulated hinge's pivots sit +-width/2 from the
  /// grasp frame origin).
  double grasp_width = 0.08;
  /// Hands: the limb takes the rotation a contact leaves free (motion::ContactSpec::
  /// free_rotation: about a palm's normal, a bar's axis) where its posture puts it, instead of
  /// the contact frame's. For a wrist that has no such rotation to give (Atlas's 2-axis wrist:
  /// a palm turned about its normal rolled the torso and overloaded the stance hip).
  bool free_rotation = false;
};

/// One group of the simulated robot's position servos.
struct ServoGroup {
  /// Joint names; '*' matches any run of characters ("l_leg_*"). Each joint of the model must
  /// match exactly one group.
  std::vector<std::string> joints;
  /// "" for explicit gains, else the reference class whose gains are scaled by the rule
  /// (ServoClass below): "leg", "waist", "arm" or "wrist".
  std::string like;
  /// Explicit values (used when `like` is empty; with `like`, a value >= 0 overrides the scaled
  /// class value): kp [N m/rad], kd [N m s/rad], armature [kg m^2], damping [N m s/rad].
  double kp = -1.0, kd = -1.0, armature = -1.0, damping = -1.0;
  DescriptionKey at;
};

/// The reference servo classes: the mcpc humanoid's (105 kg) position servos.
struct ServoClass {
  const char* name;
  double kp, kd, armature, damping;
};
inline constexpr ServoClass kServoClasses[] = {
    {"leg", 30000.0, 300.0, 1.2, 20.0},
    {"waist", 6000.0, 200.0, 1.0, 20.0},
    {"arm", 1500.0, 40.0, 0.3, 5.0},
    {"wrist", 500.0, 10.0, 0.08, 1.0},
};

/// Mass of the robot the paper's gains were tuned for (HRP-5P, Appendix A; the mcpc humanoid
/// has the same) [kg]: the reference of the gain rule.
inline constexpr double kReferenceMass = 105.0;

/// The robot's contact with the environment in the simulation (its collision boxes).
struct ContactDescription {
  std::array<double, 3> friction = {1.0, 0.02, 0.001};  ///< sliding [-], torsional, rolling [m]
  std::array<double, 2> solref = {0.005, 1.0};          ///< time constant [s], damping ratio
  std::array<double, 3> solimp = {0.95, 0.99, 0.001};   ///< MuJoCo solimp
  int condim = 6;
  double thickness = 0.02;  ///< collision box depth behind a sole or palm polygon [m]
};

/// The simulated model (MuJoCo).
struct MujocoDescription {
  /// A robot-only MJCF of your own (relative to the description file); empty: the model is
  /// generated from the URDF and this description (mcpc/mujoco/robot_mjcf.hpp).
  std::string model;
  /// With your own model: the robot geoms allowed to touch the environment per limb, the body
  /// that holds a grasped bar per limb, the default class of the contact geoms, the F/T sites
  /// per limb, the IMU and grasp sites (default: the frames' names).
  std::array<std::vector<std::string>, kNumStandardLimbs> limb_geoms;
  std::array<std::string, kNumStandardLimbs> grasp_bodies;
  std::string contact_class;
  std::array<std::string, kNumStandardLimbs> ft_sites;
  std::array<std::string, kNumStandardLimbs> grasp_sites;
  std::string imu_site;
  double timestep = 0.002;  ///< the model's own timestep [s] (the simulation may override it)
  /// Robot meshes drawn from the URDF's <visual> ("visual", where MuJoCo can read them, else
  /// <collision>) or <collision> ("collision") elements; "none" draws nothing.
  std::string meshes = "visual";
  DescriptionKey at;
};

/// How the paper's motion files (written for the mcpc humanoid) are fitted to this robot
/// (docs/robots.md, "Motions on your robot"). NaN: derived from the robot.
struct MotionFitDescription {
  /// CoM height over the soles the robot walks with [m]; the motions' vertical offsets and hand
  /// contacts move by com_height - kMotionComHeight. NaN: the posture's CoM height.
  double com_height = std::numeric_limits<double>::quiet_NaN();
  /// Lateral distance between the feet [m]; foot contacts' y scale by foot_spacing /
  /// kMotionFootSpacing. NaN: the posture's distance between the sole frames.
  double foot_spacing = std::numeric_limits<double>::quiet_NaN();
  /// Vertical shift of the hand contacts [m]. NaN: com_height - kMotionComHeight.
  double hand_height_offset = std::numeric_limits<double>::quiet_NaN();
  /// Lateral shift of the hand contacts away from the middle [m] (default 0).
  double hand_lateral_offset = 0.0;
  /// Shift of the hand contacts forward, along the motion's heading [m] (default 0).
  double hand_forward_offset = 0.0;
  /// The same shifts for grasp contacts (rails, rungs) [m]. NaN: the hand_* value.
  double grasp_height_offset = std::numeric_limits<double>::quiet_NaN();
  double grasp_lateral_offset = std::numeric_limits<double>::quiet_NaN();
  double grasp_forward_offset = std::numeric_limits<double>::quiet_NaN();
  DescriptionKey at;
};

/// The sizes the paper's motion files are written for (the mcpc humanoid's).
inline constexpr double kMotionComHeight = 0.95;   ///< CoM over the soles [m]
inline constexpr double kMotionFootSpacing = 0.2;  ///< feet at y = +-0.1 m
inline constexpr double kMotionSoleLength = 0.24;  ///< sole x size [m]
inline constexpr double kMotionSoleWidth = 0.14;   ///< sole y size [m]

/// The parsed file.
struct RobotDescription {
  std::string source;  ///< the file (or the source name of a string)
  std::string name;
  std::string urdf;  ///< resolved path (relative paths are relative to the description's folder)
  DescriptionKey urdf_at;
  std::array<LimbDescription, kNumStandardLimbs> limbs;
  FrameSpec imu;
  /// Nominal posture: joint values [rad or m] (other joints at 0 clamped into their limits),
  /// then, when crouch_com_height is finite, bent along crouch_direction (joint: rate) until the
  /// CoM is crouch_com_height above the mean of the feet's end frames.
  std::vector<std::pair<std::string, double>> posture;
  std::vector<DescriptionKey> posture_at;
  double crouch_com_height = std::numeric_limits<double>::quiet_NaN();
  std::vector<std::pair<std::string, double>> crouch_direction;
  std::vector<DescriptionKey> crouch_at;
  DescriptionKey crouch_height_at;
  /// Joints made rigid at a value (gone from the model, the HAL and the simulated robot).
  std::vector<LockedJoint> locked;
  std::vector<DescriptionKey> locked_at;
  std::vector<ServoGroup> servos;
  DescriptionKey servos_at;
  ContactDescription contact;
  MujocoDescription mujoco;
  MotionFitDescription motion_fit;
  /// Planner inertia diagonal I of eq. (6) [kg m^2]; NaN: the composite inertia about the CoM in
  /// the posture (its diagonal in the base frame).
  Vector3d planner_inertia = Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  DescriptionKey planner_inertia_at;
  /// Contact-phase damper K_d of both feet (Table II's diag(1e4 x3, 100 x3) in the damping
  /// control) [N s/m x3, N m s/rad x3], used as given (not scaled by the gain rule). NaN: Table
  /// II times gain_scale().
  Vector6d foot_contact_kd = Vector6d::Constant(std::numeric_limits<double>::quiet_NaN());
  DescriptionKey foot_contact_kd_at;
};

/// Reads and checks a description file (types, ranges, unknown and repeated keys). Throws
/// RobotDescriptionError naming the file, line and key.
RobotDescription load_robot_description(const std::string& path);
/// The same from YAML text; relative paths resolve against `base_dir`.
RobotDescription load_robot_description_string(const std::string& yaml, const std::string& source,
                                               const std::string& base_dir = ".");

/// The description resolved against its URDF.
class DescribedRobot {
 public:
  /// Loads the URDF (with the description's frames and locked joints), resolves every name and
  /// computes the posture and the derived quantities. Throws RobotDescriptionError naming the
  /// description's file, line and key (unknown link or joint, a payload without mass, an
  /// inconsistent crouch, a URDF the loader rejects, ...).
  explicit DescribedRobot(RobotDescription description);
  /// load_robot_description(path) then the above.
  static DescribedRobot from_file(const std::string& path);

  const RobotDescription& description() const noexcept { return d_; }
  const RobotModel& model() const noexcept { return *model_; }
  /// The model, shared (it outlives this object for as long as a holder keeps it).
  const std::shared_ptr<const RobotModel>& shared_model() const noexcept { return model_; }

  /// Model frame names of limb `l` ("" when absent).
  const std::string& end_frame(int l) const;
  const std::string& ft_frame(int l) const;
  const std::string& grasp_frame(int l) const;
  /// Payload links of limb l's F/T sensor (resolved: the subtree's links with mass).
  const std::vector<std::string>& payload(int l) const;
  double payload_mass(int l) const;
  const std::string& imu_frame() const noexcept { return d_.imu.name; }

  /// Nominal posture (model joint order).
  const Eigen::VectorXd& posture() const noexcept { return posture_; }
  /// In the posture with the base at the origin and upright: CoM [m], its height above the mean
  /// of the feet's end frames [m], composite inertia about the CoM (base = world axes) [kg m^2].
  const Vector3d& posture_com() const noexcept { return com_; }
  double com_height() const noexcept { return com_height_; }
  const Matrix3d& composite_inertia() const noexcept { return inertia_; }
  /// Planner inertia diagonal: the description's, else the composite inertia's diagonal.
  Vector3d planner_inertia() const;
  /// The gain rule's factor: total mass (to the gram) / kReferenceMass. To the gram: the mcpc
  /// humanoid's link masses sum to 105.00000000000003 kg, and a factor 1 + 2e-16 changed its
  /// scaffold_wall run in the sixth digit.
  double gain_scale() const noexcept {
    return std::round(model_->total_mass() * 1000.0) / 1000.0 / kReferenceMass;
  }
  /// Motion fit values with the defaults filled in (docs/robots.md).
  double fit_com_height() const;
  double fit_foot_spacing() const;
  double fit_hand_height_offset() const;
  /// The grasp shifts with their defaults (the hand ones) filled in [m].
  double fit_grasp_height_offset() const;
  double fit_grasp_lateral_offset() const;
  double fit_grasp_forward_offset() const;

  /// Servo gains of model joint j after the rule (kp, kd, armature, damping).
  struct Servo {
    double kp, kd, armature, damping;
  };
  Servo servo(int j) const;
  bool has_servos() const noexcept { return !servo_.empty(); }

  /// Throws RobotDescriptionError at `at` ("<file>:<line>: <key>: <message>").
  [[noreturn]] void fail(const DescriptionKey& at, const std::string& message) const;

 private:
  void resolve_frames();
  void resolve_payloads();
  void compute_posture();
  void resolve_servos();

  RobotDescription d_;
  std::shared_ptr<const RobotModel> model_;
  std::array<std::vector<std::string>, kNumStandardLimbs> payload_;
  std::array<double, kNumStandardLimbs> payload_mass_{};
  Eigen::VectorXd posture_;
  Vector3d com_ = Vector3d::Zero();
  double com_height_ = 0.0;
  Matrix3d inertia_ = Matrix3d::Zero();
  std::vector<Servo> servo_;
};

/// The model frames that a description's key refers to, for messages: "limbs.left_foot.end".
std::string limb_key(int limb, const char* field);

/// True when `name` matches `pattern` ('*' matches any run of characters).
bool glob_match(const std::string& pattern, const std::string& name) noexcept;

}  // namespace mcpc::robot
