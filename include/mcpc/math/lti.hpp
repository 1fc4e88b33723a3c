// Linear time-invariant systems: exact zero-order-hold discretization.
#pragma once

#include "mcpc/config/abi.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "mcpc/math/detail/small_dense.hpp"

namespace mcpc {

/// Matrix exponential by scaling and squaring with a Taylor series.
/// The argument is scaled so that its infinity norm is <= 0.5; 20 Taylor terms then leave a
/// truncation error below 1e-20 relative, so the result is exact to rounding. For nilpotent
/// matrices (chains of integrators, such as eq. (3) and (7)) the series terminates exactly.
template <typename Derived>
typename Derived::PlainObject matrix_exp(const Eigen::MatrixBase<Derived>& m) {
  using Plain = typename Derived::PlainObject;
  const double norm = m.cwiseAbs().rowwise().sum().maxCoeff();
  int squarings = 0;
  if (norm > 0.5) squarings = static_cast<int>(std::ceil(std::log2(norm / 0.5)));
  const Plain a = m / std::ldexp(1.0, squarings);
  Plain result = Plain::Identity(m.rows(), m.cols());
  Plain term = Plain::Identity(m.rows(), m.cols());
  for (int k = 1; k <= 20; ++k) {
    term = (term * a) / static_cast<double>(k);
    result += term;
  }
  for (int i = 0; i < squarings; ++i)
    result = (result * result).eval();
  return result;
}

/// A continuous-time LTI system x' = A x + B u, y = C x (no direct feedthrough).
template <int Nx, int Nu, int Ny>
struct ContinuousLti {
  Eigen::Matrix<double, Nx, Nx> a;
  Eigen::Matrix<double, Nx, Nu> b;
  Eigen::Matrix<double, Ny, Nx> c;
};

/// Its discrete-time counterpart x[k+1] = A x[k] + B u[k], y[k] = C x[k].
template <int Nx, int Nu, int Ny>
struct DiscreteLti {
  Eigen::Matrix<double, Nx, Nx> a;
  Eigen::Matrix<double, Nx, Nu> b;
  Eigen::Matrix<double, Ny, Nx> c;
  double dt = 0.0;  ///< sampling period [s]
};

/// Exact zero-order-hold discretization with period dt [s]:
/// A_d = exp(A dt), B_d = int_0^dt exp(A s) ds B, from the exponential of [[A, B], [0, 0]] dt.
///
/// On plain arrays (detail::dense::small_expm, the algorithm of matrix_exp above): the planner
/// discretizes in every translation unit that includes it (header-only), and the Eigen
/// expressions of a fixed-size (Nx + Nu) x (Nx + Nu) exponential cost about half a second of g++
/// time there.
template <int Nx, int Nu, int Ny>
DiscreteLti<Nx, Nu, Ny> discretize_zoh(const ContinuousLti<Nx, Nu, Ny>& sys, double dt) {
  constexpr int kN = Nx + Nu;
  detail::dense::SmallMat<kN, kN> m;
  for (int i = 0; i < kN; ++i) {
    for (int j = 0; j < kN; ++j) {
      m.v[i][j] = i >= Nx ? 0.0 : (j < Nx ? sys.a(i, j) : sys.b(i, j - Nx)) * dt;
    }
  }
  const detail::dense::SmallMat<kN, kN> e = detail::dense::small_expm(m);
  DiscreteLti<Nx, Nu, Ny> d;
  for (int i = 0; i < Nx; ++i) {
    for (int j = 0; j < Nx; ++j)
      d.a(i, j) = e.v[i][j];
    for (int j = 0; j < Nu; ++j)
      d.b(i, j) = e.v[i][Nx + j];
  }
  d.c = sys.c;
  d.dt = dt;
  return d;
}

/// The jerk-input triple integrator of eq. (3) / (7): state [p, p', p''], input p''', output
/// [p, inertia * p''] where inertia is the mass m [kg] (linear axes) or I_* [kg m^2] (angular).
inline ContinuousLti<3, 1, 2> triple_integrator(double inertia) {
  ContinuousLti<3, 1, 2> s;
  s.a << 0, 1, 0, 0, 0, 1, 0, 0, 0;
  s.b << 0, 0, 1;
  s.c << 1, 0, 0, 0, 0, inertia;
  return s;
}

}  // namespace mcpc
