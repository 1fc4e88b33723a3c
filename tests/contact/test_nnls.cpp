// NNLS solver: agreement with scipy.optimize.nnls, KKT conditions on random problems, warm
// start, degenerate columns, invalid input, iteration limit and zero heap allocation.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "common/alloc_counter.hpp"
#include "mcpc/contact/nnls.hpp"
#include "mcpc/contact/wrench_distribution.hpp"
#include "nnls_kkt.hpp"
#include "paper_contact_sets.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using mcpc::contact::kNnlsKktTolerance;
using mcpc::contact::NnlsParams;
using mcpc::contact::NnlsResult;
using mcpc::contact::NnlsSolver;
using mcpc::contact::NnlsStatus;

struct Problem {
  std::string name;
  MatrixXd a;
  VectorXd b;
  double eps = 0.0;
  bool unique = false;
  VectorXd x_ref;
};

std::vector<Problem> load_fixtures() {
  std::ifstream in(std::string(MCPC_SOURCE_DIR) + "/tests/fixtures/contact/nnls_reference.txt");
  std::vector<Problem> out;
  if (!in) return out;
  std::string line;
  std::getline(in, line);  // comment
  int count = 0;
  in >> count;
  for (int p = 0; p < count; ++p) {
    Problem pr;
    int rows = 0, cols = 0, unique = 0;
    in >> pr.name >> rows >> cols >> pr.eps >> unique;
    pr.unique = unique != 0;
    pr.a.resize(rows, cols);
    for (int i = 0; i < rows; ++i)
      for (int j = 0; j < cols; ++j)
        in >> pr.a(i, j);
    pr.b.resize(rows);
    for (int i = 0; i < rows; ++i)
      in >> pr.b(i);
    pr.x_ref.resize(cols);
    for (int j = 0; j < cols; ++j)
      in >> pr.x_ref(j);
    if (!in) break;
    out.push_back(pr);
  }
  return out;
}

double objective(const MatrixXd& a, const VectorXd& b, double eps, const VectorXd& x) {
  return (a * x - b).squaredNorm() + eps * x.squaredNorm();
}

// KKT conditions of min ||Ax-b||^2 + eps|x|^2, x >= 0 with g = A^T(Ax-b) + eps x:
// x >= 0, g >= 0 where x = 0, g = 0 where x > 0 (complementarity x_j g_j = 0).
// Tolerance: g is a sum of products of size |a_j| |b|; rounding of the residual (a few ulp of
// |b| times the conditioning of the passive columns) stays far below 1e-9 |a_j| |b|.
void expect_kkt(const MatrixXd& a, const VectorXd& b, double eps, const VectorXd& x,
                const std::string& what) {
  const VectorXd g = a.transpose() * (a * x - b) + eps * x;
  const double scale = b.norm() * std::max(1.0, a.colwise().norm().maxCoeff());
  for (Eigen::Index j = 0; j < x.size(); ++j) {
    const double tol = 1e-9 * scale;
    ASSERT_GE(x(j), 0.0) << what << " j=" << j;
    ASSERT_GE(g(j), -tol) << what << " j=" << j << " (dual feasibility)";
    if (x(j) > 0.0) {
      ASSERT_LE(std::abs(g(j) * x(j)), tol * std::max(1.0, x(j))) << what << " j=" << j;
    }
  }
}

// Random problem of the kinds met in practice: Gaussian columns, contact-like cone generators
// (normal up, moments of ~0.1 m arms), duplicated, scaled and zero columns.
Problem random_problem(std::mt19937& rng, int kind) {
  std::uniform_int_distribution<int> cols_dist(1, 160);
  std::normal_distribution<double> nd(0.0, 1.0);
  Problem p;
  const int n = cols_dist(rng);
  p.a.resize(6, n);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < 6; ++i)
      p.a(i, j) = nd(rng);
    if (kind % 3 == 1) {  // cone-like: force mostly up, small moment arms
      p.a(2, j) = std::abs(p.a(2, j)) + 1.0;
      p.a.col(j).tail<3>() *= 0.1;
    }
  }
  if (kind % 4 == 3 && n > 3) {  // degenerate columns
    p.a.col(1) = 3.0 * p.a.col(0);
    p.a.col(2).setZero();
    p.a.col(n - 1) = p.a.col(0);
  }
  p.b.resize(6);
  for (int i = 0; i < 6; ++i)
    p.b(i) = 10.0 * nd(rng);
  if (kind % 5 == 0) {  // feasible right-hand side
    VectorXd x0 = VectorXd::Zero(n);
    for (int j = 0; j < n; ++j)
      x0(j) = std::max(0.0, nd(rng));
    p.b = p.a * x0;
  }
  return p;
}

TEST(Nnls, AgreesWithScipyFixtures) {
  const std::vector<Problem> problems = load_fixtures();
  ASSERT_EQ(problems.size(), 130u) << "fixture missing or truncated";
  NnlsSolver solver(NnlsParams{30, 64, 0});
  int unique_compared = 0;
  for (const Problem& p : problems) {
    const NnlsResult r = solver.solve(p.a, p.b, p.eps, false);
    ASSERT_EQ(r.status, NnlsStatus::kConverged) << p.name;
    const VectorXd x = solver.x();
    const double f = objective(p.a, p.b, p.eps, x);
    const double f_ref = objective(p.a, p.b, p.eps, p.x_ref);
    // The minimum value and the fitted vector A x are unique even when x is not.
    EXPECT_LE(std::abs(f - f_ref), 1e-8 * std::max(f_ref, 1e-12 * p.b.squaredNorm())) << p.name;
    EXPECT_LE(f, f_ref * (1.0 + 1e-12) + 1e-24) << p.name << " worse than scipy";
    EXPECT_LE((p.a * x - p.a * p.x_ref).norm(), 1e-8 * p.b.norm()) << p.name;
    EXPECT_NEAR(r.objective, f, 1e-10 * std::max(f, p.b.squaredNorm())) << p.name;
    if (p.unique) {
      ++unique_compared;
      EXPECT_LE((x - p.x_ref).norm(), 1e-8 * std::max(p.x_ref.norm(), 1e-300)) << p.name;
    }
    expect_kkt(p.a, p.b, p.eps, x, p.name);
  }
  EXPECT_GE(unique_compared, 80);  // most fixtures pin x itself, not only A x
}

TEST(Nnls, KktOnRandomProblemsUnregularized) {
  std::mt19937 rng(7);
  NnlsSolver solver(NnlsParams{6, 160, 0});
  for (int t = 0; t < 1500; ++t) {
    const Problem p = random_problem(rng, t);
    const NnlsResult r = solver.solve(p.a, p.b, 0.0, false);
    ASSERT_EQ(r.status, NnlsStatus::kConverged) << "problem " << t;
    expect_kkt(p.a, p.b, 0.0, solver.x(), "LH problem " + std::to_string(t));
  }
}

TEST(Nnls, KktOnRandomProblemsRegularized) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> le(-8.0, 0.0);
  NnlsSolver solver(NnlsParams{6, 160, 0});
  for (int t = 0; t < 1500; ++t) {
    const Problem p = random_problem(rng, t);
    const double eps = std::pow(10.0, le(rng));
    const NnlsResult r = solver.solve(p.a, p.b, eps, false);
    ASSERT_EQ(r.status, NnlsStatus::kConverged) << "problem " << t << " eps " << eps;
    expect_kkt(p.a, p.b, eps, solver.x(), "regularized problem " + std::to_string(t));
  }
}

// Wide range: up to 512 columns, |b| from 0.1 to 1e5, eps from 1e-14 to 1e2 (below 1e-10 |a|^2
// the regularization is treated as 0, which changes the KKT residual by eps x only).
TEST(Nnls, KktOnWideRangeOfScalesAndRegularization) {
  std::mt19937 rng(17);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  NnlsSolver solver(NnlsParams{6, 512, 0});
  for (int t = 0; t < 3000; ++t) {
    const int n = 1 + static_cast<int>(u(rng) * 511);
    MatrixXd a = MatrixXd::NullaryExpr(6, n, [&]() { return nd(rng); });
    if (t % 2) {
      a.row(2) = a.row(2).cwiseAbs().array() + 1.0;
      a.bottomRows(3) *= 0.1;
    }
    if (t % 7 == 0 && n > 4) {
      a.col(1) = a.col(0);
      a.col(2).setZero();
      a.col(3) = 1e-9 * a.col(0) + a.col(4);
    }
    const VectorXd b =
        std::pow(10.0, u(rng) * 6.0 - 1.0) * VectorXd::NullaryExpr(6, [&]() { return nd(rng); });
    const double eps = t % 3 == 0 ? 0.0 : std::pow(10.0, -14.0 + 16.0 * u(rng));
    ASSERT_EQ(solver.solve(a, b, eps, false).status, NnlsStatus::kConverged) << t;
    expect_kkt(a, b, eps, solver.x(), "wide problem " + std::to_string(t));
  }
}

TEST(Nnls, FeasibleRightHandSideIsReproduced) {
  std::mt19937 rng(3);
  std::normal_distribution<double> nd(0.0, 1.0);
  NnlsSolver solver(NnlsParams{6, 100, 0});
  for (int t = 0; t < 200; ++t) {
    MatrixXd a = MatrixXd::NullaryExpr(6, 40, [&]() { return nd(rng); });
    VectorXd x0 = VectorXd::NullaryExpr(40, [&]() { return std::max(0.0, nd(rng)); });
    const VectorXd b = a * x0;
    ASSERT_EQ(solver.solve(a, b, 0.0, false).status, NnlsStatus::kConverged);
    EXPECT_LE((a * solver.x() - b).norm(), 1e-11 * b.norm());
  }
}

TEST(Nnls, WarmAndColdStartAgree) {
  std::mt19937 rng(5);
  std::normal_distribution<double> nd(0.0, 1.0);
  for (const double eps : {0.0, 1e-6, 1e-2}) {
    NnlsSolver warm(NnlsParams{6, 96, 0});
    NnlsSolver cold(NnlsParams{6, 96, 0});
    MatrixXd a = MatrixXd::NullaryExpr(6, 96, [&]() { return nd(rng); });
    a.row(2) = a.row(2).cwiseAbs().array() + 1.0;  // a cone that cannot pull down
    VectorXd b(6);
    b << 5.0, -3.0, 40.0, 1.0, -2.0, 0.5;
    int warm_iters = 0, cold_iters = 0;
    for (int cycle = 0; cycle < 300; ++cycle) {
      // Slowly varying wrench and generators, as in consecutive control cycles; some cycles
      // leave the cone (b_z < 0) so the active set really changes.
      b(2) = 40.0 * std::cos(0.05 * cycle);
      b(0) = 5.0 + 3.0 * std::sin(0.03 * cycle);
      a.col(cycle % 96) += 0.01 * VectorXd::NullaryExpr(6, [&]() { return nd(rng); });
      const NnlsResult rw = warm.solve(a, b, eps, true);
      const NnlsResult rc = cold.solve(a, b, eps, false);
      ASSERT_EQ(rw.status, NnlsStatus::kConverged);
      ASSERT_EQ(rc.status, NnlsStatus::kConverged);
      if (cycle > 0) {
        EXPECT_TRUE(rw.warm_started);
      }
      EXPECT_FALSE(rc.warm_started);
      warm_iters += rw.iterations;
      cold_iters += rc.iterations;
      const double fw = objective(a, b, eps, warm.x());
      const double fc = objective(a, b, eps, cold.x());
      EXPECT_LE(std::abs(fw - fc), 1e-9 * std::max(fc, 1e-12 * b.squaredNorm())) << cycle;
      EXPECT_LE((a * warm.x() - a * cold.x()).norm(), 1e-8 * b.norm()) << cycle;
      if (eps > 0.0) {  // strictly convex: x itself is unique
        EXPECT_LE((warm.x() - cold.x()).norm(), 1e-8 * std::max(cold.x().norm(), 1e-12))
            << "eps " << eps << " cycle " << cycle;
      }
    }
    EXPECT_LT(warm_iters, cold_iters) << "warm start should save iterations (eps " << eps << ")";
  }
}

TEST(Nnls, DegenerateColumns) {
  NnlsSolver solver(NnlsParams{6, 20, 0});
  // mu = 0: all ridges of a vertex identical; plus a zero column.
  MatrixXd a = MatrixXd::Zero(6, 9);
  for (int j = 0; j < 4; ++j)
    a.col(j) << 0, 0, 1, 0.1, 0.05, 0;
  for (int j = 4; j < 8; ++j)
    a.col(j) << 0, 0, 1, -0.1, -0.05, 0;
  VectorXd b(6);
  b << 0, 0, 100, 10.0, 5.0, 0;  // 100 N, all on the first vertex
  for (const double eps : {0.0, 1e-6}) {
    const NnlsResult r = solver.solve(a, b, eps, false);
    EXPECT_EQ(r.status, NnlsStatus::kConverged);
    expect_kkt(a, b, eps, solver.x(), "mu=0 eps=" + std::to_string(eps));
    // Exact for eps = 0. For eps > 0 the Tikhonov bias is ~ eps / sigma_min^2 relative, where
    // sigma_min^2 = 4 * 0.025 is the smallest eigenvalue of the Gram matrix of the 4 + 4 columns.
    EXPECT_NEAR(solver.x().head(4).sum(), 100.0, eps == 0.0 ? 1e-10 : 2.0 * 100.0 * eps / 0.1);
    EXPECT_EQ(solver.x()(8), 0.0);  // the zero column carries nothing
  }
  // All-zero matrix: x = 0, objective |b|^2.
  const MatrixXd z = MatrixXd::Zero(6, 5);
  for (const double eps : {0.0, 1e-3}) {
    const NnlsResult r = solver.solve(z, b, eps, false);
    EXPECT_EQ(r.status, NnlsStatus::kConverged);
    EXPECT_EQ(solver.x().norm(), 0.0);
    EXPECT_DOUBLE_EQ(r.objective, b.squaredNorm());
  }
}

TEST(Nnls, InvalidInputGivesStatus) {
  NnlsSolver solver(NnlsParams{6, 10, 0});
  MatrixXd a = MatrixXd::Ones(6, 4);
  VectorXd b = VectorXd::Ones(6);
  b(3) = std::nan("");
  EXPECT_EQ(solver.solve(a, b, 0.0).status, NnlsStatus::kInvalidInput);
  EXPECT_EQ(solver.x().norm(), 0.0);
  b(3) = 1.0;
  a(2, 2) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(solver.solve(a, b, 1e-3).status, NnlsStatus::kInvalidInput);
  a(2, 2) = 1.0;
  EXPECT_EQ(solver.solve(a, b, -1.0).status, NnlsStatus::kInvalidInput);
  EXPECT_EQ(solver.solve(MatrixXd::Ones(6, 11), b, 0.0).status, NnlsStatus::kInvalidInput);
  EXPECT_EQ(solver.solve(MatrixXd::Ones(7, 4), VectorXd::Ones(7), 0.0).status,
            NnlsStatus::kInvalidInput);
  EXPECT_EQ(solver.solve(a, VectorXd::Ones(5), 0.0).status, NnlsStatus::kInvalidInput);
  EXPECT_EQ(solver.solve(a, b, 0.0).status, NnlsStatus::kConverged);  // usable afterwards
  EXPECT_THROW(NnlsSolver(NnlsParams{0, 10, 0}), std::invalid_argument);
  EXPECT_THROW(NnlsSolver(NnlsParams{6, 0, 0}), std::invalid_argument);
  EXPECT_THROW(NnlsSolver(NnlsParams{6, 10, -1}), std::invalid_argument);
}

// The cap applies to each stage of a solve (the fast path, then the stable fallback if the fast
// path could not certify its point). A capped solve returns a feasible point better than x = 0,
// with the objective of that point.
TEST(Nnls, IterationLimitReturnsBestFeasiblePoint) {
  std::mt19937 rng(9);
  std::normal_distribution<double> nd(0.0, 1.0);
  const MatrixXd dense = MatrixXd::NullaryExpr(6, 60, [&]() { return nd(rng); });
  // Rank 2 plus 1e-9 noise with eps = 1e-13: the eps = 0 probe cannot be kept (eps x is not
  // negligible) and the fallback starts cold, needing one step per entering column.
  const MatrixXd low_rank = MatrixXd::NullaryExpr(6, 2, [&]() { return nd(rng); }) *
                                MatrixXd::NullaryExpr(2, 60, [&]() { return nd(rng); }) +
                            1e-9 * MatrixXd::NullaryExpr(6, 60, [&]() { return nd(rng); });
  VectorXd b(6);
  b << 3, -1, 2, 5, -4, 1;
  for (const auto& [a, eps] : {std::pair<MatrixXd, double>{dense, 0.0}, {low_rank, 1e-13}}) {
    NnlsSolver full(NnlsParams{6, 60, 0});
    const NnlsResult rf = full.solve(a, b, eps, false);
    ASSERT_EQ(rf.status, NnlsStatus::kConverged);
    ASSERT_GE(rf.iterations, 4) << "problem too easy to test the cap";
    NnlsSolver capped(NnlsParams{6, 60, 1});
    const NnlsResult r = capped.solve(a, b, eps, false);
    EXPECT_EQ(r.status, NnlsStatus::kIterationLimit) << "eps " << eps;
    EXPECT_GE(capped.x().minCoeff(), 0.0);
    EXPECT_LT(objective(a, b, eps, capped.x()), b.squaredNorm());  // better than x = 0
    EXPECT_NEAR(r.objective, objective(a, b, eps, capped.x()), 1e-12 * b.squaredNorm());
  }
  // The Newton method capped at one step: the fallback (also capped) either finishes from its
  // point, which is then certified, or the cap is reported.
  NnlsSolver capped(NnlsParams{6, 60, 1});
  const NnlsResult r = capped.solve(dense, b, 1e-4, false);
  EXPECT_TRUE(r.fallback);
  if (r.status == NnlsStatus::kConverged) {
    EXPECT_LE(mcpc::test::evaluate_kkt(dense, b, 1e-4, capped.x()).kkt, kNnlsKktTolerance);
  } else {
    EXPECT_EQ(r.status, NnlsStatus::kIterationLimit);
  }
}

// Issue 15 item 9, through the public API: scale failures that returned kConverged with a wrong
// x or a non-finite objective.
TEST(Nnls, TheLineSearchTakesTheMinimizerWhereTheNewtonPointOvershoots) {
  // Regularized problems (eps = 1e-6) whose solution uses 1-4 columns, fewer than the 6 rows:
  // M_P = eps I + A_P A_P^T has eigenvalues eps off the span of A_P, the Newton point overshoots
  // along them into columns that turn positive, and Armijo halving alone had to shorten such a
  // step many times (scaffold_wall's slowest distribution solve: t down to 2^-19, 34
  // iterations). Where the full step is refused the search takes the exact minimizer of phi along
  // the direction (a convex piecewise quadratic). Cold starts of 3000 such problems (16-80
  // columns sharing a positive normal row, like friction cones): all certified; with halving
  // alone the slowest took 39 iterations and 125 took 15 or more, with the exact step 21 and 5.
  std::mt19937 rng(11);
  std::normal_distribution<double> g;
  int worst = 0, slow = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const int n = 16 + (trial % 5) * 16;
    MatrixXd a(6, n);
    for (int i = 0; i < 6; ++i) {
      for (int j = 0; j < n; ++j)
        a(i, j) = g(rng);
    }
    for (int j = 0; j < n; ++j)
      a(2, j) = std::abs(a(2, j)) + 1.0;
    const int k = 1 + trial % 4;
    VectorXd b = VectorXd::Zero(6);
    for (int q = 0; q < k; ++q)
      b += (0.5 + std::abs(g(rng))) * a.col((trial * 7 + q * 3) % n);
    NnlsParams p;
    p.max_cols = n;
    NnlsSolver solver(p);
    const NnlsResult r = solver.solve(a, b, 1e-6, false);
    ASSERT_EQ(r.status, mcpc::contact::NnlsStatus::kConverged) << trial;
    worst = std::max(worst, r.iterations);
    slow += r.iterations >= 15 ? 1 : 0;
  }
  EXPECT_LE(worst, 25);
  EXPECT_LE(slow, 20);
}

TEST(Nnls, ScaleExtremesAreSolvedOrReported) {
  NnlsSolver solver(NnlsParams{6, 30, 0});
  const VectorXd ones = VectorXd::Ones(6);
  for (const double a : {1.5e154, 1e-170}) {  // eps = 0: x = 1 / a, objective 0
    const NnlsResult r = solver.solve(a * MatrixXd::Identity(6, 6), ones, 0.0, false);
    ASSERT_EQ(r.status, NnlsStatus::kConverged) << a;
    for (int j = 0; j < 6; ++j)
      EXPECT_NEAR(solver.x()(j) * a, 1.0, 4e-16) << a;  // a few ulp of the exact 1 / a
    EXPECT_EQ(r.objective, 0.0);
  }
  for (const double a : {1.0, 1.5e154}) {
    for (const double eps : {1e155, 1e200}) {  // x_j = a / (a^2 + eps), finite objective
      const NnlsResult r = solver.solve(a * MatrixXd::Identity(6, 6), ones, eps, false);
      ASSERT_EQ(r.status, NnlsStatus::kConverged) << a << " " << eps;
      const long double al = a, el = eps;
      const long double x = al / (al * al + el);
      for (int j = 0; j < 6; ++j)
        EXPECT_NEAR(solver.x()(j) / x, 1.0L, 1e-14L) << a << " " << eps;
      const long double f = 6.0L * el / (al * al + el);  // |b - a x|^2 + eps |x|^2
      EXPECT_TRUE(std::isfinite(r.objective));
      EXPECT_NEAR(r.objective / f, 1.0L, 1e-14L) << a << " " << eps;
    }
  }
  // Rows scaled 1e-5 .. 1e5, eps = 1e-4 (the case that gave 9.6e5 against scipy's 1.15): never
  // worse than x = 0, and the KKT conditions hold.
  std::mt19937 rng(15);
  std::normal_distribution<double> nd(0.0, 1.0);
  for (int t = 0; t < 20; ++t) {
    MatrixXd a = MatrixXd::NullaryExpr(6, 30, [&]() { return nd(rng); });
    for (int i = 0; i < 6; ++i)
      a.row(i) *= std::pow(10.0, -5.0 + 2.0 * i);
    const VectorXd b = VectorXd::NullaryExpr(6, [&]() { return nd(rng); });
    const NnlsResult r = solver.solve(a, b, 1e-4, false);
    ASSERT_EQ(r.status, NnlsStatus::kConverged) << t;
    const mcpc::test::KktReport k = mcpc::test::evaluate_kkt(a, b, 1e-4, solver.x());
    EXPECT_LE(k.kkt, kNnlsKktTolerance) << t;
    EXPECT_LE(k.objective, b.squaredNorm()) << t;
  }
}

// A minimizer beyond the double range is reported, not returned as inf.
TEST(Nnls, UnrepresentableSolutionIsReported) {
  NnlsSolver solver(NnlsParams{6, 6, 0});
  const NnlsResult r =
      solver.solve(0x1p-1000 * MatrixXd::Identity(6, 6), 0x1p1000 * VectorXd::Ones(6), 0.0);
  EXPECT_EQ(r.status, NnlsStatus::kOutOfRange);  // x would be 2^2000
  EXPECT_EQ(solver.x().norm(), 0.0);
  EXPECT_EQ(r.objective, std::numeric_limits<double>::infinity());  // |b|^2 = 6 2^2000
}

// Fuzz finding (tests/fuzz/corpus/nnls/regression_objective_beyond_double): a 5 x 7 problem
// with entries from 1e-314 to 1e300 was reported kConverged (kkt_error 8e-17 in the internally
// scaled units) while f(x) = 5e599 is beyond the double range and, in the caller's units, the
// KKT error of x is 0.22: column 1 (entries ~3e3, next to 1e300 columns) underflowed when squared
// in the scaled copy, so its gradient could not be seen. The status says the objective is not
// representable, and kkt_error is the caller-unit one.
TEST(Nnls, ObjectiveBeyondTheDoubleRangeIsNeverConverged) {
  MatrixXd a(5, 7);
  const double big = 0x1.7e43c8800759cp+996;    // 1e300
  const double tiny = 0x0.000009b997801p-1022;  // 1.3e-314 (subnormal)
  a << 0x1.492bef39cc23cp+9, -0x1.80e79feb87703p+11, 0.0, big, 0x1.323ee7c59d91bp-775, big, big,
      0x1.e1c08971bd796p+10, -0x1.80eaa1c3ccd01p+11, -0x1.301d903fc456cp+10, big,
      0x1.629d8b14c54c8p+8, big, big,  //
      0x1.b99b7d0193f9bp+467, -0x1.92f43277e95a2p+10, -0x1.a2f704f146ca8p+9, 0x1.560162d28bffcp+202,
      0.0, big, big,  //
      -0x1.2c0a1019bb638p+9, -0x1.80eaa1c3ccd01p+11, -0x1.2c0a1019bb638p+9, -0x1.2bfe08b8a5e4p+9,
      0x1.80eaa1c3ccd01p+11, big, big,  //
      tiny, 0x1.629d8b14c54c8p+8, tiny, -0x1.bcd019a997801p+711, big, big, big;
  VectorXd b(5);
  b << big, 0x1.fc57205c8c038p+217, 0x1.e1c08971bd796p+10, -0x1.76f0f3f5d2b99p-393,
      0x1.3261f44c119dcp+9;
  const double eps = 0x1.d0e09218cb407p-10;  // 1.8e-3
  NnlsSolver solver(NnlsParams{24, 64, 0});  // the fuzz target's capacity
  for (const bool warm : {false, true}) {
    const NnlsResult r = solver.solve(a, b, eps, warm);
    const VectorXd x = solver.x();
    const mcpc::test::KktReport k = mcpc::test::evaluate_kkt(a, b, eps, x);
    ASSERT_GT(k.objective, std::numeric_limits<double>::max());  // the premise: 5e599
    EXPECT_EQ(r.status, NnlsStatus::kOutOfRange) << mcpc::contact::to_string(r.status);
    EXPECT_EQ(r.objective, std::numeric_limits<double>::infinity());
    for (int j = 0; j < 7; ++j)
      EXPECT_TRUE(x(j) >= 0.0 && std::isfinite(x(j))) << j;
    // The reported KKT error is the caller-unit one (0.22), to the check's relative rounding
    // (rows + cols + 2) u on G and on s.
    EXPECT_NEAR(r.kkt_error, static_cast<double>(k.kkt), 2.0 * (5 + 7 + 2) * 0x1p-53 * k.kkt);
  }
}

// The second fuzz finding of the same problem family (corpus regression_objective_in_rounding):
// b ~ 1e301, nearly in the cone of two 1e300 columns. x meets the KKT conditions (3e-17); f(x)
// in long double is 2e570, beyond DBL_MAX, yet the solver reports 0 with kConverged. That is
// f(x) to the rounding of any double evaluation: the residual of b - A x carries an error of
// ~gamma s = 7e286, so f is known only to ~1.8e574, and 2e570 relative to s^2 = 2e603 is 1e-33.
// What must hold: a finite objective within objective_tolerance() of f(x), and kConverged with
// it; an objective that surely exceeds DBL_MAX (the case above) is inf and kOutOfRange.
TEST(Nnls, ObjectiveWithinRoundingOfTheDoubleRangeIsReportedAsEvaluated) {
  MatrixXd a(5, 7);
  const double big = 0x1.7e43c8800759cp+996;    // 1e300
  const double tiny = 0x0.000009b997801p-1022;  // 1.3e-314 (subnormal)
  a << 0x1.2515cbf94dafcp+9, -0x1.80e79feb87703p+11, 0.0, big, 0x1.323ee7c59d91bp-775, big, big,
      0x1.e1c08971bd796p+10, -0x1.80eaa1c3ccd01p+11, -0x1.301d903fc456cp+10, big,
      0x1.629d8b14c54c8p+8, big, 0x1.dd99972cf3fe6p-616,  //
      0x1.b99b7d0193f9bp+467, -0x1.92f43277e95a2p+10, -0x1.a2f704f146ca8p+9, 0x1.560162d28bffcp+202,
      0.0, big, big,  //
      -0x1.2c0a1019bb638p+9, -0x1.80eaa1c3ccd01p+11, -0x1.2c0a1019bb638p+9, -0x1.2bfe08b8a5e4p+9,
      0x1.80eaa1c3ccd01p+11, big, big,  //
      tiny, 0x1.629d8b14c54c8p+8, tiny, -0x1.bcd019a997801p+711, big, big, big;
  VectorXd b(5);
  b << 0x1.e9c8038a28b52p+999, 0x1.2090acf87c24fp+999, 0x1.e9c8038a28b52p+999,
      0x1.e9c8038a28b52p+999, 0x1.e9c8038a28b52p+999;
  const double eps = 0x1.2f6ee5536ca9fp+3;  // 9.5
  NnlsSolver solver(NnlsParams{24, 64, 0});
  const NnlsResult r = solver.solve(a, b, eps, false);
  const mcpc::test::KktReport k = mcpc::test::evaluate_kkt(a, b, eps, solver.x());
  EXPECT_LE(k.kkt, kNnlsKktTolerance);
  ASSERT_GT(k.objective, std::numeric_limits<double>::max());  // the premise: 2e570
  const long double tol = mcpc::test::objective_tolerance(k, 5, 7);
  EXPECT_GT(k.objective + tol, std::numeric_limits<double>::max());
  EXPECT_LT(k.objective - tol, std::numeric_limits<double>::max());  // cannot tell: within it
  EXPECT_TRUE(mcpc::test::objective_matches(r.objective, k, 5, 7)) << r.objective;
  EXPECT_EQ(r.status,
            std::isfinite(r.objective) ? NnlsStatus::kConverged : NnlsStatus::kOutOfRange);
}

// Fuzz finding (corpus regression_cancelling_columns): a 3 x 25 problem whose minimizer cancels
// a column of 6.6e130 against one of 6.6e140 to use the first one's entries of 1e7 was
// kConverged with f(x) = 1e224 against |b|^2 = 2.4e15: the entries of x cancel only to their
// rounding, u s = 1e-16 x 2.5e128 in the residual, and the computed residual was that noise. The
// test f(x) <= (1 + tol) |b|^2 now adds the rounding bound of the residual. The family below
// builds such columns (c_0 = [+-H; g], c_1 = [-+H 10^k; 0], H up to 1e130): kConverged must hold
// the conditions for the true f, in long double.
TEST(Nnls, HugeCancellingEntriesAreNeverAWrongConverged) {
  std::mt19937 rng(25);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  NnlsSolver solver(NnlsParams{6, 32, 0});
  int converged = 0, total = 0;
  for (int t = 0; t < 400; ++t) {
    const int m = 3 + t % 4;
    const int n = 4 + static_cast<int>(u(rng) * 20);
    MatrixXd a = MatrixXd::NullaryExpr(m, n, [&]() { return 1e7 * nd(rng); });
    const double h = std::pow(10.0, 20.0 + 110.0 * u(rng));
    const double sign = t % 2 ? 1.0 : -1.0;
    a(0, 0) = sign * h;
    a.col(1).setZero();
    a(0, 1) = -sign * h * std::pow(10.0, 1.0 + 9.0 * u(rng));
    const VectorXd b = VectorXd::NullaryExpr(m, [&]() { return 3e7 * nd(rng); });
    const double eps = t % 3 == 0 ? 0.0 : std::pow(10.0, -2.0 + 14.0 * u(rng));
    const NnlsResult r = solver.solve(a, b, eps, t % 5 != 0);
    ++total;
    ASSERT_NE(r.status, NnlsStatus::kInvalidInput) << t;
    if (r.status != NnlsStatus::kConverged) continue;
    ++converged;
    const mcpc::test::KktReport k = mcpc::test::evaluate_kkt(a, b, eps, solver.x());
    ASSERT_LE(k.kkt, kNnlsKktTolerance) << t;
    ASSERT_LE(k.objective, b.squaredNorm() * (1.0L + 2.0L * kNnlsKktTolerance)) << t;
  }
  std::printf("[ cancelling ] %d / %d converged\n", converged, total);
  EXPECT_GT(converged, 0);
}

// The same blind spot with a finite objective: columns below 2^-200 of the largest (squared
// norms that underflow in the working units) were reported kConverged with x far from the
// minimizer. Cases (6 rows, a = column, e_i = unit vector), each with the exact KKT error of the
// returned point when it is not the minimizer:
//   a_0 = e_0, a_1 = 1e-170 e_1, b = e_0 + e_1, eps 0: x* = (1, 1e170), f* = 0; x = (1, 0) has
//   r = e_1, G_1 = -1e-170, n_1 = 1e-170, s = sqrt(2) + 1: KKT error 1 / (1 + sqrt 2).
//   a_0 = 1e200 e_0, a_1 = 1e20 e_1, b = 1e100 (e_0 + e_1), eps 0 or 1e40 (|a_1|^2 = 1e40: then
//   x*_1 = 1e120 / 2e40): the scaled copy loses column 1 the same way.
// Whatever the solver returns, kConverged must mean the KKT conditions hold in the caller's
// units, and the reported kkt_error must not understate the caller-unit one.
TEST(Nnls, ColumnsBeyondTheWorkingRangeAreNeverAWrongConverged) {
  struct Case {
    double a0, a1, b0, b1, eps;
  };
  const Case cases[] = {{1.0, 1e-170, 1.0, 1.0, 0.0},       {1.0, 1e-170, 1.0, 1.0, 1e-3},
                        {1e200, 1e20, 1e100, 1e100, 0.0},   {1e200, 1e20, 1e100, 1e100, 1e40},
                        {1e200, 1e20, 1e200, 1e20, 0.0},  // column 1 is negligible here
                        {1e160, 1e-100, 1e160, 1.0, 1e-200}};
  NnlsSolver solver(NnlsParams{6, 6, 0});
  int converged = 0;
  for (const Case& c : cases) {
    MatrixXd a = MatrixXd::Zero(6, 2);
    a(0, 0) = c.a0;
    a(1, 1) = c.a1;
    VectorXd b = VectorXd::Zero(6);
    b(0) = c.b0;
    b(1) = c.b1;
    const NnlsResult r = solver.solve(a, b, c.eps, false);
    const mcpc::test::KktReport k = mcpc::test::evaluate_kkt(a, b, c.eps, solver.x());
    SCOPED_TRACE(testing::Message() << c.a0 << " " << c.a1 << " " << c.b0 << " " << c.b1 << " "
                                    << c.eps << ": " << mcpc::contact::to_string(r.status));
    ASSERT_NE(r.status, NnlsStatus::kInvalidInput);
    // kkt_error is measured or an upper bound (the Newton certificate): never below the truth
    // by more than the check's relative rounding.
    EXPECT_GE(r.kkt_error, static_cast<double>(k.kkt) * (1.0 - 2.0 * (6 + 2 + 2) * 0x1p-53));
    if (r.status == NnlsStatus::kConverged) {
      ++converged;
      EXPECT_LE(k.kkt, kNnlsKktTolerance);
      EXPECT_LE(k.objective, b.squaredNorm() * (1.0 + 2.0 * kNnlsKktTolerance));
    } else {
      EXPECT_GT(k.kkt, kNnlsKktTolerance);  // a non-converged status only when it is not met
    }
  }
  EXPECT_GE(converged, 3);  // eps = 1e-3 lifts column 1; column 1 negligible; eps 1e-200 likewise
  // The first case, exactly: not the minimizer, and the status says so.
  MatrixXd a = MatrixXd::Zero(6, 2);
  a(0, 0) = 1.0;
  a(1, 1) = 1e-170;
  VectorXd b = VectorXd::Zero(6);
  b(0) = b(1) = 1.0;
  const NnlsResult r = solver.solve(a, b, 0.0, false);
  EXPECT_EQ(r.status, NnlsStatus::kInaccurate);
  EXPECT_NEAR(r.kkt_error, 1.0 / (1.0 + std::sqrt(2.0)), 1e-15);
}

// Random problems whose column norms span up to 2^1400 (beyond any single scaling), with and
// without eps: kConverged always means the KKT conditions in the caller's units and a finite
// objective; kOutOfRange only when f(x) is beyond DBL_MAX or x was not representable.
TEST(Nnls, ConvergedMeansCallerUnitKktWhateverTheColumnScales) {
  std::mt19937 rng(11);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::uniform_int_distribution<int> exponent(-700, 700);
  std::uniform_int_distribution<int> cols(1, 12);
  NnlsSolver solver(NnlsParams{6, 12, 0});
  int converged = 0, total = 0;
  for (int t = 0; t < 600; ++t) {
    const int n = cols(rng);
    MatrixXd a = MatrixXd::NullaryExpr(6, n, [&]() { return nd(rng); });
    for (int j = 0; j < n; ++j)
      a.col(j) *= std::ldexp(1.0, t % 3 == 0 ? exponent(rng) / 4 : exponent(rng));
    VectorXd b = VectorXd::NullaryExpr(6, [&]() { return nd(rng); });
    if (t % 4 == 1) b = a * VectorXd::NullaryExpr(n, [&]() { return std::abs(nd(rng)); });
    if (!b.allFinite()) continue;
    const double eps = t % 2 == 0 ? 0.0 : std::ldexp(1.0, exponent(rng));
    const NnlsResult r = solver.solve(a, b, eps, t % 5 != 0);
    ++total;
    ASSERT_NE(r.status, NnlsStatus::kInvalidInput) << t;
    const mcpc::test::KktReport k = mcpc::test::evaluate_kkt(a, b, eps, solver.x());
    if (r.status == NnlsStatus::kConverged) {
      ++converged;
      ASSERT_LE(k.kkt, kNnlsKktTolerance) << t;
      ASSERT_TRUE(std::isfinite(r.objective)) << t;
    }
    if (r.status == NnlsStatus::kOutOfRange) {
      EXPECT_TRUE(r.objective == std::numeric_limits<double>::infinity() ||
                  solver.x().norm() == 0.0)
          << t;
    }
  }
  std::printf("[ column scales ] %d / %d converged\n", converged, total);
  EXPECT_GT(converged, 0);
}

TEST(Nnls, CapacityLimitsNameTheField) {
  for (const auto& [params, field] :
       {std::pair<NnlsParams, const char*>{NnlsParams{257, 10, 0}, "NnlsParams.max_rows"},
        {NnlsParams{6, 8193, 0}, "NnlsParams.max_cols"}}) {
    try {
      NnlsSolver s(params);
      ADD_FAILURE() << field << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
  EXPECT_NO_THROW(NnlsSolver(NnlsParams{256, 8192, 0}));
}

// The regularized fast path (dual Newton method on the 6x6 Gram matrix) must certify the paper's
// contact problems by itself: the stable fallback is correct too, but costs several times more,
// so a fast path that silently hands every solve to it (a wrong Gram entry, a support mask
// ignored) is a real-time defect that the results alone would not show. The problems are those
// ContactWrenchSolver builds for (A), (B), (C) over 300 cycles of a varying wrench that leaves
// the cones now and then, solved warm and cold at the library's eps = 1e-6; each x is checked in
// long double.
TEST(Nnls, FastPathCertifiesThePaperContactProblemsWithoutTheFallback) {
  using namespace mcpc::contact;
  for (const char which : {'A', 'B', 'C'}) {
    scenes::PaperScene s = which == 'A'   ? scenes::scene_a()
                           : which == 'B' ? scenes::scene_b()
                                          : scenes::scene_c();
    ContactWrenchSolver builder;
    NnlsSolver warm(NnlsParams{6, 512, 0});
    NnlsSolver cold(NnlsParams{6, 512, 0});
    const double eps = ContactWrenchSolverParams{}.regularization;
    int warm_iterations = 0;
    for (int k = 0; k < 300; ++k) {
      const double t = 0.01 * k;
      const mcpc::Vector3d accel(3.0 * std::sin(2.0 * t), 2.0 * std::cos(3.0 * t),
                                 12.0 * std::sin(1.3 * t));  // below -g now and then: no cone
      const mcpc::Vector3d moment(40.0 * std::sin(1.1 * t), 60.0 * std::cos(0.7 * t),
                                  10.0 * std::sin(0.5 * t));
      const mcpc::Vector3d point =
          s.com + mcpc::Vector3d(0.02 * std::sin(t), 0.02 * std::cos(t), 0.0);
      builder.solve(s.contacts, scenes::support_wrench(accel, moment), point);
      const MatrixXd a = builder.last_matrix();
      const VectorXd b = builder.last_rhs();
      ASSERT_EQ(a.rows(), 6);
      for (NnlsSolver* solver : {&warm, &cold}) {
        const NnlsResult r = solver->solve(a, b, eps, solver == &warm);
        ASSERT_EQ(r.status, NnlsStatus::kConverged) << which << " cycle " << k;
        EXPECT_FALSE(r.fallback) << which << " cycle " << k
                                 << (solver == &warm ? " warm" : " cold");
        const mcpc::test::KktReport rep = mcpc::test::evaluate_kkt(a, b, eps, solver->x());
        EXPECT_LE(rep.kkt, static_cast<long double>(kNnlsKktTolerance)) << which << " cycle " << k;
        if (solver == &warm) warm_iterations += r.iterations;
      }
      EXPECT_LE((warm.x() - cold.x()).norm(), 1e-8 * std::max(cold.x().norm(), 1e-12))
          << which << " cycle " << k;
    }
    // Consecutive cycles change little: most warm solves are one Newton step.
    EXPECT_LT(warm_iterations, 2 * 300) << which;
  }
}

// The closed form of a dominant regularization (eps > 2^60 max |a_j|^2: x = max(0, A^T b) / eps)
// with entries of x below the double range: x_j = 2.6e-467 rounds to 0, and the violation of a
// zero x_j is |a_j| / sqrt(eps), up to 2^-30, not the closed form's bound (fuzz_nnls found it
// reported as kConverged with a KKT error of 4e-16 where the true one was 6.6e-10). What is
// returned must be certified in the caller's units (long double check here), and x feasible.
TEST(Nnls, DominantRegularizationWithAnUnderflowingXIsCertifiedAsReturned) {
  MatrixXd a(1, 7);
  a << 658.34323809116131, 1924.6590090251989, -3.7612324199215012e-175, 1939.0372140680861,
      6.5736159631651929e+140, -600.07861634874189, 2724.5758804308039;
  VectorXd b(1);
  b << 3.9657820549183663e-308;
  const double eps = 1e300;
  NnlsSolver solver(NnlsParams{1, 7, 0});
  const NnlsResult r = solver.solve(a, b, eps, false);
  const mcpc::test::KktReport k = mcpc::test::evaluate_kkt(a, b, eps, solver.x());
  EXPECT_GE(solver.x().minCoeff(), 0.0);
  EXPECT_TRUE(solver.x().allFinite());
  // The returned x (0, the minimizer rounded) cannot be certified: kInaccurate.
  EXPECT_GT(k.kkt, static_cast<long double>(kNnlsKktTolerance));
  EXPECT_EQ(r.status, NnlsStatus::kInaccurate) << to_string(r.status);
}

TEST(Nnls, SolveAllocatesNothing) {
  std::mt19937 rng(13);
  std::normal_distribution<double> nd(0.0, 1.0);
  MatrixXd big = MatrixXd::NullaryExpr(6, 128, [&]() { return nd(rng); });
  const VectorXd b = VectorXd::NullaryExpr(6, [&]() { return 10.0 * nd(rng); });
  NnlsSolver solver(NnlsParams{6, 128, 0});
  for (const double eps : {0.0, 1e-6}) {
    mcpc::test::AllocationScope scope;
    solver.solve(big, b, eps, false);
    solver.solve(big, b, eps, true);
    solver.solve(big.leftCols(40), b, eps, true);  // block: binds without a copy
    EXPECT_EQ(scope.count(), 0u) << "eps " << eps;
  }
  // By rows (A^T, and a block of it), on the row path (eps > 0) and through the column copy.
  const MatrixXd big_t = big.transpose();
  for (const double eps : {0.0, 1e-6}) {
    mcpc::test::AllocationScope scope;
    solver.solve_transposed(big_t, b, eps, false);
    solver.solve_transposed(big_t, b, eps, true);
    solver.solve_transposed(big_t.topRows(40), b, eps, true);
    EXPECT_EQ(scope.count(), 0u) << "transposed, eps " << eps;
  }
}

}  // namespace
