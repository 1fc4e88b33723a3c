#include <gtest/gtest.h>

#include <cmath>

#include "mcpc/math/lti.hpp"

TEST(Lti, TripleIntegratorZohIsClosedForm) {
  for (double dt : {0.001, 0.002, 0.005, 0.1, 1.7}) {
    const auto d = mcpc::discretize_zoh(mcpc::triple_integrator(105.0), dt);
    Eigen::Matrix3d a;
    a << 1, dt, dt * dt / 2, 0, 1, dt, 0, 0, 1;
    const Eigen::Vector3d b(dt * dt * dt / 6, dt * dt / 2, dt);
    EXPECT_LT((d.a - a).norm(), 1e-15 * a.norm()) << dt;
    EXPECT_LT((d.b - b).norm(), 1e-15 * b.norm()) << dt;
    EXPECT_EQ(d.c(1, 2), 105.0);
    EXPECT_EQ(d.dt, dt);
  }
}

// A harmonic oscillator x'' = -w^2 x with a force input has a closed-form ZOH discretization; its
// norm needs scaling and squaring, so this checks the non-nilpotent path of matrix_exp.
TEST(Lti, OscillatorZohIsClosedForm) {
  const double w = 7.0;
  mcpc::ContinuousLti<2, 1, 1> sys;
  sys.a << 0, 1, -w * w, 0;
  sys.b << 0, 1;
  sys.c << 1, 0;
  for (double dt : {0.01, 0.3, 2.0}) {
    const auto d = mcpc::discretize_zoh(sys, dt);
    const double c = std::cos(w * dt), s = std::sin(w * dt);
    Eigen::Matrix2d a;
    a << c, s / w, -w * s, c;
    const Eigen::Vector2d b((1 - c) / (w * w), s / w);
    EXPECT_LT((d.a - a).norm(), 1e-13) << dt;
    EXPECT_LT((d.b - b).norm(), 1e-13) << dt;
  }
}
