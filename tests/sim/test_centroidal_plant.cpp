// Centroidal plant: analytic cases, conservation laws, a scipy reference, lag, noise, allocation.
#include <gtest/gtest.h>

#include "common/vectors.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "common/alloc_counter.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/sim/centroidal_plant.hpp"

using mcpc::CentroidalPlant;
using mcpc::CentroidalPlantParams;
using mcpc::CentroidalState;
using mcpc::LimbWrenchCommand;
using mcpc::Matrix3d;
using mcpc::Vector3d;
using mcpc::Vector6d;
namespace so3 = mcpc::so3;

namespace {
using mcpc::test::v6;

LimbWrenchCommand active(const Vector3d& point, const Vector6d& w,
                         const Matrix3d& r = Matrix3d::Identity()) {
  LimbWrenchCommand c;
  c.active = true;
  c.point = point;
  c.rotation = r;
  c.wrench = w;
  return c;
}

struct Reference {
  Matrix3d inertia, r0;
  Vector3d omega0, moment;
  std::vector<double> t;
  std::vector<Matrix3d> r;
  std::vector<Vector3d> omega;
};

std::vector<double> numbers_after(const std::string& line, const std::string& key) {
  std::istringstream s(line.substr(line.find(key) + key.size()));
  std::vector<double> v;
  double x;
  while (s >> x)
    v.push_back(x);
  return v;
}

Reference load(const std::string& name) {
  Reference ref;
  std::ifstream f(std::string(MCPC_SOURCE_DIR) + "/tests/fixtures/sim/" + name);
  EXPECT_TRUE(f.good()) << name;
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty()) continue;
    if (line[0] == '#') {
      if (line.rfind("# inertia", 0) == 0) {
        const auto v = numbers_after(line, ":");
        ref.inertia = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(v.data());
      } else if (line.rfind("# R0 (", 0) == 0) {
        const auto v = numbers_after(line, ":");
        ref.r0 = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(v.data());
      } else if (line.find("omega0_world") != std::string::npos) {
        const auto v = numbers_after(line, ":");
        ref.omega0 = Vector3d(v[0], v[1], v[2]);
      } else if (line.find("moment_world") != std::string::npos) {
        const auto v = numbers_after(line, ":");
        ref.moment = Vector3d(v[0], v[1], v[2]);
      }
      continue;
    }
    std::istringstream s(line);
    double v[13];
    for (double& x : v)
      s >> x;
    ref.t.push_back(v[0]);
    ref.r.push_back(Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(v + 1));
    ref.omega.push_back(Vector3d(v[10], v[11], v[12]));
  }
  return ref;
}
}  // namespace

// No wrench: c(t) = c0 + v0 t - g t^2 / 2 e_z. RK4 integrates a constant acceleration exactly, so
// only rounding remains (~1e-15 per substep).
TEST(CentroidalPlant, FreeFall) {
  CentroidalPlant plant;
  CentroidalState s0;
  s0.com = Vector3d(0.1, -0.2, 1.0);
  s0.com_velocity = Vector3d(0.5, 0.0, 2.0);
  plant.reset(s0);
  for (int k = 0; k < 500; ++k)
    ASSERT_EQ(plant.step(0.002), mcpc::PlantStatus::kOk);
  const double t = plant.time();
  EXPECT_NEAR(t, 1.0, 1e-12);
  const Vector3d expected =
      s0.com + s0.com_velocity * t - 0.5 * mcpc::kGravity * t * t * Vector3d::UnitZ();
  EXPECT_LT((plant.true_state().com - expected).norm(), 1e-10);
  EXPECT_LT(
      (plant.true_state().com_velocity - (s0.com_velocity - mcpc::kGravity * t * Vector3d::UnitZ()))
          .norm(),
      1e-10);
  // Noise-free: the measurement is the truth.
  EXPECT_EQ(plant.measured_state().com, plant.true_state().com);
}

// Torque-free tumbling (asymmetric, non-diagonal inertia): world angular momentum and rotational
// energy are invariants. RK4 local error ~ (|w| h)^5 = (2e-4)^5 per substep is far below rounding,
// so the drift is rounding accumulated over 4e4 substeps plus the quaternion renormalization:
// bound 1e-10 relative.
TEST(CentroidalPlant, TorqueFreeRotationConservesMomentumAndEnergy) {
  const Reference ref = load("rigid_body_torque_free.txt");
  CentroidalPlantParams p;
  p.inertia = ref.inertia;
  CentroidalPlant plant(p);
  CentroidalState s0;
  s0.rotation = ref.r0;
  s0.angular_velocity = ref.omega0;
  plant.reset(s0);
  const Vector3d l0 = plant.angular_momentum();
  const double e0 = plant.rotational_energy();
  ASSERT_GT(l0.norm(), 10.0);
  for (int k = 0; k < 2000; ++k) {
    plant.step(0.002);
    ASSERT_LT((plant.angular_momentum() - l0).norm(), 1e-10 * l0.norm()) << "t " << plant.time();
    ASSERT_NEAR(plant.rotational_energy(), e0, 1e-10 * e0);
  }
  const Matrix3d r = plant.true_state().rotation;
  EXPECT_LT((r.transpose() * r - Matrix3d::Identity()).norm(), 1e-14);
  // Gravity only changes the translational energy: total = rotational + m v^2 / 2.
  const double v = plant.true_state().com_velocity.norm();
  EXPECT_NEAR(plant.kinetic_energy(), e0 + 0.5 * p.mass * v * v, 1e-9 * e0);
  EXPECT_NEAR(v, mcpc::kGravity * plant.time(), 1e-10);
}

// Independent reference: scipy DOP853 at rtol 1e-13 (scripts/gen_centroidal_plant_fixture.py), for
// the torque-free case and a constant world moment. Both integrators are far more accurate than
// 1e-11 over 4 s (observed: 5e-13).
TEST(CentroidalPlant, MatchesScipyReference) {
  for (const char* name : {"rigid_body_torque_free.txt", "rigid_body_constant_moment.txt"}) {
    const Reference ref = load(name);
    ASSERT_EQ(ref.t.size(), 9u);
    EXPECT_LT((ref.r0 - so3::from_euler_zyx(Vector3d(0.1, -0.2, 0.3))).norm(), 1e-15);
    CentroidalPlantParams p;
    p.inertia = ref.inertia;
    CentroidalPlant plant(p);
    CentroidalState s0;
    s0.com = Vector3d(0.0, 0.0, 1.0);
    s0.rotation = ref.r0;
    s0.angular_velocity = ref.omega0;
    plant.reset(s0);
    // A pure moment (no force) at an arbitrary point: the CoM falls freely, the body rotates.
    plant.set_limb_command(0, active(Vector3d(0.3, 0.1, 0.0),
                                     v6(0, 0, 0, ref.moment.x(), ref.moment.y(), ref.moment.z())));
    for (std::size_t i = 0; i < ref.t.size(); ++i) {
      while (plant.time() < ref.t[i] - 1e-9)
        plant.step(0.002);
      const CentroidalState s = plant.true_state();
      EXPECT_LT((s.rotation - ref.r[i]).norm(), 1e-11) << name << " t " << ref.t[i];
      EXPECT_LT((s.angular_velocity - ref.omega[i]).norm(), 1e-11) << name << " t " << ref.t[i];
    }
  }
}

// Constant vertical force through the CoM line: c(t) = c0 + a t^2 / 2 with a = f / m - g (the
// point stays on the line of motion, so no moment arises). With a +10 % mass error the plant uses
// the true mass 1.1 m.
TEST(CentroidalPlant, ConstantWrenchGivesAnalyticAcceleration) {
  for (double mass_error : {0.0, 0.1}) {
    CentroidalPlantParams p;
    p.mass_error = mass_error;
    CentroidalPlant plant(p);
    const double m = p.mass * (1.0 + mass_error);
    EXPECT_DOUBLE_EQ(plant.true_mass(), m);
    CentroidalState s0;
    s0.com = Vector3d(0.0, 0.0, 0.9);
    plant.reset(s0);
    const double fz = 1100.0;  // two limbs sharing it
    plant.set_limb_command(0, active(Vector3d(0.0, 0.1, 0.0), v6(0, 0, fz / 2, 0, 0, 0)));
    plant.set_limb_command(1, active(Vector3d(0.0, -0.1, 0.0), v6(0, 0, fz / 2, 0, 0, 0)));
    const double a = fz / m - mcpc::kGravity;
    EXPECT_LT((plant.com_acceleration() - Vector3d(0, 0, a)).norm(), 1e-12);
    for (int k = 0; k < 250; ++k)
      plant.step(0.002);
    const double t = plant.time();
    EXPECT_LT((plant.true_state().com - (s0.com + 0.5 * a * t * t * Vector3d::UnitZ())).norm(),
              1e-11);
    EXPECT_LT(plant.true_state().angular_velocity.norm(), 1e-12);
  }
}

// A pure moment along a principal axis of a rotated body keeps the rotation about that axis:
// theta(t) = tau / I_k t^2 / 2, R(t) = exp(theta a) R0 with a = R0 e_k.
TEST(CentroidalPlant, PrincipalAxisMomentGivesAnalyticRotation) {
  CentroidalPlant plant;  // inertia diag(25, 24, 4)
  CentroidalState s0;
  s0.rotation = so3::from_euler_zyx(Vector3d(0.2, 0.3, -0.4));
  plant.reset(s0);
  const Vector3d axis = s0.rotation.col(1);  // body y, I_y = 24
  const double tau = 12.0;
  Vector6d w = Vector6d::Zero();
  w.tail<3>() = tau * axis;
  plant.set_limb_command(2, active(Vector3d(1.0, 2.0, 3.0), w));
  EXPECT_LT((plant.angular_acceleration() - tau / 24.0 * axis).norm(), 1e-13);
  for (int k = 0; k < 500; ++k)
    plant.step(0.002);
  const double t = plant.time();
  const double theta = 0.5 * tau / 24.0 * t * t;
  EXPECT_LT((plant.true_state().rotation - so3::exp(theta * axis) * s0.rotation).norm(), 1e-11);
  EXPECT_LT((plant.true_state().angular_velocity - tau / 24.0 * t * axis).norm(), 1e-11);
}

// Instantaneous accelerations for a general wrench set against Newton-Euler by hand:
// a = sum f / m - g e_z; omega-dot = I_w^-1 (sum (n + (p - c) x f) - omega x I_w omega).
TEST(CentroidalPlant, GeneralWrenchInstantaneousAcceleration) {
  CentroidalPlantParams p;
  p.inertia << 20.0, 1.0, 0.0, 1.0, 18.0, -0.5, 0.0, -0.5, 5.0;
  CentroidalPlant plant(p);
  CentroidalState s0;
  s0.com = Vector3d(0.1, 0.0, 0.8);
  s0.rotation = so3::exp(Vector3d(0.1, -0.2, 0.3));
  s0.angular_velocity = Vector3d(0.2, -0.1, 0.4);
  plant.reset(s0);
  const Vector3d p0(0.2, 0.1, 0.0), p1(-0.3, -0.1, 0.05);
  const Vector6d w0 = v6(10, 20, 600, 1, -2, 3), w1 = v6(-5, 0, 400, 0, 4, -1);
  plant.set_limb_command(0, active(p0, w0));
  plant.set_limb_command(3, active(p1, w1));
  const Vector3d f = w0.head<3>() + w1.head<3>();
  const Vector3d tau = w0.tail<3>() + (p0 - s0.com).cross(w0.head<3>()) + w1.tail<3>() +
                       (p1 - s0.com).cross(w1.head<3>());
  const Matrix3d iw = s0.rotation * p.inertia * s0.rotation.transpose();
  const Vector3d om = s0.angular_velocity;
  const Vector3d expected_alpha = iw.inverse() * (tau - om.cross(iw * om));
  EXPECT_LT((plant.com_acceleration() - (f / p.mass - mcpc::gravity_up())).norm(), 1e-12);
  EXPECT_LT((plant.angular_acceleration() - expected_alpha).norm(), 1e-12);
  // The moment about the world origin (cone convention) is n + p x f.
  EXPECT_LT(
      (plant.applied_wrench_about_origin(0).tail<3>() - (w0.tail<3>() + p0.cross(w0.head<3>())))
          .norm(),
      1e-12);
}

// First-order lag: after one time constant the applied wrench reaches 1 - e^-1 = 63.2 % of a step
// command (exact: the lag is integrated with the exact exponential per substep).
TEST(CentroidalPlant, WrenchLagReaches63PercentAtOneTimeConstant) {
  CentroidalPlantParams p;
  p.wrench_lag = 0.02;
  CentroidalPlant plant(p);
  const Vector6d w = v6(10, -20, 500, 3, -4, 5);
  plant.set_limb_command(1, active(Vector3d::Zero(), w));
  EXPECT_EQ(plant.applied_wrench(1), Vector6d::Zero());
  for (int k = 0; k < 10; ++k)
    plant.step(0.002);  // 20 ms
  EXPECT_LT((plant.applied_wrench(1) - (1.0 - std::exp(-1.0)) * w).norm(), 1e-12 * w.norm());
  for (int k = 0; k < 20; ++k)
    plant.step(0.002);  // 60 ms = 3 tau
  EXPECT_LT((plant.applied_wrench(1) - (1.0 - std::exp(-3.0)) * w).norm(), 1e-12 * w.norm());
  // Leaving contact removes the wrench at once.
  LimbWrenchCommand off;
  plant.set_limb_command(1, off);
  EXPECT_EQ(plant.applied_wrench(1), Vector6d::Zero());
  // Without lag the applied wrench is the command.
  CentroidalPlant direct;
  direct.set_limb_command(0, active(Vector3d::Zero(), w));
  EXPECT_EQ(direct.applied_wrench(0), w);
}

// The F/T reading is the applied wrench in the limb-end frame (moment about the limb-end origin).
TEST(CentroidalPlant, MeasuredWrenchIsInTheLimbFrame) {
  CentroidalPlant plant;
  const Matrix3d r = so3::exp(Vector3d(0.0, -M_PI / 2, 0.0));  // hand on a wall: z_limb = -x
  const Vector6d w = v6(-40, 0, 5, 0, 2, 0);                   // pushing the robot back (-x)
  plant.set_limb_command(2, active(Vector3d(0.4, 0.3, 1.2), w, r));
  plant.step(0.002);
  const Vector6d m = plant.measured_wrench(2);
  EXPECT_LT((m.head<3>() - r.transpose() * w.head<3>()).norm(), 1e-12);
  EXPECT_NEAR(m[2], 40.0, 1e-12);  // along the limb z: the normal force
  EXPECT_LT((m.tail<3>() - r.transpose() * w.tail<3>()).norm(), 1e-12);
}

TEST(CentroidalPlant, NoiseIsSeededAndHasTheConfiguredSpread) {
  const CentroidalPlantParams p = CentroidalPlantParams::realistic(42);
  CentroidalPlant a(p), b(p), c(CentroidalPlantParams::realistic(43));
  const int n = 3000;
  double sum_sq_c = 0.0, sum_sq_f = 0.0, sum_sq_rot = 0.0;
  for (int k = 0; k < n; ++k) {
    for (CentroidalPlant* pl : {&a, &b, &c}) {
      pl->set_limb_command(0, active(Vector3d::Zero(), v6(0, 0, 1000, 0, 0, 0)));
      pl->step(0.002);
    }
    ASSERT_EQ(a.measured_state().com, b.measured_state().com);
    ASSERT_EQ(a.measured_wrench(0), b.measured_wrench(0));
    sum_sq_c += (a.measured_state().com - a.true_state().com).squaredNorm();
    sum_sq_f += (a.measured_wrench(0) - a.applied_wrench(0)).head<3>().squaredNorm();
    sum_sq_rot +=
        so3::log(a.measured_state().rotation * a.true_state().rotation.transpose()).squaredNorm();
  }
  EXPECT_NE(a.measured_state().com, c.measured_state().com);
  // Sample std over 3n samples: relative standard error 1/sqrt(6n) = 0.75 %; allow 4 %.
  EXPECT_NEAR(std::sqrt(sum_sq_c / (3.0 * n)), p.com_position_noise, 0.04 * p.com_position_noise);
  EXPECT_NEAR(std::sqrt(sum_sq_f / (3.0 * n)), p.force_noise, 0.04 * p.force_noise);
  EXPECT_NEAR(std::sqrt(sum_sq_rot / (3.0 * n)), p.orientation_noise, 0.04 * p.orientation_noise);
  // reset() reseeds: the same run again gives the same numbers.
  CentroidalPlant d(p);
  d.set_limb_command(0, active(Vector3d::Zero(), v6(0, 0, 1000, 0, 0, 0)));
  d.step(0.002);
  CentroidalPlant e(p);
  e.step(0.002);
  e.reset(CentroidalState{});
  e.set_limb_command(0, active(Vector3d::Zero(), v6(0, 0, 1000, 0, 0, 0)));
  e.step(0.002);
  EXPECT_EQ(d.measured_state().com, e.measured_state().com);
}

TEST(CentroidalPlant, InvalidArgumentsAndParams) {
  CentroidalPlant plant;
  EXPECT_EQ(plant.step(0.0), mcpc::PlantStatus::kInvalidArgument);
  EXPECT_EQ(plant.step(std::nan("")), mcpc::PlantStatus::kInvalidArgument);
  EXPECT_EQ(plant.set_limb_command(4, LimbWrenchCommand{}), mcpc::PlantStatus::kInvalidArgument);
  LimbWrenchCommand bad = active(Vector3d::Zero(), Vector6d::Zero());
  bad.wrench[0] = std::nan("");
  EXPECT_EQ(plant.set_limb_command(0, bad), mcpc::PlantStatus::kInvalidArgument);
  CentroidalPlantParams p;
  p.mass = -1.0;
  EXPECT_THROW(CentroidalPlant{p}, std::invalid_argument);
  p = CentroidalPlantParams{};
  p.inertia(0, 0) = -1.0;
  EXPECT_THROW(CentroidalPlant{p}, std::invalid_argument);
  p = CentroidalPlantParams{};
  p.wrench_lag = -0.1;
  try {
    CentroidalPlant pl(p);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("wrench_lag"), std::string::npos);
  }
}

TEST(CentroidalPlant, StepAndCommandsDoNotAllocate) {
  CentroidalPlant plant(CentroidalPlantParams::realistic());
  const LimbWrenchCommand cmd = active(Vector3d(0.0, 0.1, 0.0), v6(1, 2, 500, 0.1, 0.2, 0.3));
  double acc = 0.0;
  mcpc::test::AllocationScope scope;
  for (int k = 0; k < 50; ++k) {
    for (int i = 0; i < 4; ++i)
      plant.set_limb_command(i, cmd);
    plant.step(0.002);
    acc += plant.measured_state().com.z() + plant.measured_wrench(0)[2];
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_TRUE(std::isfinite(acc));
}
