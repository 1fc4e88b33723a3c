// Centroidal feedback (eq. 11-12) closing the loop around the centroidal plant. The wrench is split
// equally between two feet (no contact constraints: the distribution is another module's job);
// the test checks signs, frames and the steady state predicted by the model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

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
CentroidalState run(CentroidalPlant& plant, const CentroidalFeedback& fb,
                    const CentroidalState& desired, double nominal_mass, double seconds) {
  const double dt = 0.002;
  const Vector3d feet[2] = {Vector3d(0.0, 0.1, 0.0), Vector3d(0.0, -0.1, 0.0)};
  const int steps = static_cast<int>(std::lround(seconds / dt));
  for (int k = 0; k < steps; ++k) {
    const CentroidalState& actual = plant.measured_state();
    // Static target: the projected planned resultant wrench w_bar^p' is zero.
    const auto r = fb.compute(desired, actual, Vector6d::Zero());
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
    const CentroidalFeedback fb(fp);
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
// noise) the loop stays stable: bounded errors around the same steady state.
TEST(ClosedLoop, StaysStableWithRealisticErrors) {
  const CentroidalPlantParams pp = CentroidalPlantParams::realistic(7);
  CentroidalPlant plant(pp);
  CentroidalState s0;
  s0.com = Vector3d(0.0, 0.0, 0.9);
  plant.reset(s0);
  const CentroidalFeedback fb(CentroidalFeedbackParams::ladder());
  const CentroidalState desired = s0;
  run(plant, fb, desired, pp.mass, 5.0);  // settle
  const double sag = 0.1 * pp.mass * mcpc::kGravity / 3000.0;
  // Noise of 1 mm / 5 mm/s through K_P, K_D is ~6 N rms of force, a few 0.1 mm of motion of a
  // 115 kg body; an unstable loop would grow without bound. Observed maxima (seed 7): 0.37 mm, 1.4
  // mrad.
  double max_pos = 0.0, max_rot = 0.0;
  for (int chunk = 0; chunk < 50; ++chunk) {
    const CentroidalState s = run(plant, fb, desired, pp.mass, 0.1);
    max_pos = std::max(max_pos, (s.com - Vector3d(0.0, 0.0, 0.9 - sag)).norm());
    max_rot = std::max(max_rot, so3::log(s.rotation).norm());
  }
  EXPECT_LT(max_pos, 2e-3);
  EXPECT_LT(max_rot, 5e-3);
}
