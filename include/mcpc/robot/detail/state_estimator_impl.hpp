#pragma once
#include "mcpc/robot/state_estimator.hpp"

#include <cmath>
#include <stdexcept>

#include "mcpc/config/params.hpp"
#include "mcpc/math/so3.hpp"

namespace mcpc::robot {

MCPC_COLD MCPC_INLINE void StateEstimatorParams::validate() const {
  param::positive("StateEstimatorParams", "dt", dt, "s");
  param::non_negative("StateEstimatorParams", "velocity_cutoff", velocity_cutoff, "Hz");
}

MCPC_INLINE KinematicStateEstimator::KinematicStateEstimator(const RobotModel& model,
                                                             const StateEstimatorParams& params)
    : model_(&model),
      params_((params.validate(), params)),
      kin_(model),
      imu_frame_(model.find_frame(params.imu_frame)),
      q_(model.num_joints()),
      trial_(model.num_joints()) {
  if (imu_frame_ < 0) {
    throw std::invalid_argument("KinematicStateEstimator: unknown imu_frame '" + params.imu_frame +
                                "'");
  }
}

MCPC_INLINE void KinematicStateEstimator::estimate(const Eigen::Ref<const Eigen::VectorXd>& joints,
                                                   const Eigen::Quaterniond& imu_orientation,
                                                   const Vector3d& gyro, int anchor_frame,
                                                   const Vector3d& anchor_world) noexcept {
  out_.status = EstimatorStatus::kInvalidInput;
  if (joints.size() != model_->num_joints() || !joints.allFinite() ||
      !imu_orientation.coeffs().allFinite() || !gyro.allFinite() || !anchor_world.allFinite() ||
      anchor_frame < 0 || anchor_frame >= model_->num_frames()) {
    return;
  }
  // An attitude reading is a unit quaternion up to drift: outside [0.5, 2] it is no attitude at
  // all (an overflowing norm, +inf, normalized the quaternion to zero: an identity attitude).
  const double q_norm = imu_orientation.norm();
  if (!(q_norm >= kMinQuaternionNorm && q_norm <= kMaxQuaternionNorm)) return;
  // FK with the base at the origin gives the IMU and the anchor in the base frame. Everything is
  // computed into trial_ and locals first: a result that is not finite (an anchor of 1e308
  // whose difference overflows) leaves the last good estimate as it was.
  trial_.joints = joints;
  trial_.base_position.setZero();
  trial_.base_rotation.setIdentity();
  kin_.update(trial_);
  const Pose imu_in_base = kin_.frame_pose(imu_frame_);
  const Pose anchor_in_base = kin_.frame_pose(anchor_frame);
  const Matrix3d r_imu =
      Eigen::Quaterniond(Eigen::Vector4d(imu_orientation.coeffs() / q_norm)).toRotationMatrix();
  const Matrix3d r_base = r_imu * imu_in_base.rotation.transpose();
  trial_.base_rotation = r_base;
  trial_.base_position = anchor_world - r_base * anchor_in_base.position;
  kin_.update(trial_);
  const Vector3d com = kin_.com();

  Vector3d com_vel = Vector3d::Zero();
  Vector3d rate = Vector3d::Zero();
  if (has_previous_) {
    // Exact discretization of a first-order low-pass with time constant 1 / (2 pi f_c).
    const double a = params_.velocity_cutoff > 0.0
                         ? std::exp(-2.0 * M_PI * params_.velocity_cutoff * params_.dt)
                         : 0.0;
    const Vector3d raw = (com - previous_com_) / params_.dt;
    com_vel = a * out_.state.com_velocity + (1.0 - a) * raw;
    // R_imu = R_b R_rel, so omega_imu = omega_b + R_b omega_rel with R_rel[k] = exp(omega_rel dt)
    // R_rel[k-1] (omega_rel in base axes): the base's rate is the gyro's less the waist's.
    const Vector3d raw_rate =
        so3::log(imu_in_base.rotation * previous_imu_in_base_.transpose()) / params_.dt;
    rate = a * imu_rate_in_base_ + (1.0 - a) * raw_rate;
  }
  const CentroidalState next =
      CentroidalState::from_rotation(com, com_vel, r_base, r_imu * gyro - r_base * rate);
  if (!next.all_finite() || !trial_.base_position.allFinite()) {
    out_.status = EstimatorStatus::kNonFiniteResult;
    return;
  }
  q_.joints = trial_.joints;  // same size: no allocation
  q_.base_position = trial_.base_position;
  q_.base_rotation = trial_.base_rotation;
  imu_rate_in_base_ = rate;
  previous_com_ = com;
  previous_imu_in_base_ = imu_in_base.rotation;
  has_previous_ = true;
  out_.state = next;
  out_.status = EstimatorStatus::kOk;
}

}  // namespace mcpc::robot
