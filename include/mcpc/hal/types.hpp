// Hardware abstraction: the data a joint-position-controlled humanoid gives (encoders, a 6-axis
// force/torque sensor per limb, a trunk IMU; Sec. V-A-1 of the paper) and takes (joint position
// commands). Everything is fixed-size plain data: copying a reading never allocates.
#pragma once

#include "mcpc/config/abi.hpp"

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>

#include "mcpc/hal/limb.hpp"
#include "mcpc/math/types.hpp"

namespace mcpc {

/// Compile-time capacity of the joint arrays; a layout uses num_joints <= kMaxJoints.
inline constexpr int kMaxJoints = 64;

/// Pose of a F/T sensor frame expressed in its limb-end frame (configuration, not per-cycle data).
struct SensorPlacement {
  Vector3d position = Vector3d::Zero();      ///< sensor origin in the limb-end frame [m]
  Matrix3d rotation = Matrix3d::Identity();  ///< sensor axes in the limb-end frame
};

/// One 6-axis F/T reading in the *sensor* frame: the wrench the environment (the distal side of
/// the sensor) exerts on the robot, moment about the sensor origin. No gravity compensation of the
/// mass between sensor and limb end is applied anywhere in the HAL.
struct ForceTorqueReading {
  Vector3d force = Vector3d::Zero();   ///< [N], sensor frame
  Vector3d moment = Vector3d::Zero();  ///< [N m], sensor frame, about the sensor origin
};

/// The reading of `r` expressed in the limb-end frame, moment about the limb-end origin:
/// f_l = R_s f_s, n_l = R_s n_s + p_s x f_l  (R_s, p_s: the placement). Returns [force; moment].
inline Vector6d ft_to_limb_frame(const ForceTorqueReading& r,
                                 const SensorPlacement& placement) noexcept {
  const Vector3d f = detail::mat3_vec(placement.rotation, r.force.data());
  return detail::join6(
      f, detail::mat3_vec(placement.rotation, r.moment.data()) + placement.position.cross(f));
}

/// Trunk IMU reading.
struct ImuReading {
  /// Orientation of the IMU frame in the world frame (unit quaternion, w first in Eigen's storage
  /// order x, y, z, w).
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Vector3d angular_velocity = Vector3d::Zero();  ///< gyro, IMU frame [rad/s]
  /// Accelerometer: specific force (acceleration minus gravity), IMU frame [m/s^2]; at rest it
  /// reads (0, 0, +9.81) for an upright IMU.
  Vector3d linear_acceleration = Vector3d::Zero();
};

/// Sizes and sensor placements of one robot (fixed at construction of the robot interface).
struct HalLayout {
  int num_joints = 0;                 ///< encoders and joint commands, <= kMaxJoints
  int num_limbs = kNumStandardLimbs;  ///< limbs with F/T sensors, <= kMaxLimbs
  std::array<SensorPlacement, kMaxLimbs> ft_placement{};  ///< per limb

  /// Throws std::invalid_argument naming the field and value.
  void validate() const {
    if (num_joints < 0 || num_joints > kMaxJoints) {
      throw std::invalid_argument("HalLayout.num_joints = " + std::to_string(num_joints) +
                                  " outside [0, " + std::to_string(kMaxJoints) + "]");
    }
    if (num_limbs < 0 || num_limbs > kMaxLimbs) {
      throw std::invalid_argument("HalLayout.num_limbs = " + std::to_string(num_limbs) +
                                  " outside [0, " + std::to_string(kMaxLimbs) + "]");
    }
    for (int i = 0; i < num_limbs; ++i) {
      const SensorPlacement& p = ft_placement[static_cast<std::size_t>(i)];
      const Matrix3d err = detail::mat3t_mat3(p.rotation, p.rotation) - Matrix3d::Identity();
      if (!p.position.allFinite() || !p.rotation.allFinite() || err.norm() > 1e-6 ||
          p.rotation.determinant() < 0.0) {
        throw std::invalid_argument("HalLayout.ft_placement[" + std::to_string(i) +
                                    "] is not a finite rigid transform");
      }
    }
  }
};

/// Everything the robot reports in one cycle.
struct SensorReadings {
  double stamp = 0.0;  ///< acquisition time [s] (monotonic clock of the robot)
  int num_joints = 0;
  int num_limbs = 0;
  std::array<double, kMaxJoints> joint_positions{};  ///< encoder positions [rad] (or [m])
  std::array<ForceTorqueReading, kMaxLimbs> ft{};    ///< per limb, sensor frame
  ImuReading imu{};

  SensorReadings() = default;
  /// Sized for a layout (the layout must be valid).
  explicit SensorReadings(const HalLayout& layout) noexcept
      : num_joints(layout.num_joints), num_limbs(layout.num_limbs) {}
};

/// Everything the controller sends in one cycle.
struct JointCommands {
  /// Time the command was computed for [s]: the stamp of the readings it answers (the
  /// WholeBodyController: the previous command's plus one period when a reading's stamp was
  /// rejected, so it is always finite).
  double stamp = 0.0;
  int num_joints = 0;
  std::array<double, kMaxJoints> positions{};  ///< joint position targets [rad] (or [m])

  JointCommands() = default;
  explicit JointCommands(const HalLayout& layout) noexcept : num_joints(layout.num_joints) {}
};

}  // namespace mcpc
