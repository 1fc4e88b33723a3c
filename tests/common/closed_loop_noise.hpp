// Stationary spread of a PD(+I)-controlled rigid body under measurement noise, for the bounds of
// the closed-loop tests on the centroidal plant (CentroidalPlantParams::realistic()).
//
// One axis: a body of inertia `inertia` (mass [kg] or moment of inertia [kg m^2]) driven through
// the plant's first-order wrench lag (time constant `lag` [s], exact over each period dt) by the
// command u = -K_P (x + n_x) - K_D (v + n_v) + I, with I the integral term, I' = -K_I (x + n_x).
// n_x, n_v are the estimator's white noises (standard deviations sigma_x, sigma_v per sample).
// With s = [x, v, f, I] the closed loop is s_{k+1} = A s_k + B n_k; the stationary covariance
// solves the Stein equation P = A P A' + B S B', computed here by doubling. The returned value is
// sqrt(P_xx): the standard deviation of the true position about its steady state.
//
// It is the linearization of one axis of the plant (no rotation-translation coupling, no
// contact constraints); the tests use it for the scale of the noise-driven error, with a margin
// for the norm over three axes and for the maximum over the samples a test looks at.
#pragma once

#include <Eigen/Dense>
#include <cmath>

namespace mcpc::test {

inline double noise_driven_std(double inertia, double kp, double kd, double ki, double lag,
                               double dt, double sigma_x, double sigma_v) {
  const double a = lag > 0.0 ? std::exp(-dt / lag) : 0.0;  // weight of the previous force
  Eigen::Matrix4d am;
  am << 1.0, dt, 0.5 * dt * dt / inertia, 0.0,  //
      0.0, 1.0, dt / inertia, 0.0,              //
      -(1.0 - a) * kp, -(1.0 - a) * kd, a, 1.0 - a, -ki * dt, 0.0, 0.0, 1.0;
  Eigen::Matrix<double, 4, 2> bm;
  bm << 0.0, 0.0, 0.0, 0.0, -(1.0 - a) * kp, -(1.0 - a) * kd, -ki * dt, 0.0;
  const int n = ki > 0.0 ? 4 : 3;  // without K_I the integral state is absent
  Eigen::MatrixXd ak = am.topLeftCorner(n, n);
  Eigen::MatrixXd p = bm.topRows(n) *
                      Eigen::Vector2d(sigma_x * sigma_x, sigma_v * sigma_v).asDiagonal() *
                      bm.topRows(n).transpose();
  // Doubling: P <- P + A_k P A_k', A_k <- A_k^2 sums A^i B S B' A'^i over i < 2^k.
  for (int k = 0; k < 60; ++k) {
    p += ak * p * ak.transpose();
    ak = (ak * ak).eval();
  }
  return std::sqrt(p(0, 0));
}

}  // namespace mcpc::test
