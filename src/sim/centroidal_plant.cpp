// Centroidal closed-loop plant. See include/mcpc/sim/centroidal_plant.hpp.
#include "mcpc/sim/centroidal_plant.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "mcpc/config/params.hpp"
#include "mcpc/math/so3.hpp"

namespace mcpc {

void CentroidalPlantParams::validate() const {
  constexpr const char* kOwner = "CentroidalPlantParams";
  param::positive(kOwner, "mass", mass, "kg");
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (!std::isfinite(inertia(i, j))) {
        param::fail(kOwner,
                    ("inertia(" + std::to_string(i) + "," + std::to_string(j) + ")").c_str(),
                    inertia(i, j), "finite", "kg m^2");
      }
    }
  }
  const double asymmetry = (inertia - inertia.transpose()).norm();
  if (!(asymmetry <= 1e-9 * inertia.norm())) {
    param::fail_text(kOwner, "inertia",
                     "(a matrix with |I - I^T| = " + param::format_value(asymmetry) + ")",
                     "symmetric (|I - I^T| <= 1e-9 |I|)");
  }
  const Eigen::SelfAdjointEigenSolver<Matrix3d> eig(inertia, Eigen::EigenvaluesOnly);
  const double min_eigenvalue = eig.eigenvalues().minCoeff();
  if (!(min_eigenvalue > 0.0)) {
    param::fail_text(
        kOwner, "inertia",
        "(a matrix with smallest eigenvalue " + param::format_value(min_eigenvalue) + ")",
        "positive definite", "kg m^2");
  }
  param::int_in(kOwner, "num_limbs", num_limbs, 0, kMaxLimbs);
  param::positive(kOwner, "substep", substep, "s");
  param::require(std::isfinite(mass_error) && mass_error > -1.0, kOwner, "mass_error", mass_error,
                 "finite and > -1");
  param::require(std::isfinite(inertia_error) && inertia_error > -1.0, kOwner, "inertia_error",
                 inertia_error, "finite and > -1");
  param::non_negative(kOwner, "wrench_lag", wrench_lag, "s");
  param::non_negative(kOwner, "com_position_noise", com_position_noise, "m");
  param::non_negative(kOwner, "com_velocity_noise", com_velocity_noise, "m/s");
  param::non_negative(kOwner, "orientation_noise", orientation_noise, "rad");
  param::non_negative(kOwner, "angular_velocity_noise", angular_velocity_noise, "rad/s");
  param::non_negative(kOwner, "force_noise", force_noise, "N");
  param::non_negative(kOwner, "moment_noise", moment_noise, "N m");
}

CentroidalPlant::CentroidalPlant(const CentroidalPlantParams& params)
    : params_(params), mass_(0.0), rng_(params.seed) {
  params_.validate();
  mass_ = params_.mass * (1.0 + params_.mass_error);
  inertia_ = params_.inertia * (1.0 + params_.inertia_error);
  inertia_inv_ = inertia_.inverse();
  reset(CentroidalState{});
}

void CentroidalPlant::reset(const CentroidalState& initial) noexcept {
  body_.c = initial.com;
  body_.v = initial.com_velocity;
  body_.q = Eigen::Quaterniond(initial.rotation);
  body_.q.normalize();
  body_.w = body_.q.toRotationMatrix().transpose() * initial.angular_velocity;
  time_ = 0.0;
  for (std::size_t i = 0; i < kMaxLimbs; ++i) {
    commands_[i] = LimbWrenchCommand{};
    applied_[i].setZero();
    measured_wrench_[i].setZero();
  }
  rng_.seed(params_.seed);
  has_spare_ = false;
  measure();
}

PlantStatus CentroidalPlant::set_limb_command(int limb, const LimbWrenchCommand& cmd) noexcept {
  if (limb < 0 || limb >= params_.num_limbs) return PlantStatus::kInvalidArgument;
  if (!cmd.point.allFinite() || !cmd.rotation.allFinite() || !cmd.wrench.allFinite()) {
    return PlantStatus::kInvalidArgument;
  }
  const auto k = static_cast<std::size_t>(limb);
  commands_[k] = cmd;
  // A limb that leaves contact applies nothing from that instant (no lag on separation); with no
  // lag the applied wrench follows the command immediately.
  if (!cmd.active) applied_[k].setZero();
  if (cmd.active && params_.wrench_lag == 0.0) applied_[k] = cmd.wrench;
  return PlantStatus::kOk;
}

CentroidalPlant::Derivative CentroidalPlant::derivative(const Body& b) const noexcept {
  Vector3d force = Vector3d::Zero();
  Vector3d torque = Vector3d::Zero();  // about the CoM, world
  for (int i = 0; i < params_.num_limbs; ++i) {
    const auto k = static_cast<std::size_t>(i);
    if (!commands_[k].active) continue;
    const Vector3d f = applied_[k].head<3>();
    force += f;
    torque += applied_[k].tail<3>() + (commands_[k].point - b.c).cross(f);
  }
  const Matrix3d r = b.q.toRotationMatrix();
  Derivative d;
  d.dc = b.v;
  d.dv = force / mass_ - gravity_up();
  // q-dot = 0.5 q (x) (0, omega_body)
  const Eigen::Quaterniond wq(0.0, b.w.x(), b.w.y(), b.w.z());
  const Eigen::Quaterniond qd = b.q * wq;
  d.dq = 0.5 * qd.coeffs();
  // Euler's equations in the body frame: I w-dot + w x I w = R^T tau.
  d.dw = inertia_inv_ * (r.transpose() * torque - b.w.cross(inertia_ * b.w));
  return d;
}

void CentroidalPlant::substep(double h) noexcept {
  // First-order lag of the applied wrenches, exact over the substep, then held (ZOH).
  if (params_.wrench_lag > 0.0) {
    const double a = 1.0 - std::exp(-h / params_.wrench_lag);
    for (int i = 0; i < params_.num_limbs; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (commands_[k].active) applied_[k] += a * (commands_[k].wrench - applied_[k]);
    }
  }
  auto advance = [](const Body& b, const Derivative& d, double s) {
    Body o;
    o.c = b.c + s * d.dc;
    o.v = b.v + s * d.dv;
    o.q.coeffs() = b.q.coeffs() + s * d.dq;
    o.q.normalize();
    o.w = b.w + s * d.dw;
    return o;
  };
  const Derivative k1 = derivative(body_);
  const Derivative k2 = derivative(advance(body_, k1, 0.5 * h));
  const Derivative k3 = derivative(advance(body_, k2, 0.5 * h));
  const Derivative k4 = derivative(advance(body_, k3, h));
  const double s = h / 6.0;
  body_.c += s * (k1.dc + 2.0 * k2.dc + 2.0 * k3.dc + k4.dc);
  body_.v += s * (k1.dv + 2.0 * k2.dv + 2.0 * k3.dv + k4.dv);
  body_.q.coeffs() += s * (k1.dq + 2.0 * k2.dq + 2.0 * k3.dq + k4.dq);
  body_.q.normalize();
  body_.w += s * (k1.dw + 2.0 * k2.dw + 2.0 * k3.dw + k4.dw);
}

PlantStatus CentroidalPlant::step(double dt) noexcept {
  if (!std::isfinite(dt) || !(dt > 0.0)) return PlantStatus::kInvalidArgument;
  const double n_real = std::ceil(dt / params_.substep - 1e-9);
  const int n = n_real < 1.0 ? 1 : static_cast<int>(n_real);
  const double h = dt / n;
  for (int i = 0; i < n; ++i)
    substep(h);
  time_ += dt;
  measure();
  return PlantStatus::kOk;
}

double CentroidalPlant::gaussian() noexcept {
  // Box-Muller on the 64-bit Mersenne twister: portable and deterministic across standard
  // libraries (std::normal_distribution is implementation-defined).
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  constexpr double kScale = 1.0 / 9007199254740992.0;  // 2^-53
  double u1 = 0.0;
  while (u1 <= 0.0)
    u1 = static_cast<double>(rng_() >> 11) * kScale;  // (0, 1)
  const double u2 = static_cast<double>(rng_() >> 11) * kScale;
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(2.0 * M_PI * u2);
  has_spare_ = true;
  return r * std::cos(2.0 * M_PI * u2);
}

PlantStatus CentroidalPlant::apply_velocity_change(const Vector3d& dv,
                                                   const Vector3d& d_omega) noexcept {
  if (!dv.allFinite() || !d_omega.allFinite()) return PlantStatus::kInvalidArgument;
  body_.v += dv;
  body_.w += body_.q.toRotationMatrix().transpose() * d_omega;  // stored in the body frame
  measure();
  return PlantStatus::kOk;
}

void CentroidalPlant::measure() noexcept {
  auto noise3 = [this](double std_dev) {
    const double x = gaussian(), y = gaussian(), z = gaussian();
    return Vector3d(std_dev * x, std_dev * y, std_dev * z);
  };
  const Matrix3d r = body_.q.toRotationMatrix();
  const Vector3d c = body_.c + noise3(params_.com_position_noise);
  const Vector3d v = body_.v + noise3(params_.com_velocity_noise);
  const Matrix3d ra = so3::exp(noise3(params_.orientation_noise)) * r;
  const Vector3d w = r * body_.w + noise3(params_.angular_velocity_noise);
  measured_state_ = CentroidalState::from_rotation(c, v, ra, w);
  for (int i = 0; i < params_.num_limbs; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Matrix3d& rl = commands_[k].rotation;
    Vector6d m;
    m.head<3>() = rl.transpose() * applied_[k].head<3>() + noise3(params_.force_noise);
    m.tail<3>() = rl.transpose() * applied_[k].tail<3>() + noise3(params_.moment_noise);
    measured_wrench_[k] = m;
  }
}

CentroidalState CentroidalPlant::true_state() const noexcept {
  const Matrix3d r = body_.q.toRotationMatrix();
  return CentroidalState::from_rotation(body_.c, body_.v, r, r * body_.w);
}

Vector6d CentroidalPlant::applied_wrench_about_origin(int limb) const noexcept {
  const auto k = static_cast<std::size_t>(limb);
  Vector6d w = applied_[k];
  w.tail<3>() += commands_[k].point.cross(w.head<3>());
  return w;
}

Vector3d CentroidalPlant::com_acceleration() const noexcept { return derivative(body_).dv; }

Vector3d CentroidalPlant::angular_acceleration() const noexcept {
  // omega_world = R w  =>  omega-dot_world = R w-dot (the R-dot w term is R (w x w) = 0).
  return body_.q.toRotationMatrix() * derivative(body_).dw;
}

Vector3d CentroidalPlant::angular_momentum() const noexcept {
  return body_.q.toRotationMatrix() * (inertia_ * body_.w);
}

double CentroidalPlant::rotational_energy() const noexcept {
  return 0.5 * body_.w.dot(inertia_ * body_.w);
}

double CentroidalPlant::kinetic_energy() const noexcept {
  return 0.5 * mass_ * body_.v.squaredNorm() + rotational_energy();
}

}  // namespace mcpc
