// Robot model: a floating-base kinematic tree read from URDF (urdfdom), stored flat.
//
// The tree is stored as arrays indexed by body (parent index, fixed placement, joint axis, mass
// properties), with parents before children, so that kinematics is one forward loop and one
// backward loop over contiguous memory. The layer is the description only (pinocchio's Model);
// workspaces live in Kinematics and WholeBodyIk.
//
// Bodies: the URDF root link (the floating base) and every link attached by a movable joint
// (revolute, continuous, prismatic). Links attached by fixed joints are lumped into the body they
// are rigidly attached to (mass, CoM and inertia combined) and remain available as frames.
// Every URDF link is a frame; sensor frames are frames named in LoadOptions.
// Joint i moves body i + 1, so joint i has velocity index kBaseDof + i.
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"
#include "mcpc/config/params.hpp"

#include <Eigen/Dense>
#include <cstddef>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "mcpc/math/pose.hpp"
#include "mcpc/math/types.hpp"
#include "mcpc/robot/configuration.hpp"

namespace mcpc::robot {

enum class JointType { kRevolute, kPrismatic };

/// One rigid body of the flat tree.
struct Body {
  int parent = -1;                   ///< parent body index, -1 for the floating base
  Pose placement;                    ///< parent body frame -> this body's frame at joint position 0
  Vector3d axis = Vector3d::Zero();  ///< joint axis in this body's frame (unit); zero for the base
  JointType type = JointType::kRevolute;
  double mass = 0.0;                    ///< [kg], fixed children included
  Vector3d com = Vector3d::Zero();      ///< [m] centre of mass in this body's frame
  Matrix3d inertia = Matrix3d::Zero();  ///< [kg m^2] about the CoM, in this body's frame
};

/// One movable joint (the joint of body `body`).
struct Joint {
  std::string name;
  int body = 0;
  JointType type = JointType::kRevolute;
  Vector3d axis = Vector3d::UnitZ();                          ///< in the child body frame
  double lower = -std::numeric_limits<double>::infinity();    ///< [rad] or [m]
  double upper = std::numeric_limits<double>::infinity();     ///< [rad] or [m]
  double velocity = std::numeric_limits<double>::infinity();  ///< [rad/s] or [m/s], |qdot| max
  double effort = std::numeric_limits<double>::infinity();    ///< [N m] or [N]
  double damping = 0.0;  ///< [N m s/rad] from <dynamics>, informative
};

/// One frame: a URDF link (possibly lumped into a body) with its own inertial data kept.
struct Frame {
  std::string name;
  int body = 0;
  Pose placement;  ///< body frame -> this frame
  /// The frame of the parent URDF link (or, for LoadOptions::extra_frames, the frame it is
  /// attached to); -1 for the root link.
  int parent = -1;
  bool has_inertial = false;
  double mass = 0.0;                    ///< [kg] of this URDF link alone
  Vector3d com = Vector3d::Zero();      ///< [m] in this frame
  Matrix3d inertia = Matrix3d::Zero();  ///< [kg m^2] about its CoM, in this frame
};

enum class SensorType { kForceTorque, kImu };

struct Sensor {
  std::string name;
  SensorType type = SensorType::kForceTorque;
  int frame = 0;
};

/// Deepest element nesting a URDF may have. URDF itself nests about 6 deep (robot > link >
/// visual > geometry > mesh); the parser (TinyXML) recurses once per level, and 50 000 levels
/// overflowed the stack. 64 leaves room for extensions and keeps the recursion to a few tens of
/// KB of stack, within any thread's.
inline constexpr int kMaxUrdfDepth = 64;
/// Largest URDF accepted [bytes] (the humanoid's is 22 KB; meshes are separate files). A file is
/// read only up to this, so /dev/zero or a runaway file cannot exhaust memory.
inline constexpr std::size_t kMaxUrdfBytes = 16u << 20;

/// A frame added to the model at a fixed pose in an existing frame (e.g. a sole centre defined
/// in a robot description rather than in the URDF).
struct ExtraFrame {
  std::string name;    ///< must not be a URDF link or another extra frame
  std::string parent;  ///< an existing frame (URDF link or an earlier extra frame)
  Pose pose;           ///< parent frame -> this frame
};

/// A movable joint made rigid at a position (the RobotModel then has no such joint).
struct LockedJoint {
  std::string name;    ///< a revolute, continuous or prismatic joint of the URDF
  double value = 0.0;  ///< [rad] or [m], within the joint's limits
};

/// Options of the URDF loader (its Params). All checks throw std::invalid_argument naming the
/// offending link, joint, frame or value.
struct LoadOptions {
  /// Expected total mass [kg]; <= 0 disables the check.
  double expected_total_mass = 0.0;
  /// Allowed relative deviation of the total mass from expected_total_mass.
  double total_mass_tolerance = 0.05;
  /// Names of the frames carrying 6-axis force/torque sensors (must exist).
  std::vector<std::string> force_torque_frames;
  /// Names of the frames carrying IMUs (must exist).
  std::vector<std::string> imu_frames;
  /// Frames added after the URDF's links, in order (sensor frames may name them).
  std::vector<ExtraFrame> extra_frames;
  /// Joints treated as fixed at the given position (their links join the parent's body).
  std::vector<LockedJoint> locked_joints;
  /// Smallest admissible body mass [kg] and principal inertia [kg m^2].
  double min_body_mass = 1e-6;
  double min_principal_inertia = 1e-12;

  /// Throws std::invalid_argument ("LoadOptions.<field> = <value>: must be <rule> [<unit>]").
  void validate() const {
    param::finite("LoadOptions", "expected_total_mass", expected_total_mass, "kg");
    param::positive("LoadOptions", "total_mass_tolerance", total_mass_tolerance);
    param::non_negative("LoadOptions", "min_body_mass", min_body_mass, "kg");
    param::non_negative("LoadOptions", "min_principal_inertia", min_principal_inertia, "kg m^2");
  }
};

class RobotModel {
 public:
  /// Loads a URDF file. Throws std::invalid_argument on parse errors (including a file larger
  /// than kMaxUrdfBytes or nested deeper than kMaxUrdfDepth) and failed sanity checks
  /// (missing or zero masses, non-positive-definite inertias, NaN or infinite values, zero joint
  /// axes, inverted limits, unsupported joint types, joints that do not form a tree, total mass
  /// off, unknown sensor frames).
  static RobotModel from_urdf_file(const std::string& path, const LoadOptions& options = {});
  /// Same from an XML string.
  static RobotModel from_urdf_string(const std::string& xml, const LoadOptions& options = {});

  const std::string& name() const noexcept { return name_; }
  int num_bodies() const noexcept { return static_cast<int>(bodies_.size()); }
  int num_joints() const noexcept { return static_cast<int>(joints_.size()); }
  /// Velocity dimension: kBaseDof + num_joints().
  int num_velocities() const noexcept { return kBaseDof + num_joints(); }
  int num_frames() const noexcept { return static_cast<int>(frames_.size()); }
  double total_mass() const noexcept { return total_mass_; }

  const Body& body(int i) const noexcept { return bodies_[static_cast<std::size_t>(i)]; }
  const Joint& joint(int i) const noexcept { return joints_[static_cast<std::size_t>(i)]; }
  const Frame& frame(int i) const noexcept { return frames_[static_cast<std::size_t>(i)]; }
  const std::string& body_name(int i) const noexcept {
    return body_names_[static_cast<std::size_t>(i)];
  }
  const std::vector<Sensor>& sensors() const noexcept { return sensors_; }

  /// Index lookups; -1 when the name is unknown.
  int find_frame(std::string_view name) const noexcept;
  int find_joint(std::string_view name) const noexcept;
  int find_body(std::string_view name) const noexcept;
  int find_sensor(std::string_view name) const noexcept;
  /// Whether `ancestor` is `frame` itself or lies on the chain from the root link to `frame` in
  /// the URDF link tree (Frame::parent): what is distal to a frame is its descendants. False for
  /// indices out of range.
  bool frame_on_chain(int ancestor, int frame) const noexcept;

  /// Index lookups that throw std::invalid_argument("unknown frame 'x'") for unknown names.
  int frame_index(std::string_view name) const;
  int joint_index(std::string_view name) const;

  /// Joint positions with every joint at 0 clamped into its limits.
  Eigen::VectorXd neutral_joints() const;
  /// A configuration with the base at the origin and neutral_joints().
  Configuration neutral_configuration() const;

 private:
  RobotModel() = default;
  friend class UrdfLoader;

  std::string name_;
  std::vector<Body> bodies_;
  std::vector<std::string> body_names_;
  std::vector<Joint> joints_;
  std::vector<Frame> frames_;
  std::vector<Sensor> sensors_;
  double total_mass_ = 0.0;
};

}  // namespace mcpc::robot

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/robot/detail/robot_model_impl.hpp"
#endif
