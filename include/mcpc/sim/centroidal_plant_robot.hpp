// Drives a CentroidalPlant through the hardware interface (RobotInterface).
//
// read():  stamp = plant time; IMU from the measured state (orientation R^a as a quaternion, gyro
//          = R^a^T omega^a in the IMU frame, accelerometer = R^T (c-ddot + g e_z), noise-free);
//          F/T per limb = the plant's measured wrench (limb-end frame) moved into the sensor
//          frame of the layout's placement. There are no joints (num_joints = 0).
// write(): the centroidal plant has no joints, so write() only accepts an empty JointCommands
//          (anything else is kInvalidCommand). The controller's centroidal-level output, the
//          desired limb wrenches w_i^d, goes through the documented extension
//          write_limb_wrenches(), and the "state estimator" output is estimated_state(). Keeping
//          these outside JointCommands avoids a wrench field in the command type that no real
//          joint-position-controlled robot would read.
#pragma once

#include "mcpc/config/abi.hpp"

#include <array>

#include "mcpc/hal/robot_interface.hpp"
#include "mcpc/sim/centroidal_plant.hpp"

namespace mcpc {

/// RobotInterface adapter of a CentroidalPlant (which it owns).
class CentroidalPlantRobot final : public RobotInterface {
 public:
  /// `placements`: pose of each limb's F/T sensor frame in its limb-end frame (default identity).
  /// Throws std::invalid_argument for invalid params.
  explicit CentroidalPlantRobot(const CentroidalPlantParams& params,
                                const std::array<SensorPlacement, kMaxLimbs>& placements = {})
      : plant_(params) {
    layout_.num_joints = 0;
    layout_.num_limbs = params.num_limbs;
    layout_.ft_placement = placements;
    layout_.validate();
  }

  const HalLayout& layout() const noexcept override { return layout_; }

  HalStatus read(SensorReadings& out) noexcept override {
    const CentroidalState& s = plant_.measured_state();
    out.stamp = plant_.time();
    out.num_joints = 0;
    out.num_limbs = layout_.num_limbs;
    out.imu.orientation = Eigen::Quaterniond(s.rotation);
    out.imu.orientation.normalize();
    out.imu.angular_velocity = s.rotation.transpose() * s.angular_velocity;
    const Matrix3d r = plant_.true_state().rotation;
    out.imu.linear_acceleration = r.transpose() * (plant_.com_acceleration() + gravity_up());
    for (int i = 0; i < layout_.num_limbs; ++i) {
      const auto k = static_cast<std::size_t>(i);
      const SensorPlacement& p = layout_.ft_placement[k];
      const Vector6d& w = plant_.measured_wrench(i);  // limb-end frame, about limb-end origin
      // Inverse of ft_to_limb_frame(): f_s = R_s^T f_l, n_s = R_s^T (n_l - p_s x f_l).
      out.ft[k].force = p.rotation.transpose() * w.head<3>();
      out.ft[k].moment = p.rotation.transpose() * (w.tail<3>() - p.position.cross(w.head<3>()));
    }
    return HalStatus::kOk;
  }

  HalStatus write(const JointCommands& cmd) noexcept override {
    return cmd.num_joints == 0 ? HalStatus::kOk : HalStatus::kInvalidCommand;
  }

  /// Extension of the command side: the desired limb wrenches (first layout().num_limbs used).
  HalStatus write_limb_wrenches(const std::array<LimbWrenchCommand, kMaxLimbs>& cmds) noexcept {
    for (int i = 0; i < layout_.num_limbs; ++i) {
      if (plant_.set_limb_command(i, cmds[static_cast<std::size_t>(i)]) != PlantStatus::kOk) {
        return HalStatus::kInvalidCommand;
      }
    }
    return HalStatus::kOk;
  }

  /// The state estimator's output r^a (there are no joints to estimate it from).
  const CentroidalState& estimated_state() const noexcept { return plant_.measured_state(); }

  /// Advances the simulation by dt [s].
  PlantStatus step(double dt) noexcept { return plant_.step(dt); }

  CentroidalPlant& plant() noexcept { return plant_; }
  const CentroidalPlant& plant() const noexcept { return plant_; }

 private:
  CentroidalPlant plant_;
  HalLayout layout_;
};

}  // namespace mcpc
