// Kinematic estimate of the actual centroidal state r^a (the input of Controller::update) from
// what a joint-position-controlled humanoid measures (Sec. V-A: joint encoders, the trunk IMU):
//
//   base orientation  R_b = R_imu^world (R_imu^base)^T         (IMU attitude, FK of the IMU frame)
//   base position     from one limb frame in contact whose world pose is known (the contact of
//                     C^d): p_b = p_anchor - R_b p_anchor^base
//   CoM               FK of the whole model at (p_b, R_b, q)
//   CoM velocity      backward difference over dt, first-order low-pass (cutoff in Hz)
//   angular velocity  of the base: R_imu^world * gyro (the IMU's link, world frame) less the
//                     rotation rate of the IMU frame relative to the base that the encoders show,
//                     R_b log(R_rel[k] R_rel[k-1]^T) / dt with R_rel = R_imu^base (low-passed
//                     like the CoM velocity). The IMU of a humanoid sits on the trunk, above the
//                     waist joints: its gyro alone is the trunk's rate, not the base's.
//
// The anchor's orientation is not used (the IMU is trusted for attitude). update() is noexcept
// and allocation-free after construction.
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include <Eigen/Geometry>
#include <string>

#include "mcpc/hal/centroidal_state.hpp"
#include "mcpc/math/pose.hpp"
#include "mcpc/robot/configuration.hpp"
#include "mcpc/robot/kinematics.hpp"
#include "mcpc/robot/robot_model.hpp"

namespace mcpc::robot {

/// The IMU quaternion's accepted norm: a unit quaternion up to drift (it is normalized).
inline constexpr double kMinQuaternionNorm = 0.5;
inline constexpr double kMaxQuaternionNorm = 2.0;

struct StateEstimatorParams {
  std::string imu_frame = "imu";  ///< model frame of the IMU
  double dt = 0.002;              ///< period of update() [s]
  /// Cutoff of the first-order low-pass on the differentiated CoM velocity and on the
  /// differentiated rotation rate of the IMU frame relative to the base [Hz]; 0 = unfiltered.
  double velocity_cutoff = 30.0;
  /// Throws std::invalid_argument naming the field and value.
  void validate() const;
};

enum class EstimatorStatus : int {
  kOk = 0,
  /// Wrong joint count, a non-finite reading, a bad anchor frame index, or an IMU quaternion whose
  /// norm is outside [kMinQuaternionNorm, kMaxQuaternionNorm]: the previous estimate is held.
  kInvalidInput,
  /// The estimate would not be finite (an anchor so far out that the CoM's difference
  /// overflows): the previous estimate is held.
  kNonFiniteResult,
};

/// "ok", "invalid input", "non-finite result" ("unknown" otherwise).
constexpr const char* to_string(EstimatorStatus s) noexcept {
  switch (s) {
    case EstimatorStatus::kOk:
      return "ok";
    case EstimatorStatus::kInvalidInput:
      return "invalid input";
    case EstimatorStatus::kNonFiniteResult:
      return "non-finite result";
  }
  return "unknown";
}

/// What the robot measures in one cycle.
struct StateEstimatorInput {
  /// Encoder positions in model joint order [rad]; size the model's num_joints() (size it once:
  /// assigning a vector of the same size allocates nothing).
  Eigen::VectorXd joints;
  Eigen::Quaterniond imu_orientation = Eigen::Quaterniond::Identity();  ///< IMU frame -> world
  Vector3d gyro = Vector3d::Zero();  ///< angular velocity in the IMU frame [rad/s]
  /// A model frame in contact (e.g. the support sole) whose world position is anchor_world [m].
  int anchor_frame = -1;
  Vector3d anchor_world = Vector3d::Zero();
};

/// The estimate of one cycle.
struct StateEstimatorOutput {
  EstimatorStatus status = EstimatorStatus::kInvalidInput;  ///< kInvalidInput before any update
  CentroidalState state;  ///< r^a of the last good update (held when status is not kOk)
};

class KinematicStateEstimator {
 public:
  /// Throws std::invalid_argument for invalid params or an unknown IMU frame.
  KinematicStateEstimator(const RobotModel& model, const StateEstimatorParams& params = {});

  /// One estimate; the output is also kept in output(). On non-finite input, a bad frame index,
  /// a quaternion whose norm is outside [kMinQuaternionNorm, kMaxQuaternionNorm] (an overflowing
  /// norm too), or a result that would not be finite (an anchor so far out that the CoM's
  /// difference overflows), the previous estimate (state() and configuration()) is held and the
  /// status says why (ok() is false until the next good update). noexcept, no allocation.
  const StateEstimatorOutput& update(const StateEstimatorInput& in) noexcept {
    estimate(in.joints, in.imu_orientation, in.gyro, in.anchor_frame, in.anchor_world);
    return out_;
  }
  /// update() before 0.2, with the input's fields as arguments: returns the state.
  [[deprecated(
      "use const StateEstimatorOutput& update(const StateEstimatorInput&)")]] const CentroidalState&
  update(const Eigen::Ref<const Eigen::VectorXd>& joints, const Eigen::Quaterniond& imu_orientation,
         const Vector3d& gyro, int anchor_frame, const Vector3d& anchor_world) noexcept {
    estimate(joints, imu_orientation, gyro, anchor_frame, anchor_world);
    return out_.state;
  }
  /// The output of the last update().
  const StateEstimatorOutput& output() const noexcept { return out_; }

  /// Forget the velocity history (the next update() reports zero CoM velocity and takes the IMU
  /// frame as still relative to the base).
  void reset() noexcept { has_previous_ = false; }
  const CentroidalState& state() const noexcept { return out_.state; }
  bool ok() const noexcept { return out_.status == EstimatorStatus::kOk; }
  /// The configuration of the last good estimate (base pose and joints), e.g. to seed an IK.
  const Configuration& configuration() const noexcept { return q_; }

 private:
  // Both update()s: the estimate into out_ (the input's fields as arguments, so that neither
  // copies the joints).
  void estimate(const Eigen::Ref<const Eigen::VectorXd>& joints,
                const Eigen::Quaterniond& imu_orientation, const Vector3d& gyro, int anchor_frame,
                const Vector3d& anchor_world) noexcept;

  const RobotModel* model_;
  StateEstimatorParams params_;
  Kinematics kin_;
  int imu_frame_;
  Configuration q_;
  Configuration trial_;  // the update's configuration until its result is known to be finite
  StateEstimatorOutput out_;
  Vector3d previous_com_ = Vector3d::Zero();
  Matrix3d previous_imu_in_base_ = Matrix3d::Identity();  // R_rel of the last good update
  Vector3d imu_rate_in_base_ = Vector3d::Zero();          // filtered rate of R_rel, base frame
  bool has_previous_ = false;
};

}  // namespace mcpc::robot

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/robot/detail/state_estimator_impl.hpp"
#endif
