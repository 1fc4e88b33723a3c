// Closed-loop test plant: a single rigid body with the paper's approximate centroidal model
// (eq. 1 with L = I omega, eq. 6), driven by limb wrenches and gravity.
//
//   m c-ddot = sum_i f_i - m g e_z
//   d/dt (R I_b R^T omega) = sum_i ( n_i + (p_i - c) x f_i )
//
// where f_i, n_i are the wrench applied at limb i, in world, moment about the application point
// p_i. The body-frame inertia I_b is constant (eq. 6, approximations (ii) and (iii) relaxed: any
// symmetric positive definite I_b is accepted). Integration: classical RK4 on
// (c, c-dot, q, omega_body) with the quaternion renormalized after each substep; the applied
// wrenches are held constant over a substep (zero-order hold). step(dt) splits dt into
// ceil(dt / substep) equal substeps.
//
// Realistic errors (all off by default, all seeded and deterministic for a given seed):
//   * mass_error / inertia_error: the plant's true mass and inertia are (1 + error) times the
//     nominal ones the controller is configured with;
//   * wrench_lag: a first-order lag tau between the commanded and the applied wrench of each
//     active limb, w_app' = (w_cmd - w_app) / tau, integrated exactly per substep;
//   * Gaussian noise on the measured centroidal state (what a state estimator reports) and on the
//     measured limb wrenches (what the F/T sensors read).
#pragma once

#include "mcpc/config/abi.hpp"

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>
#include <random>

#include "mcpc/hal/centroidal_state.hpp"
#include "mcpc/hal/limb.hpp"
#include "mcpc/math/types.hpp"

namespace mcpc {

/// Configuration of the plant. Defaults: an ideal HRP-5P-sized body (m = 105 kg, App. A).
struct CentroidalPlantParams {
  double mass = 105.0;  ///< nominal mass m [kg]
  /// Nominal body-frame inertia about the CoM [kg m^2] (not given in the paper: a rough value for a
  /// 1.8 m, 105 kg humanoid).
  Matrix3d inertia = Vector3d(25.0, 24.0, 4.0).asDiagonal();
  int num_limbs = kNumStandardLimbs;  ///< limbs that can apply wrenches, <= kMaxLimbs
  double substep = 1e-4;              ///< largest integration substep [s]

  double mass_error = 0.0;     ///< true mass = (1 + mass_error) mass [-], > -1
  double inertia_error = 0.0;  ///< true inertia = (1 + inertia_error) inertia [-], > -1
  double wrench_lag = 0.0;     ///< time constant of the applied-wrench lag [s]; 0 = none

  double com_position_noise = 0.0;      ///< std of measured c, per axis [m]
  double com_velocity_noise = 0.0;      ///< std of measured c-dot, per axis [m/s]
  double orientation_noise = 0.0;       ///< std of the measured-R rotation vector, per axis [rad]
  double angular_velocity_noise = 0.0;  ///< std of measured omega, per axis [rad/s]
  double force_noise = 0.0;             ///< std of measured limb force, per axis [N]
  double moment_noise = 0.0;            ///< std of measured limb moment, per axis [N m]
  std::uint64_t seed = 1;               ///< seed of the noise generator

  /// A typical "realistic errors" set: +10 % mass and inertia, 20 ms wrench lag, estimator noise
  /// 1 mm / 5 mm/s / 0.005 rad / 0.02 rad/s, F/T noise 5 N / 0.5 N m.
  static CentroidalPlantParams realistic(std::uint64_t seed = 1) noexcept {
    CentroidalPlantParams p;
    p.mass_error = 0.1;
    p.inertia_error = 0.1;
    p.wrench_lag = 0.02;
    p.com_position_noise = 1e-3;
    p.com_velocity_noise = 5e-3;
    p.orientation_noise = 5e-3;
    p.angular_velocity_noise = 2e-2;
    p.force_noise = 5.0;
    p.moment_noise = 0.5;
    p.seed = seed;
    return p;
  }

  /// Throws std::invalid_argument naming the field and value.
  void validate() const;
};

/// Command of one limb: the wrench the controller wants the limb to apply (w_i^d), in world.
struct LimbWrenchCommand {
  bool active = false;                ///< limb in contact; inactive limbs apply nothing
  Vector3d point = Vector3d::Zero();  ///< application point p_i (limb-end origin), world [m]
  Matrix3d rotation =
      Matrix3d::Identity();            ///< limb-end frame (for the F/T reading), limb to world
  Vector6d wrench = Vector6d::Zero();  ///< [f; n] world, moment about `point` [N; N m]
};

enum class PlantStatus : int {
  kOk = 0,
  kInvalidArgument,  ///< limb index out of range, non-finite command or dt <= 0: nothing changed
};

/// "ok", "invalid argument" ("unknown" otherwise).
constexpr const char* to_string(PlantStatus s) noexcept {
  switch (s) {
    case PlantStatus::kOk:
      return "ok";
    case PlantStatus::kInvalidArgument:
      return "invalid argument";
  }
  return "unknown";
}

/// The simulated body. All runtime calls are noexcept and allocation-free.
class CentroidalPlant {
 public:
  /// Throws std::invalid_argument for invalid params. Starts at rest at the origin, upright.
  explicit CentroidalPlant(const CentroidalPlantParams& params = {});

  /// Sets the true state (rotation, world angular velocity used; Euler fields ignored), time = 0,
  /// applied wrenches = 0, commands cleared, noise generator reseeded; refreshes the measurements.
  void reset(const CentroidalState& initial) noexcept;

  /// Commanded wrench of limb `limb` (kept until changed).
  PlantStatus set_limb_command(int limb, const LimbWrenchCommand& cmd) noexcept;

  /// A push: adds dv [m/s] to the CoM velocity and d_omega [rad/s] (world) to the angular
  /// velocity instantly, then refreshes the measurements. Non-finite input is ignored.
  PlantStatus apply_velocity_change(const Vector3d& dv,
                                    const Vector3d& d_omega = Vector3d::Zero()) noexcept;

  /// Advances by dt [s] and refreshes the measurements.
  PlantStatus step(double dt) noexcept;

  double time() const noexcept { return time_; }
  double true_mass() const noexcept { return mass_; }
  const Matrix3d& true_inertia() const noexcept { return inertia_; }

  /// Exact state (no noise); euler fields filled from R and omega.
  CentroidalState true_state() const noexcept;
  /// What a state estimator would report: true state + noise (c^a, c-dot^a, R^a, omega^a, alpha^a,
  /// alpha-dot^a), sampled at the last reset()/step().
  const CentroidalState& measured_state() const noexcept { return measured_state_; }

  /// Wrench actually applied by a limb (after the lag), world, moment about its point [N; N m].
  const Vector6d& applied_wrench(int limb) const noexcept {
    return applied_[static_cast<std::size_t>(limb)];
  }
  /// Same, moment about the world origin (the convention of eq. 8 / contact cones): n + p x f.
  Vector6d applied_wrench_about_origin(int limb) const noexcept;
  /// Application point and limb-end rotation of the current command of a limb.
  const LimbWrenchCommand& command(int limb) const noexcept {
    return commands_[static_cast<std::size_t>(limb)];
  }
  /// What the limb's F/T sensor reads: applied wrench in the limb-end frame (moment about the
  /// limb-end origin) + noise, sampled at the last reset()/step().
  const Vector6d& measured_wrench(int limb) const noexcept {
    return measured_wrench_[static_cast<std::size_t>(limb)];
  }

  /// True CoM acceleration [m/s^2] and world angular acceleration [rad/s^2] of the current state
  /// under the current applied wrenches.
  Vector3d com_acceleration() const noexcept;
  Vector3d angular_acceleration() const noexcept;

  /// Angular momentum about the CoM, world [kg m^2/s], rotational kinetic energy
  /// 0.5 omega^T I omega [J] and total kinetic energy [J] (true values).
  Vector3d angular_momentum() const noexcept;
  double rotational_energy() const noexcept;
  double kinetic_energy() const noexcept;

  const CentroidalPlantParams& params() const noexcept { return params_; }

 private:
  struct Body {
    Vector3d c = Vector3d::Zero();
    Vector3d v = Vector3d::Zero();
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  // body to world
    Vector3d w = Vector3d::Zero();                          // body-frame angular velocity
  };
  struct Derivative {
    Vector3d dc, dv;
    Eigen::Vector4d dq;  // (x, y, z, w)
    Vector3d dw;
  };
  Derivative derivative(const Body& b) const noexcept;
  void substep(double h) noexcept;
  void measure() noexcept;
  double gaussian() noexcept;

  CentroidalPlantParams params_;
  double mass_;
  Matrix3d inertia_;
  Matrix3d inertia_inv_;
  Body body_;
  double time_ = 0.0;
  std::array<LimbWrenchCommand, kMaxLimbs> commands_{};
  std::array<Vector6d, kMaxLimbs> applied_{};
  std::array<Vector6d, kMaxLimbs> measured_wrench_{};
  CentroidalState measured_state_;
  std::mt19937_64 rng_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace mcpc
