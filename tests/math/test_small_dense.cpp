// The fixed-size eigenvalue and SVD routines of the Riccati checks (math/detail/small_dense.hpp)
// against matrices whose spectrum is known exactly and against Eigen's EigenSolver / JacobiSVD.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "mcpc/math/dare.hpp"
#include "mcpc/math/detail/small_dense.hpp"

namespace {

constexpr double kEps = std::numeric_limits<double>::epsilon();

template <int N>
double radius_of(const Eigen::Matrix<double, N, N>& m) {
  double h[N][N];
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      h[i][j] = m(i, j);
  return mcpc::detail::dense::small_spectral_radius<N>(h);
}

// Eigen's general eigensolver, one (dynamic-size) instantiation for every size.
double eigen_radius(const Eigen::MatrixXd& m) {
  Eigen::EigenSolver<Eigen::MatrixXd> es(m, false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

template <int N>
Eigen::Matrix<double, N, N> random_orthogonal(std::mt19937& rng) {
  std::normal_distribution<double> g;
  Eigen::Matrix<double, N, N> m;
  for (int i = 0; i < N * N; ++i)
    m(i) = g(rng);
  return Eigen::HouseholderQR<Eigen::Matrix<double, N, N>>(m).householderQ();
}

// Q T Q' with T block upper triangular: 2 x 2 blocks [a b; -b a] (eigenvalues a +- i b, modulus
// hypot(a, b)) and 1 x 1 blocks on the diagonal, entries of size `coupling` above. The exact
// spectral radius is known; Q is orthogonal, so the eigenvalue condition is that of T.
template <int N>
void check_known_spectrum(std::mt19937& rng, double coupling) {
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  Eigen::Matrix<double, N, N> t = Eigen::Matrix<double, N, N>::Zero();
  double exact = 0.0;
  int i = 0;
  while (i < N) {
    if (i + 1 < N && u(rng) > 0.0) {
      const double a = u(rng), b = u(rng);
      t(i, i) = a;
      t(i, i + 1) = b;
      t(i + 1, i) = -b;
      t(i + 1, i + 1) = a;
      exact = std::max(exact, std::hypot(a, b));
      i += 2;
    } else {
      t(i, i) = u(rng);
      exact = std::max(exact, std::abs(t(i, i)));
      i += 1;
    }
  }
  for (int r = 0; r < N; ++r)
    for (int c = r + 2; c < N; ++c)
      t(r, c) = coupling * u(rng);
  const Eigen::Matrix<double, N, N> q = random_orthogonal<N>(rng);
  const Eigen::Matrix<double, N, N> m = q * t * q.transpose();
  // Backward stable: the eigenvalues of a matrix within c N eps ||M|| of M; with ||T|| ~ 2 and
  // the coupling <= 1 the eigenvalue condition stays below ~10 (checked against EigenSolver
  // below too): 100 eps leaves room for both.
  EXPECT_NEAR(radius_of<N>(m), exact, 100.0 * kEps * std::max(1.0, exact)) << m;
  EXPECT_NEAR(radius_of<N>(m), eigen_radius(m), 100.0 * kEps * std::max(1.0, exact)) << m;
}

}  // namespace

TEST(SmallEigen, SpectralRadiusOfKnownSpectra) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    check_known_spectrum<1>(rng, 0.0);
    check_known_spectrum<2>(rng, 0.0);
    check_known_spectrum<3>(rng, 0.0);
    check_known_spectrum<3>(rng, 1.0);
    check_known_spectrum<4>(rng, 1.0);
    check_known_spectrum<6>(rng, 0.5);
  }
}

TEST(SmallEigen, SpectralRadiusMatchesEigenSolverOnRandomMatrices) {
  std::mt19937 rng(11);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 500; ++trial) {
    Eigen::Matrix3d m3;
    Eigen::Matrix4d m4;
    for (int i = 0; i < 9; ++i)
      m3(i) = g(rng);
    for (int i = 0; i < 16; ++i)
      m4(i) = g(rng);
    // Gaussian matrices: eigenvalue condition numbers rarely beyond 1e3, both solvers backward
    // stable: they agree to ~1e3 eps ||M||.
    EXPECT_NEAR(radius_of<3>(m3), eigen_radius(m3), 1e-12 * m3.norm()) << m3;
    EXPECT_NEAR(radius_of<4>(m4), eigen_radius(m4), 1e-12 * m4.norm()) << m4;
  }
}

// A Jordan block J of eigenvalue 0.99 and the triple integrator's closed loop in graded units
// (x' = diag(1, 1e-6, 1e-12) x gives entries from 1e-12 to 1e12): the balancing keeps the result
// that of the well-scaled matrix.
TEST(SmallEigen, SpectralRadiusOfDefectiveAndGradedMatrices) {
  Eigen::Matrix3d jordan;
  jordan << 0.99, 1.0, 0.0, 0.0, 0.99, 1.0, 0.0, 0.0, 0.99;
  // The computed block is upper triangular already: exact.
  EXPECT_EQ(radius_of<3>(jordan), 0.99);
  // Rotated, a Jordan block of size 3 has eigenvalue condition eps^(-2/3): error ~ eps^(1/3).
  std::mt19937 rng(3);
  const Eigen::Matrix3d q = random_orthogonal<3>(rng);
  EXPECT_NEAR(radius_of<3>(q * jordan * q.transpose()), 0.99, 1e-4);
  const double dt = 0.005;
  Eigen::Matrix3d a;
  a << 1, dt, dt * dt / 2, 0, 1, dt, 0, 0, 1;
  const Eigen::Vector3d b(dt * dt * dt / 6, dt * dt / 2, dt);
  const Eigen::RowVector3d k(1194.18272003188, 694.097645383848, 201.716007628438);  // Table I
  const Eigen::Matrix3d ac = a - b * k;
  const double rho = radius_of<3>(ac);
  EXPECT_NEAR(rho, 0.99136047647922, 1e-12);  // docs/preview.md, mcpc-gains
  EXPECT_NEAR(rho, eigen_radius(ac), 1e-13);
  const Eigen::Matrix3d d = Eigen::Vector3d(1.0, 1e-6, 1e-12).asDiagonal();
  EXPECT_NEAR(radius_of<3>(d * ac * d.inverse()), rho, 1e-13);
  EXPECT_NEAR(radius_of<3>(d.inverse() * ac * d), rho, 1e-13);
  // The public wrapper takes the same path for fixed sizes and EigenSolver for dynamic ones.
  EXPECT_EQ(mcpc::spectral_radius(ac), rho);
  EXPECT_NEAR(mcpc::spectral_radius(Eigen::MatrixXd(ac)), rho, 1e-13);
}

TEST(SmallEigen, SpectralRadiusRejectsNonFiniteEntries) {
  Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
  m(1, 2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(std::isnan(radius_of<3>(m)));
  m(1, 2) = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(std::isnan(radius_of<3>(m)));
  // Huge and tiny but finite entries: no overflow or underflow on the way. A rotation-scaling
  // block 1e300 [1 1; -1 1] (eigenvalues 1e300 (1 +- i)) coupled to a third state.
  m << 1e300, 1e300, 1e290, -1e300, 1e300, 0.0, 1e280, 0.0, 0.5e300;
  EXPECT_NEAR(radius_of<3>(m), std::sqrt(2.0) * 1e300, 1e-13 * 1e300);
  EXPECT_NEAR(radius_of<3>(Eigen::Matrix3d(1e-300 * m / 1e300)), std::sqrt(2.0) * 1e-300,
              1e-13 * 1e-300);
}

// Singular values against JacobiSVD, and U orthogonal with U' W having orthogonal rows of norms
// sigma (the decomposition W = U diag(sigma) Y').
TEST(SmallEigen, LeftSingularVectorsMatchJacobiSvd) {
  std::mt19937 rng(5);
  std::normal_distribution<double> g;
  for (int trial = 0; trial < 300; ++trial) {
    Eigen::Matrix<double, 3, 9> m;
    for (int i = 0; i < 27; ++i)
      m(i) = g(rng);
    if (trial % 3 == 1) m.row(2) = 0.5 * m.row(0) - 2.0 * m.row(1);  // rank 2
    if (trial % 3 == 2) m.row(1) = 1e-9 * m.row(1);                  // graded
    double w[3][9], u[3][3], sigma[3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 9; ++j)
        w[i][j] = m(i, j);
    ASSERT_TRUE((mcpc::detail::dense::small_left_singular<3, 9>(w, u, sigma)));
    Eigen::Matrix3d um;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        um(i, j) = u[i][j];
    EXPECT_LT((um.transpose() * um - Eigen::Matrix3d::Identity()).norm(), 1e-14);
    const Eigen::Matrix<double, 3, 9> y = um.transpose() * m;
    Eigen::Vector3d s(sigma[0], sigma[1], sigma[2]);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(y.row(i).norm(), s(i), 1e-14 * m.norm());
      for (int j = i + 1; j < 3; ++j)
        EXPECT_LT(std::abs(y.row(i).dot(y.row(j))), 1e-14 * m.squaredNorm());
    }
    std::sort(s.data(), s.data() + 3, std::greater<double>());
    const Eigen::Vector3d ref = Eigen::JacobiSVD<Eigen::Matrix<double, 3, 9>>(m).singularValues();
    EXPECT_LT((s - ref).norm(), 1e-14 * ref(0)) << s.transpose() << " vs " << ref.transpose();
    if (trial % 3 == 1) {
      EXPECT_LT(s(2), 1e-14 * s(0));
    }
  }
  double w[2][2] = {{1.0, std::numeric_limits<double>::quiet_NaN()}, {0.0, 1.0}};
  double u[2][2], sigma[2];
  EXPECT_FALSE((mcpc::detail::dense::small_left_singular<2, 2>(w, u, sigma)));
}
