#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "common/alloc_counter.hpp"
#include "common/fixture_reader.hpp"
#include "common/keep_max.hpp"
#include "mcpc/math/dare.hpp"

using mcpc::DareStatus;
using mcpc::solve_dare;

namespace {

template <int R, int C>
Eigen::Matrix<double, R, C> to_matrix(const std::vector<double>& v) {
  EXPECT_EQ(v.size(), static_cast<std::size_t>(R * C));
  Eigen::Matrix<double, R, C> m;
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j)
      m(i, j) = v[static_cast<std::size_t>(i * C + j)];
  return m;
}

double g_worst_p = 0.0, g_worst_k = 0.0;  // worst relative errors vs scipy, reported below

constexpr double kEps = std::numeric_limits<double>::epsilon();

// The same cases solved to 60 digits (scripts/dare_exact_reference.py): P and K rounded to
// double, and S = ||(I - A_c' (x) A_c')^-1||_2 at the solution.
const mcpc::test::FixtureCase& exact_case(const std::string& name) {
  static const std::vector<mcpc::test::FixtureCase> cases =
      mcpc::test::read_fixture(MCPC_SOURCE_DIR "/tests/fixtures/math/dare_exact.txt");
  for (const auto& c : cases) {
    if (c.name == name) return c;
  }
  throw std::runtime_error("no exact solution for " + name);
}

// Relative residual ||Ric(P)||_F / ||P||_F of a double-precision P, evaluated in long double
// (64-bit mantissa): the residual of the P the solver returned, not of its rounding-prone
// double evaluation (DareResult::residual, which cancels down to 1e-19 where the true value is
// 1e-16).
template <int N, int M>
double residual_long_double(const Eigen::Matrix<double, N, N>& a,
                            const Eigen::Matrix<double, N, M>& b,
                            const Eigen::Matrix<double, N, N>& q,
                            const Eigen::Matrix<double, M, M>& r,
                            const Eigen::Matrix<double, N, N>& p) {
  using LN = Eigen::Matrix<long double, N, N>;
  const LN al = a.template cast<long double>(), ql = q.template cast<long double>();
  const LN pl = p.template cast<long double>();
  const Eigen::Matrix<long double, N, M> bl = b.template cast<long double>();
  const Eigen::Matrix<long double, M, M> s =
      r.template cast<long double>() + bl.transpose() * pl * bl;
  const Eigen::Matrix<long double, M, N> kl = s.ldlt().solve(bl.transpose() * pl * al);
  const LN ric = al.transpose() * pl * al + ql - al.transpose() * pl * bl * kl - pl;
  return static_cast<double>(ric.norm() / pl.norm());
}

template <int N, int M>
void check_case(const mcpc::test::FixtureCase& c) {
  const auto a = to_matrix<N, N>(c.at("A"));
  const auto b = to_matrix<N, M>(c.at("B"));
  const auto q = to_matrix<N, N>(c.at("Q"));
  const auto r = to_matrix<M, M>(c.at("R"));
  const auto p_ref = to_matrix<N, N>(c.at("P"));
  const auto k_ref = to_matrix<M, N>(c.at("K"));
  const mcpc::test::FixtureCase& e = exact_case(c.name);
  const auto p_exact = to_matrix<N, N>(e.at("P"));
  const auto k_exact = to_matrix<M, N>(e.at("K"));
  const double stein = e.at("S").at(0);
  const auto res = solve_dare<N, M>(a, b, q, r);
  ASSERT_EQ(res.status, DareStatus::kConverged) << c.name << ": " << res.message;
  const Eigen::Matrix<double, M, N> k =
      (r + b.transpose() * res.p * b).ldlt().solve(b.transpose() * res.p * a);
  // Full double precision, as docs/preview.md claims. The exact P rounded to double has a
  // residual below ||I - A_c' (x) A_c'|| eps/2 <= (1 + ||A_c||^2) eps/2 ~ eps (|lambda(A_c)| < 1,
  // ||A_c|| ~ 1 here); evaluating it adds a few eps. 8 eps is what a solver that reaches double
  // precision leaves; the doubling iterate alone (no Newton step) leaves ~1e-10.
  const double true_residual = residual_long_double<N, M>(a, b, q, r, res.p);
  EXPECT_LT(true_residual, 8.0 * kEps) << c.name;
  // Forward error: the residual map is I - A_c' (x) A_c' to first order at the solution, so a
  // residual rho puts P within S rho of the exact one (S from the fixture, 6 .. 1.3e4).
  const double p_error = (res.p - p_exact).norm() / p_exact.norm();
  EXPECT_LT(p_error, stein * 8.0 * kEps) << c.name;
  // docs/preview.md quotes P and K to 2e-14 of the 60-digit solution (measured 5e-16 .. 9e-15;
  // the doubling iterate without the Newton steps is 1e-10 off).
  const double k_error = (k - k_exact).norm() / k_exact.norm();
  EXPECT_LT(p_error, 2e-14) << c.name;
  EXPECT_LT(k_error, 2e-14) << c.name;
  // Against scipy: scipy's own solution is off the exact one by what the fixtures say (up to
  // 8e-13 for K); mcpc's difference to it is at most that plus mcpc's own error.
  const double scipy_p = (p_ref - p_exact).norm() / p_exact.norm();
  const double scipy_k = (k_ref - k_exact).norm() / k_exact.norm();
  EXPECT_LT((res.p - p_ref).norm() / p_ref.norm(), scipy_p + stein * 8.0 * kEps) << c.name;
  mcpc::test::keep_max(g_worst_p, (res.p - p_ref).norm() / p_ref.norm());
  EXPECT_LT((k - k_ref).norm() / k_ref.norm(), scipy_k + 2e-14) << c.name;
  mcpc::test::keep_max(g_worst_k, (k - k_ref).norm() / k_ref.norm());
  // The residual the solver reports is the same quantity evaluated in double: rounding-sized too.
  EXPECT_LT(res.residual, 8.0 * kEps) << c.name;
  EXPECT_LT(res.spectral_radius, 1.0) << c.name;
  EXPECT_NEAR(res.spectral_radius, mcpc::spectral_radius(a - b * k_ref), 1e-9) << c.name;
  EXPECT_GT(res.iterations, 0);
  EXPECT_LE(res.iterations, 100);
  // P is symmetric positive semidefinite.
  EXPECT_LT((res.p - res.p.transpose()).norm(), 1e-12 * res.p.norm());
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> eig(res.p);
  EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-12 * res.p.norm());
}

}  // namespace

TEST(Dare, MatchesScipyOnAllFixtures) {
  const auto cases =
      mcpc::test::read_fixture(MCPC_SOURCE_DIR "/tests/fixtures/math/dare_cases.txt");
  ASSERT_GE(cases.size(), 6u);
  int triple = 0;
  for (const auto& c : cases) {
    ASSERT_EQ(c.dims.size(), 2u);
    if (c.dims[0] == 3 && c.dims[1] == 1) {
      check_case<3, 1>(c);
      ++triple;
    } else if (c.dims[0] == 4 && c.dims[1] == 2) {
      check_case<4, 2>(c);
    } else {
      FAIL() << "unexpected fixture dimensions in " << c.name;
    }
  }
  EXPECT_GE(triple, 5);  // includes the paper's m = 105 kg case
  RecordProperty("worst_relative_error_P", std::to_string(g_worst_p));
  RecordProperty("worst_relative_error_K", std::to_string(g_worst_k));
  std::printf("DARE vs scipy: worst relative error P %.2e, K %.2e\n", g_worst_p, g_worst_k);
}

namespace {
mcpc::DareResult<3> solve3(const Eigen::Matrix3d& a, const Eigen::Vector3d& b,
                           const Eigen::Matrix3d& q, const Eigen::Matrix<double, 1, 1>& r,
                           const mcpc::DareOptions& opt = {}) {
  return solve_dare<3, 1>(a, b, q, r, opt);
}
struct Triple {
  Eigen::Matrix3d a;
  Eigen::Vector3d b;
  Eigen::Matrix3d q;
  Eigen::Matrix<double, 1, 1> r;
  Triple() {
    const double dt = 0.005;
    a << 1, dt, dt * dt / 2, 0, 1, dt, 0, 0, 1;
    b << dt * dt * dt / 6, dt * dt / 2, dt;
    q = Eigen::Vector3d(200.0, 0.0, 5e-4 * 105 * 105).asDiagonal();
    r << 1e-8;
  }
};
}  // namespace

TEST(Dare, RejectsNonFiniteInput) {
  Triple t;
  t.a(1, 2) = std::numeric_limits<double>::quiet_NaN();
  const auto res = solve3(t.a, t.b, t.q, t.r);
  EXPECT_EQ(res.status, DareStatus::kInvalidInput);
  EXPECT_TRUE(res.p.array().isNaN().all()) << "a failed solve must not return a plausible P";
  Triple u;
  u.q(0, 0) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(solve3(u.a, u.b, u.q, u.r).status, DareStatus::kInvalidInput);
}

TEST(Dare, RejectsRNotPositiveDefinite) {
  Triple t;
  for (double r : {0.0, -1e-8}) {
    t.r << r;
    const auto res = solve3(t.a, t.b, t.q, t.r);
    EXPECT_EQ(res.status, DareStatus::kInvalidInput) << r;
    EXPECT_NE(std::string(res.message).find("R"), std::string::npos) << res.message;
  }
}

TEST(Dare, RejectsQNotPositiveSemidefinite) {
  Triple t;
  t.q(1, 1) = -1.0;
  auto res = solve3(t.a, t.b, t.q, t.r);
  EXPECT_EQ(res.status, DareStatus::kInvalidInput);
  EXPECT_NE(std::string(res.message).find("Q"), std::string::npos) << res.message;
  Triple s;
  s.q(0, 1) = 1.0;  // not symmetric
  EXPECT_EQ(solve3(s.a, s.b, s.q, s.r).status, DareStatus::kInvalidInput);
}

TEST(Dare, DetectsUnstabilizableAndUndetectablePairs) {
  Triple t;
  // No input reaches the integrator chain's marginal modes.
  EXPECT_EQ(solve3(t.a, Eigen::Vector3d::Zero(), t.q, t.r).status, DareStatus::kNotStabilizable);
  // Input on the position only: velocity and acceleration (eigenvalue 1) are unreachable.
  EXPECT_EQ(solve3(t.a, Eigen::Vector3d(1, 0, 0), t.q, t.r).status, DareStatus::kNotStabilizable);
  // Nothing is weighted: the marginal modes are unobservable in the cost.
  EXPECT_EQ(solve3(t.a, t.b, Eigen::Matrix3d::Zero(), t.r).status, DareStatus::kNotDetectable);
  // Only the acceleration is weighted: the position and velocity modes are undetectable.
  const Eigen::Matrix3d q_acc = Eigen::Vector3d(0, 0, 1).asDiagonal();
  EXPECT_EQ(solve3(t.a, t.b, q_acc, t.r).status, DareStatus::kNotDetectable);
}

TEST(Dare, AcceptsStableUncontrollableMode) {
  Eigen::Matrix2d a;
  a << 0.5, 0.0, 0.0, 1.2;  // the stable mode 0.5 is unreachable, the unstable one is reachable
  const Eigen::Vector2d b(0.0, 1.0);
  const Eigen::Matrix2d q = Eigen::Matrix2d::Identity();
  Eigen::Matrix<double, 1, 1> r;
  r << 1.0;
  const auto res = solve_dare<2, 1>(a, b, q, r, {});
  ASSERT_EQ(res.status, DareStatus::kConverged) << res.message;
  // The decoupled scalar DAREs: p1 = 0.25 p1 + 1 -> 4/3; p2 = 1.44 p2 + 1 - 1.44 p2^2 / (1 + p2).
  EXPECT_NEAR(res.p(0, 0), 4.0 / 3.0, 1e-12);
  const double p2 = res.p(1, 1);
  EXPECT_NEAR(p2, 1.44 * p2 + 1.0 - 1.44 * p2 * p2 / (1.0 + p2), 1e-10);
  EXPECT_NEAR(res.p(0, 1), 0.0, 1e-12);
}

TEST(Dare, ReportsIterationLimitAndBadOptions) {
  Triple t;
  mcpc::DareOptions opt;
  opt.max_iterations = 2;
  const auto res = solve3(t.a, t.b, t.q, t.r, opt);
  EXPECT_EQ(res.status, DareStatus::kIterationLimit);
  EXPECT_EQ(res.iterations, 2);
  EXPECT_GT(res.residual, 1e-6);  // two doubling steps are far from converged here
  opt.max_iterations = 0;
  EXPECT_EQ(solve3(t.a, t.b, t.q, t.r, opt).status, DareStatus::kInvalidInput);
  opt.max_iterations = 10;
  opt.tolerance = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(solve3(t.a, t.b, t.q, t.r, opt).status, DareStatus::kInvalidInput);
}

TEST(Dare, FixedSizeSolveAllocatesNothing) {
  Triple t;
  mcpc::test::AllocationScope scope;
  const auto res = solve3(t.a, t.b, t.q, t.r);
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_TRUE(res.ok());
}

// A jerk weight 1e-60 or 1e-300 next to Q ~ 1e2 is beyond double precision: the doubling stops
// after one step at an iterate whose relative residual is ~1 (spectral radius 1.000000). Such an
// iterate is not a solution and must not be reported as one.
TEST(Dare, RejectsAnIterateThatDoesNotSolveTheEquation) {
  for (const double r : {1e-60, 1e-300}) {
    Triple t;
    t.r << r;
    const auto res = solve3(t.a, t.b, t.q, t.r);
    EXPECT_EQ(res.status, DareStatus::kNumericalFailure)
        << "R = " << r << ": residual " << res.residual;
    EXPECT_NE(std::string(res.message).find("residual"), std::string::npos) << res.message;
    EXPECT_TRUE(res.p.array().isNaN().all()) << "R = " << r;
  }
  // Weights whose doubling iterates overflow: Q = 1e300 I is finite, symmetric and PSD, but
  // H_1 = Q + A'Q W^-1 A is not representable. kNumericalFailure, not a converged infinity.
  {
    Triple t;
    t.q = 1e300 * Eigen::Matrix3d::Identity();
    const auto res = solve3(t.a, t.b, t.q, t.r);
    EXPECT_EQ(res.status, DareStatus::kNumericalFailure) << res.message;
    EXPECT_TRUE(res.p.array().isNaN().all());
  }
  // A tolerance of 0.5 stops the doubling at once (residual 0.5); the option is rejected.
  Triple t;
  mcpc::DareOptions opt;
  opt.tolerance = 0.5;
  const auto loose = solve3(t.a, t.b, t.q, t.r, opt);
  EXPECT_EQ(loose.status, DareStatus::kInvalidInput);
  EXPECT_NE(std::string(loose.message).find("tolerance"), std::string::npos) << loose.message;
  // The largest accepted tolerance still ends in a solution (the Newton steps finish the job).
  opt.tolerance = 1e-3;  // kDareMaxTolerance
  const auto edge = solve3(t.a, t.b, t.q, t.r, opt);
  ASSERT_EQ(edge.status, DareStatus::kConverged) << edge.message;
  EXPECT_LE(edge.residual, 1e-6);  // kDareMaxResidual
}

// Stabilizability and detectability do not depend on the units of the state. The triple
// integrator sampled at 1 us has Krylov rows of size dt^3, dt^2 and dt (singular values 1e-12
// apart), which a plain relative rank test reads as an uncontrollable mode at lambda = 1.
// The DARE is invariant under a change of state coordinates x' = D x: P' = D^-T P D^-1.
TEST(Dare, RankTestsDoNotDependOnTheUnitsOfTheState) {
  const double dt = 1e-6;
  Eigen::Matrix3d a;
  a << 1, dt, dt * dt / 2, 0, 1, dt, 0, 0, 1;
  const Eigen::Vector3d b(dt * dt * dt / 6, dt * dt / 2, dt);
  const Eigen::Matrix3d q = Eigen::Vector3d(200.0, 0.0, 5e-4 * 105 * 105).asDiagonal();
  Eigen::Matrix<double, 1, 1> r;
  r << 1e-8;
  EXPECT_TRUE((mcpc::is_stabilizable<3, 1>(a, b)));
  EXPECT_TRUE((mcpc::is_stabilizable<3, 3>(a.transpose(), q)));
  const auto res = solve3(a, b, q, r);
  ASSERT_EQ(res.status, DareStatus::kConverged) << res.message;
  // The same problem in units where every state is O(1): x' = diag(1, dt, dt^2) x.
  const Eigen::Matrix3d d = Eigen::Vector3d(1.0, dt, dt * dt).asDiagonal();
  const Eigen::Matrix3d a_s = d * a * d.inverse();
  const Eigen::Vector3d b_s = d * b;
  const Eigen::Matrix3d q_s = d.inverse().transpose() * q * d.inverse();
  const auto res_s = solve3(a_s, b_s, q_s, r);
  ASSERT_EQ(res_s.status, DareStatus::kConverged) << res_s.message;
  const Eigen::Matrix3d p_back = d.transpose() * res_s.p * d;
  // Both are backward stable solves of one problem whose P has condition ~1/(1 - rho) ~ 1e5:
  // agreement to 1e-8 relative leaves room for that conditioning times the rounding of each.
  EXPECT_LT((res.p - p_back).norm() / res.p.norm(), 1e-8);
  EXPECT_NEAR(res.spectral_radius, res_s.spectral_radius, 1e-12);
  // Genuinely unreachable or unobserved modes are still found at this scale.
  EXPECT_EQ(solve3(a, Eigen::Vector3d(1, 0, 0), q, r).status, DareStatus::kNotStabilizable);
  const Eigen::Matrix3d q_acc = Eigen::Vector3d(0, 0, 1).asDiagonal();
  EXPECT_EQ(solve3(a, b, q_acc, r).status, DareStatus::kNotDetectable);
}
