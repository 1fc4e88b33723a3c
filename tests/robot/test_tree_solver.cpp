// TreeLowRankSolver: (A + U U^T) x = b with A tree-sparse, against a dense Eigen LLT of the same
// matrix (with the fixed variables eliminated), on the humanoid's tree and on random forests,
// well and badly conditioned (the IK's damping 1e-9 under CoM-like dense columns); failures on
// non-positive-definite and NaN input.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "humanoid.hpp"
#include "mcpc/robot/tree_solver.hpp"
#include "mcpc/robot/whole_body_ik.hpp"

namespace mcpc::robot {
namespace {

// The IK's tree (velocity_parents(), whole_body_ik.hpp).
std::vector<int> humanoid_parents() { return velocity_parents(test::humanoid()); }

std::vector<int> random_forest(int n, std::mt19937& rng) {
  std::vector<int> p(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    std::uniform_int_distribution<int> u(-1, i - 1);
    p[static_cast<std::size_t>(i)] = i == 0 ? -1 : u(rng);
  }
  return p;
}

struct Problem {
  Eigen::VectorXd a;  // compact lower triangle of A
  Eigen::MatrixXd dense_a, u;
};

// A = lambda 1 + sum of J^T J over random "tasks" whose support is the chain from a root to a
// random variable (like the IK's limb tasks), U: m random columns of size `u_scale`.
Problem random_problem(const TreeLowRankSolver& s, const std::vector<int>& parent, int m,
                       double lambda, double u_scale, std::mt19937& rng) {
  const int n = s.size();
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_int_distribution<int> node(0, n - 1);
  Problem p;
  p.dense_a = lambda * Eigen::MatrixXd::Identity(n, n);
  for (int task = 0; task < 5; ++task) {
    std::vector<int> support;
    for (int i = node(rng); i >= 0; i = parent[static_cast<std::size_t>(i)])
      support.push_back(i);
    Eigen::MatrixXd j = Eigen::MatrixXd::Zero(6, n);
    for (int i : support) {
      for (int r = 0; r < 6; ++r)
        j(r, i) = 10.0 * g(rng);
    }
    p.dense_a += j.transpose() * j;
  }
  p.a.setZero(s.nonzeros());
  for (int i = 0; i < n; ++i) {
    for (int k = i; k >= 0; k = parent[static_cast<std::size_t>(k)])
      p.a(s.index(i, k)) = p.dense_a(i, k);
  }
  p.u.resize(n, m);
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < m; ++c)
      p.u(i, c) = u_scale * g(rng);
  }
  return p;
}

// Dense reference: H_ff x_f = b_f - H_fx x_x with H = A + U U^T (Eigen's LLT), and the normwise
// backward error of any x for it: |r_f| / (|H| |x| + |b|), r_f the free rows of b - H x.
struct Dense {
  Eigen::MatrixXd h;
  Eigen::VectorXd x;
};

Dense reference(const Problem& p, const std::vector<char>& fixed, const Eigen::VectorXd& b,
                const Eigen::VectorXd& x_fixed) {
  Dense d;
  d.h = p.dense_a + p.u * p.u.transpose();
  const int n = static_cast<int>(b.size());
  std::vector<int> free;
  for (int i = 0; i < n; ++i) {
    if (!fixed[static_cast<std::size_t>(i)]) free.push_back(i);
  }
  const int nf = static_cast<int>(free.size());
  Eigen::MatrixXd hf(nf, nf);
  Eigen::VectorXd bf(nf);
  for (int r = 0; r < nf; ++r) {
    const int i = free[static_cast<std::size_t>(r)];
    bf(r) = b(i);
    for (int k = 0; k < n; ++k) {
      if (fixed[static_cast<std::size_t>(k)]) bf(r) -= d.h(i, k) * x_fixed(k);
    }
    for (int c = 0; c < nf; ++c)
      hf(r, c) = d.h(i, free[static_cast<std::size_t>(c)]);
  }
  const Eigen::VectorXd xf = hf.llt().solve(bf);
  d.x = x_fixed;
  for (int r = 0; r < nf; ++r)
    d.x(free[static_cast<std::size_t>(r)]) = xf(r);
  return d;
}

double backward_error(const Eigen::MatrixXd& h, const std::vector<char>& fixed,
                      const Eigen::VectorXd& b, const Eigen::VectorXd& x) {
  Eigen::VectorXd r = b - h * x;
  for (int i = 0; i < static_cast<int>(r.size()); ++i) {
    if (fixed[static_cast<std::size_t>(i)]) r(i) = 0.0;
  }
  return r.norm() / (h.norm() * x.norm() + b.norm());
}

// forward_tol: bound on |x - x_dense| / |x_dense| (only meaningful when H is well conditioned);
// backward: x must be about as backward stable as the dense solution (within a factor 10, or
// 1e-13: without the refinement step of the m x m system the tiny-damping case reaches 1e-9).
// simd: the AVX2 + FMA form of solve() (when the CPU has it) or the portable one.
void check_against_dense(const std::vector<int>& parent, double lambda, double u_scale,
                         double forward_tol, unsigned seed, bool simd) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::bernoulli_distribution fix(0.2);
  // Capacity for two dense tasks, and for one (the IK with a CoM task: its own kernel for the
  // rank-3 capacitance matrix).
  for (int max_rank : {6, 3}) {
    TreeLowRankSolver s(parent, max_rank, simd);
    const int n = s.size();
    for (int trial = 0; trial < 40; ++trial) {
      // no dense task, CoM-like, CoM and angular momentum
      const int m = std::min(max_rank, 3 * (trial % 3));
      const Problem p = random_problem(s, parent, m, lambda, u_scale, rng);
      std::vector<char> fixed(static_cast<std::size_t>(n), 0);
      Eigen::VectorXd b(n), x(n);
      for (int i = 0; i < n; ++i) {
        b(i) = g(rng);
        x(i) = g(rng);
        if (trial % 2 == 1) fixed[static_cast<std::size_t>(i)] = fix(rng) ? 1 : 0;
      }
      const Eigen::VectorXd x_fixed = x;
      const Dense want = reference(p, fixed, b, x_fixed);
      ASSERT_TRUE(s.solve(p.a, p.u, fixed, b, x)) << "trial " << trial;
      for (int i = 0; i < n; ++i) {
        if (fixed[static_cast<std::size_t>(i)]) {
          ASSERT_EQ(x(i), x_fixed(i)) << "fixed " << i;
        }
      }
      if (forward_tol > 0.0) {
        EXPECT_LE((x - want.x).norm(), forward_tol * want.x.norm()) << "trial " << trial;
      }
      const double be = backward_error(want.h, fixed, b, x);
      const double be_dense = backward_error(want.h, fixed, b, want.x);
      EXPECT_LE(be, std::max(10.0 * be_dense, 1e-13)) << "trial " << trial << " m " << m;
    }
  }
}

TEST(TreeLowRankSolver, PatternOfTheHumanoid) {
  const std::vector<int> parent = humanoid_parents();
  const TreeLowRankSolver s(parent, 3);
  EXPECT_EQ(s.size(), 35);
  // Every variable with its ancestors: the base chain and each joint's chain through the base.
  int expected = 0;
  for (int i = 0; i < s.size(); ++i) {
    for (int k = i; k >= 0; k = parent[static_cast<std::size_t>(k)]) {
      ++expected;
      EXPECT_TRUE(s.in_pattern(i, k));
      EXPECT_EQ(s.column(s.index(i, k)), k);
    }
  }
  EXPECT_EQ(s.nonzeros(), expected);
  EXPECT_LT(s.nonzeros(), 35 * 36 / 2);
  // Two legs are not each other's ancestors: off the pattern.
  const RobotModel& m = test::humanoid();
  const int l_knee = kBaseDof + m.joint_index("l_knee_p"),
            r_knee = kBaseDof + m.joint_index("r_knee_p");
  EXPECT_FALSE(s.in_pattern(std::max(l_knee, r_knee), std::min(l_knee, r_knee)));
}

// Each test runs both forms of solve(): the AVX2 + FMA one and the portable one (the same
// source, compiled for each instruction set).
TEST(TreeLowRankSolver, MatchesDenseCholeskyOnTheHumanoidTree) {
  for (bool simd : {true, false})
    check_against_dense(humanoid_parents(), 1.0, 3.0, 1e-12, 1, simd);
}

TEST(TreeLowRankSolver, MatchesDenseCholeskyWhenTheDampingIsTiny) {
  // lambda = 1e-9 (the IK's damping at convergence): A is nearly singular where no sparse task
  // acts, the dense columns are strong there; the refinement step keeps the backward error at
  // the dense Cholesky's (the plain Woodbury form alone: 1e-9).
  for (bool simd : {true, false})
    check_against_dense(humanoid_parents(), 1e-9, 3.0, 0.0, 2, simd);
}

TEST(TreeLowRankSolver, RefinementKeepsTheRankThreeCaseBackwardStable) {
  // One dense task (the IK's CoM: the rank-3 path) whose columns are nearly dependent (1e-6
  // apart), under the tiny damping: C = I + W^T W then has a condition number near 1e12, and
  // the plain Woodbury form loses the backward error of the dense Cholesky by orders of
  // magnitude; the refinement step brings it back (the bound of check_against_dense).
  const std::vector<int> parent = humanoid_parents();
  for (const bool simd : {true, false}) {
    for (const int max_rank : {3, 6}) {
      TreeLowRankSolver s(parent, max_rank, simd);
      const int n = s.size();
      std::mt19937 rng(77);
      std::normal_distribution<double> g(0.0, 1.0);
      for (int trial = 0; trial < 20; ++trial) {
        Problem p = random_problem(s, parent, 3, 1e-9, 3.0, rng);
        for (int i = 0; i < n; ++i) {
          p.u(i, 1) = p.u(i, 0) * (1.0 + 1e-6 * g(rng));
          p.u(i, 2) = 0.5 * (p.u(i, 0) + p.u(i, 1)) + 1e-6 * g(rng);
        }
        const std::vector<char> none(static_cast<std::size_t>(n), 0);
        Eigen::VectorXd b(n), x(n);
        for (int i = 0; i < n; ++i)
          b(i) = g(rng);
        const Dense want = reference(p, none, b, x);
        ASSERT_TRUE(s.solve(p.a, p.u, none, b, x)) << "trial " << trial;
        const double be = backward_error(want.h, none, b, x);
        const double be_dense = backward_error(want.h, none, b, want.x);
        EXPECT_LE(be, std::max(10.0 * be_dense, 1e-13))
            << "trial " << trial << " simd " << simd << " max_rank " << max_rank;
      }
    }
  }
}

TEST(TreeLowRankSolver, MatchesDenseCholeskyOnRandomForests) {
  std::mt19937 rng(3);
  for (int t = 0; t < 10; ++t) {
    const std::vector<int> parent = random_forest(1 + 7 * t, rng);
    for (bool simd : {true, false})
      check_against_dense(parent, 1e-3, 1.0, 1e-10, 10 + static_cast<unsigned>(t), simd);
  }
}

TEST(TreeLowRankSolver, ReportsNonPositiveDefiniteAndNaN) {
  const std::vector<int> parent = humanoid_parents();
  TreeLowRankSolver s(parent, 3);
  std::mt19937 rng(4);
  const Problem p = random_problem(s, parent, 3, 1e-3, 1.0, rng);
  const std::vector<char> none(static_cast<std::size_t>(s.size()), 0);
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(s.size());
  Eigen::VectorXd x(s.size());
  ASSERT_TRUE(s.solve(p.a, p.u, none, b, x));
  Eigen::VectorXd a = p.a;
  a(s.diagonal(10)) = -1.0;  // indefinite
  EXPECT_FALSE(s.solve(a, p.u, none, b, x));
  a = p.a;
  a(s.index(20, 3)) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(s.solve(a, p.u, none, b, x));
  Eigen::MatrixXd u = p.u;
  u(7, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(s.solve(p.a, u, none, b, x));
  u(7, 1) = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(s.solve(p.a, u, none, b, x));
  // A fixed variable's own (bad) entries do not matter: its row and column are the identity.
  std::vector<char> fixed = none;
  fixed[10] = 1;
  a = p.a;
  a(s.diagonal(10)) = -1.0;
  EXPECT_TRUE(s.solve(a, p.u, fixed, b, x));
}

TEST(TreeLowRankSolver, RejectsParentsOutOfOrder) {
  EXPECT_THROW(TreeLowRankSolver({-1, 1}, 0), std::invalid_argument);
  EXPECT_THROW(TreeLowRankSolver({-2}, 0), std::invalid_argument);
}

}  // namespace
}  // namespace mcpc::robot
