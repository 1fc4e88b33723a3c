// Centroidal feedback (eq. 11-12) closing the loop around the centroidal plant. The wrench is split
// equally between two feet (no contact constraints: the distribution is another module's job);
// the test checks signs, frames and the steady state predicted by the model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "common/closed_loop_noise.hpp"
#include "common/keep_max.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/sim/centroidal_plant.hpp"
#include "mcpc/stabilizer/centroidal_feedback.hpp"

using mcpc::CentroidalFeedback;
using mcpc::CentroidalFeedbackParams;
using mcpc::CentroidalPlant;
using mcpc::CentroidalPlantParams;
using mcpc::CentroidalState;
using mcpc::Vector3d;
using mcpc::Vector6d;
namespace so3 = mcpc::so3;

namespace {
// Runs `seconds` of standing balance towards `desired`; returns the final true state.
CentroidalState run(CentroidalPlant& plant, CentroidalFeedback& fb, const CentroidalState& desired,
                    double nominal_mass, double seconds) {
  const double dt = 0.002;
  const Vector3d feet[2] = {Vector3d(0.0, 0.1, 0.0), Vector3d(0.0, -0.1, 0.0)};
  const int steps = static_cast<int>(std::lround(seconds / dt));
  for (int k = 0; k < steps; ++k) {
    const CentroidalState& actual = plant.measured_state();
    // Static target: the projected planned resultant wrench w_bar^p' is zero.
    const auto& r = fb.update({desired, actual, Vector6d::Zero()});
    // Resultant -> contact wrench with c^a as in eq. (13): f = f_bar + m g, moment about the CoM
    // n_bar (eq. 2b).
    const Vector3d f = r.desired_resultant_wrench.head<3>() + nominal_mass * mcpc::gravity_up();
    Vector3d n_feet = r.desired_resultant_wrench.tail<3>();
    for (const Vector3d& p : feet)
      n_feet -= (p - actual.com).cross(0.5 * f);
    for (int i = 0; i < 2; ++i) {
      mcpc::LimbWrenchCommand c;
      c.active = true;
      c.point = feet[i];
      c.wrench.head<3>() = 0.5 * f;
      c.wrench.tail<3>() = 0.5 * n_feet;
      plant.set_limb_command(i, c);
    }
    plant.step(dt);
  }
  return plant.true_state();
}
}  // namespace

// With a +10 % mass error and no other error the loop settles where K_PL e = (m_true - m) g:
// the vertical sag is 0.1 m g / K_PL; horizontal position and orientation errors vanish.
TEST(ClosedLoop, SettlesAtTheSteadyStatePredictedByTheMassError) {
  for (auto mode : {mcpc::AngularDamping::kEulerRates, mcpc::AngularDamping::kAngularVelocity}) {
    CentroidalPlantParams pp;
    pp.mass_error = 0.1;
    CentroidalPlant plant(pp);
    CentroidalState s0;
    s0.com = Vector3d(0.02, -0.01, 0.92);
    s0.rotation = so3::exp(Vector3d(0.05, -0.03, 0.02));
    plant.reset(s0);
    CentroidalFeedbackParams fp = CentroidalFeedbackParams::ladder();
    fp.angular_damping = mode;
    CentroidalFeedback fb(fp);
    const CentroidalState desired = CentroidalState::from_euler(
        Vector3d(0.0, 0.0, 0.9), Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero());
    const CentroidalState end = run(plant, fb, desired, pp.mass, 10.0);
    const double sag = 0.1 * pp.mass * mcpc::kGravity / fp.kp[2];  // 3.4 cm
    // Slowest pole of m s^2 + K_D s + K_P with m = 115.5: Re = -4.3 /s, so after 10 s the
    // transient is ~1e-19 of the initial error; what remains is rounding.
    EXPECT_LT((end.com - Vector3d(0.0, 0.0, 0.9 - sag)).norm(), 1e-9);
    EXPECT_LT(so3::log(end.rotation).norm(), 1e-9);
    EXPECT_LT(end.angular_velocity.norm(), 1e-9);
  }
}

// With every realistic error on (mass and inertia +10 %, 20 ms wrench lag, estimator and F/T
// noise) the loop stays stable: bounded errors around the same steady state. The bound is the
// noise fed back: per axis the stationary spread of the true state (noise_driven_std: 1 mm /
// 5 mm/s through the ladder's K_PL = 3000, K_DL = 1000, 0.11 mm; 5 mrad / 0.02 rad/s through
// K_PA = 1000, K_DA = 333, ~0.5 mrad), and over the 50 samples checked the norm stays below 4 times
// the rms over the axes (a Gaussian exceeds it with a probability below 1e-9 per sample; an
// unstable loop would grow without bound). Observed maxima (seed 7): 0.37 mm, 1.4 mrad.
TEST(ClosedLoop, StaysStableWithRealisticErrors) {
  const CentroidalPlantParams pp = CentroidalPlantParams::realistic(7);
  CentroidalPlant plant(pp);
  CentroidalState s0;
  s0.com = Vector3d(0.0, 0.0, 0.9);
  plant.reset(s0);
  const CentroidalFeedbackParams fp = CentroidalFeedbackParams::ladder();
  CentroidalFeedback fb(fp);
  const CentroidalState desired = s0;
  run(plant, fb, desired, pp.mass, 5.0);  // settle
  const double sag = 0.1 * pp.mass * mcpc::kGravity / fp.kp(2);
  const double dt = 0.002;
  double pos_var = 0.0, rot_var = 0.0;
  for (int i = 0; i < 3; ++i) {
    const double sc = mcpc::test::noise_driven_std((1.0 + pp.mass_error) * pp.mass, fp.kp(i),
                                                   fp.kd(i), 0.0, pp.wrench_lag, dt,
                                                   pp.com_position_noise, pp.com_velocity_noise);
    const double sr = mcpc::test::noise_driven_std(
        (1.0 + pp.inertia_error) * pp.inertia(i, i), fp.kp(3 + i), fp.kd(3 + i), 0.0, pp.wrench_lag,
        dt, pp.orientation_noise, pp.angular_velocity_noise);
    pos_var += sc * sc;
    rot_var += sr * sr;
  }
  double max_pos = 0.0, max_rot = 0.0;
  for (int chunk = 0; chunk < 50; ++chunk) {
    const CentroidalState s = run(plant, fb, desired, pp.mass, 0.1);
    mcpc::test::keep_max(max_pos, (s.com - Vector3d(0.0, 0.0, 0.9 - sag)).norm());
    mcpc::test::keep_max(max_rot, so3::log(s.rotation).norm());
  }
  EXPECT_LT(max_pos, 4.0 * std::sqrt(pos_var));
  EXPECT_LT(max_rot, 4.0 * std::sqrt(rot_var));
  RecordProperty("max_pos_m", std::to_string(max_pos));
  RecordProperty("max_rot_rad", std::to_string(max_rot));
}

namespace {
struct AttitudeRun {
  double max_moment = 0.0;   // peak |dw moment| [N m]
  double final_error = 0.0;  // |log(R^d R^T)| after 5 s [rad]
};

// Orientation regulation about a target with pitch `pitch` from a perturbed, spinning start; the
// wrench acts at the CoM (no lever arm) so only the angular loop matters.
AttitudeRun regulate_attitude(double pitch, mcpc::AngularDamping mode) {
  CentroidalPlant plant;
  CentroidalState s0;
  s0.com = Vector3d(0.0, 0.0, 0.9);
  s0.rotation = so3::from_euler_zyx(Vector3d(0.0, pitch, 0.0)) * so3::exp(Vector3d(0.1, 0.0, 0.1));
  s0.angular_velocity = Vector3d(0.5, -0.3, 0.4);
  plant.reset(s0);
  CentroidalFeedbackParams fp = CentroidalFeedbackParams::ladder();
  fp.angular_damping = mode;
  CentroidalFeedback fb(fp);
  const CentroidalState d = CentroidalState::from_euler(
      Vector3d(0.0, 0.0, 0.9), Vector3d::Zero(), Vector3d(0.0, pitch, 0.0), Vector3d::Zero());
  AttitudeRun out;
  for (int k = 0; k < 2500; ++k) {
    const CentroidalState& a = plant.measured_state();
    const auto& r = fb.update({d, a, Vector6d::Zero()});
    mcpc::test::keep_max(out.max_moment, r.delta_wrench.tail<3>().norm());
    mcpc::LimbWrenchCommand c;
    c.active = true;
    c.point = a.com;
    c.wrench.head<3>() = r.desired_resultant_wrench.head<3>() + 105.0 * mcpc::gravity_up();
    c.wrench.tail<3>() = r.desired_resultant_wrench.tail<3>();
    plant.set_limb_command(0, c);
    plant.step(0.002);
  }
  out.final_error = so3::log(d.rotation * plant.true_state().rotation.transpose()).norm();
  return out;
}
}  // namespace

// Why AngularDamping::kAngularVelocity is offered: with omega in the D term the attitude loop
// behaves the same at any attitude, while the paper's Euler-rate D term degrades as the target
// pitch approaches the ZYX singularity (pi/2), where alpha-dot = E^-1 omega blows up.
// Observed: omega mode peak 290-370 N m and error 2e-8 at every pitch; Euler mode at pitch 1.5
// peaks at ~5e5 N m and is still 0.1 rad off after 5 s.
TEST(ClosedLoop, AngularVelocityDampingIsUniformOverAttitude) {
  const AttitudeRun ref = regulate_attitude(0.0, mcpc::AngularDamping::kAngularVelocity);
  for (double pitch : {0.0, 0.8, 1.3, 1.5}) {
    const AttitudeRun r = regulate_attitude(pitch, mcpc::AngularDamping::kAngularVelocity);
    EXPECT_LT(r.final_error, 1e-6) << "pitch " << pitch;
    EXPECT_LT(r.max_moment, 1.2 * ref.max_moment) << "pitch " << pitch;
  }
  // Near zero attitude the paper's Euler-rate damping is equivalent ...
  const AttitudeRun e0 = regulate_attitude(0.0, mcpc::AngularDamping::kEulerRates);
  EXPECT_LT(e0.final_error, 1e-6);
  EXPECT_NEAR(e0.max_moment, ref.max_moment, 0.05 * ref.max_moment);
  // ... near the singularity it is not.
  const AttitudeRun e15 = regulate_attitude(1.5, mcpc::AngularDamping::kEulerRates);
  EXPECT_GT(e15.max_moment, 10.0 * ref.max_moment);
}
