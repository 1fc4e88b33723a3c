// DCM gain conversion, Appendix A eq. (19).
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "mcpc/stabilizer/centroidal_feedback.hpp"
#include "mcpc/stabilizer/dcm_gains.hpp"

using mcpc::Vector3d;

// The paper: m = 105, omega^2 = 9.8 / 0.95 = 10.3, K_xi = 2 -> K_PL = 2163, K_DL = 674.
TEST(DcmGains, ReproducesAppendixA) {
  // With the paper's rounded omega^2 = 10.3 the printed values come out to the unit.
  const auto rounded = mcpc::linear_gains_from_dcm(105.0, std::sqrt(10.3), Vector3d::Constant(2.0));
  EXPECT_NEAR(rounded.kp.x(), 2163.0, 0.5);
  EXPECT_NEAR(rounded.kd.x(), 674.0, 0.5);
  // With the exact omega^2 = 9.8 / 0.95 = 10.3158: K_PL = 2166.3 (0.15 % above the rounded value)
  // and K_DL = 674.5.
  const double omega = mcpc::lipm_omega(0.95, 9.8);
  EXPECT_NEAR(omega * omega, 9.8 / 0.95, 1e-12);
  const auto g = mcpc::linear_gains_from_dcm(105.0, omega, Vector3d(2.0, 2.0, 2.0));
  EXPECT_NEAR(g.kp.x(), 105.0 * 9.8 / 0.95 * 2.0, 1e-9);
  EXPECT_NEAR(g.kp.x(), 2163.0, 0.002 * 2163.0);
  EXPECT_NEAR(g.kd.y(), 674.0, 0.001 * 674.0);
  // ... which "roughly matches" Table III (2000, 666) as the paper says: within 10 %.
  EXPECT_NEAR(g.kp.x() / 2000.0, 1.0, 0.1);
  EXPECT_NEAR(g.kd.x() / 666.0, 1.0, 0.02);
}

// The PD of eq. (11b) with gains (19) equals the DCM law (18b)-(18c):
// f^c - f^d = m omega^2 K_xi (xi^d - xi^a), xi = c + c-dot / omega.
TEST(DcmGains, FeedbackEqualsDcmProportionalControl) {
  const double m = 105.0, omega = mcpc::lipm_omega(0.95);
  const Vector3d k_xi(2.0, 1.5, 3.0);
  const auto params = mcpc::feedback_params_from_dcm(m, omega, k_xi);
  mcpc::CentroidalFeedback fb(params);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  for (int i = 0; i < 100; ++i) {
    mcpc::CentroidalState d, a;
    d.com = Vector3d(u(rng), u(rng), u(rng));
    a.com = Vector3d(u(rng), u(rng), u(rng));
    d.com_velocity = Vector3d(u(rng), u(rng), u(rng));
    a.com_velocity = Vector3d(u(rng), u(rng), u(rng));
    const Vector3d xi_d = d.com + d.com_velocity / omega;
    const Vector3d xi_a = a.com + a.com_velocity / omega;
    const Vector3d expected = m * omega * omega * k_xi.cwiseProduct(xi_d - xi_a);
    const auto r = fb.update({d, a, mcpc::Vector6d::Zero()});
    EXPECT_LT((r.delta_wrench.head<3>() - expected).norm(), 1e-9 * (1.0 + expected.norm()));
  }
  // The angular part is taken from the base params (Table III: zero).
  EXPECT_EQ(params.kp.tail<3>(), Vector3d::Zero());
}

TEST(DcmGains, InvalidInputThrows) {
  EXPECT_THROW(mcpc::lipm_omega(0.0), std::invalid_argument);
  EXPECT_THROW(mcpc::lipm_omega(-1.0), std::invalid_argument);
  EXPECT_THROW(mcpc::linear_gains_from_dcm(0.0, 3.0, Vector3d::Ones()), std::invalid_argument);
  EXPECT_THROW(mcpc::linear_gains_from_dcm(100.0, 0.0, Vector3d::Ones()), std::invalid_argument);
  EXPECT_THROW(mcpc::linear_gains_from_dcm(100.0, 3.0, Vector3d(1.0, -1.0, 1.0)),
               std::invalid_argument);
}
