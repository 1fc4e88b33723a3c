// Truthful NNLS (issue 11 item 1, issue 15 item 9): on adversarial families every solve either
// meets the KKT conditions of the problem it was asked (eps included) to kNnlsKktTolerance, or
// says it did not. Checked against scipy (tests/fixtures/contact/nnls_families.txt, written by
// scripts/gen_nnls_families.py) and on random problems generated here.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "common/keep_max.hpp"
#include "mcpc/contact/nnls.hpp"
#include "nnls_kkt.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using mcpc::contact::kNnlsKktTolerance;
using mcpc::contact::NnlsParams;
using mcpc::contact::NnlsResult;
using mcpc::contact::NnlsSolver;
using mcpc::contact::NnlsStatus;
using mcpc::test::evaluate_kkt;
using mcpc::test::KktReport;
using ld = long double;

struct Problem {
  std::string name;
  MatrixXd a;
  VectorXd b;
  double eps = 0.0;
  double kkt_ref = 0.0;
  double kkt_scipy = 0.0;
  VectorXd x_ref;
  VectorXd x_scipy;
};

std::vector<Problem> load() {
  std::ifstream in(std::string(MCPC_SOURCE_DIR) + "/tests/fixtures/contact/nnls_families.txt");
  std::vector<Problem> out;
  if (!in) return out;
  std::string line;
  std::getline(in, line);
  int count = 0;
  in >> count;
  for (int p = 0; p < count; ++p) {
    Problem pr;
    int rows = 0, cols = 0;
    in >> pr.name >> rows >> cols >> pr.eps >> pr.kkt_ref >> pr.kkt_scipy;
    if (!in || rows < 1 || cols < 1) break;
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
    pr.x_scipy.resize(cols);
    for (int j = 0; j < cols; ++j)
      in >> pr.x_scipy(j);
    if (!in) break;
    out.push_back(pr);
  }
  return out;
}

// |A (x - z)|^2 + eps |x - z|^2 in long double.
ld distance2(const MatrixXd& a, double eps, const VectorXd& x, const VectorXd& z) {
  ld d = 0.0L;
  for (Eigen::Index i = 0; i < a.rows(); ++i) {
    ld acc = 0.0L;
    for (Eigen::Index j = 0; j < a.cols(); ++j)
      acc += static_cast<ld>(a(i, j)) * (static_cast<ld>(x(j)) - static_cast<ld>(z(j)));
    d += acc * acc;
  }
  for (Eigen::Index j = 0; j < a.cols(); ++j) {
    const ld e = static_cast<ld>(x(j)) - static_cast<ld>(z(j));
    d += static_cast<ld>(eps) * e * e;
  }
  return d;
}

struct Agreement {
  double objective = 0.0;  // worst |f - f_ref| / (s + s_ref)^2
  double fitted = 0.0;     // worst sqrt(|A dx|^2 + eps |dx|^2) / (s + s_ref)
  double kkt = 0.0;        // worst own scaled KKT error
};

// Checks x (our solve, KKT report `mine`) against a reference z with KKT error k_z, using the
// bounds of nnls_kkt.hpp; returns the measured relative differences.
void compare(const Problem& p, const VectorXd& x, const KktReport& mine, const VectorXd& z,
             double k_z, const char* which, Agreement& agg) {
  const KktReport ref = evaluate_kkt(p.a, p.b, p.eps, z);
  const ld kz = std::max(static_cast<ld>(k_z), ref.kkt);
  const ld ss = mine.scale + ref.scale;
  // Rounding of the long-double evaluation itself: far below 1e-16 (s_x + s_z)^2.
  const ld slack = 1e-16L * ss * ss;
  const ld df = mine.objective - ref.objective;
  EXPECT_LE(df, 2.0L * mine.kkt * mine.scale * ss + slack) << p.name << " worse than " << which;
  EXPECT_LE(-df, 2.0L * kz * ref.scale * ss + slack) << p.name << " better than " << which;
  const ld d2 = distance2(p.a, p.eps, x, z);
  EXPECT_LE(d2, 2.0L * (mine.kkt * mine.scale + kz * ref.scale) * ss + slack)
      << p.name << " far from " << which;
  if (ss > 0.0L) {
    mcpc::test::keep_max(agg.objective, static_cast<double>(std::abs(df) / (ss * ss)));
    mcpc::test::keep_max(agg.fitted, static_cast<double>(std::sqrt(d2) / ss));
  }
}

TEST(NnlsFamilies, MeetKktAndAgreeWithScipy) {
  const std::vector<Problem> problems = load();
  ASSERT_EQ(problems.size(), 144u) << "fixture missing or truncated";
  Agreement vs_ref, vs_scipy;
  double worst_kkt = 0.0;
  std::string worst_name;
  for (const Problem& p : problems) {
    SCOPED_TRACE(p.name);
    NnlsSolver solver(NnlsParams{static_cast<int>(p.a.rows()), static_cast<int>(p.a.cols()), 0});
    for (const bool warm : {false, true}) {
      const NnlsResult r = solver.solve(p.a, p.b, p.eps, warm);
      const VectorXd x = solver.x();
      const KktReport mine = evaluate_kkt(p.a, p.b, p.eps, x);
      // kConverged needs an objective that double can hold; beyond DBL_MAX (|b| = 1e250) the
      // status says so, and x is still the certified minimizer.
      const bool representable = std::isfinite(r.objective);
      ASSERT_EQ(r.status, representable ? NnlsStatus::kConverged : NnlsStatus::kOutOfRange)
          << (warm ? "warm" : "cold") << ", f(x) = " << static_cast<double>(mine.objective);
      ASSERT_LE(mine.kkt, kNnlsKktTolerance) << (warm ? "warm" : "cold");
      // The reported error is the solver's own double-precision evaluation of the same quantity.
      EXPECT_LE(r.kkt_error, kNnlsKktTolerance);
      // The reported objective is f(x) to the rounding of its evaluation, inf when f surely
      // exceeds DBL_MAX (nnls_kkt.hpp: objective_matches).
      EXPECT_TRUE(mcpc::test::objective_matches(r.objective, mine, p.a.rows(), p.a.cols()))
          << r.objective << " vs " << static_cast<double>(mine.objective);
      if (mine.kkt > worst_kkt) {
        worst_kkt = static_cast<double>(mine.kkt);
        worst_name = p.name;
      }
      compare(p, x, mine, p.x_ref, p.kkt_ref, "the 60-digit reference", vs_ref);
      compare(p, x, mine, p.x_scipy, p.kkt_scipy, "scipy", vs_scipy);
    }
  }
  std::printf(
      "[ families ] %zu problems: worst KKT error %.2e (%s); vs scipy: |df| / (s + s')^2 <= %.2e, "
      "|A dx|_eps / (s + s') <= %.2e; vs 60-digit reference: %.2e, %.2e\n",
      problems.size(), worst_kkt, worst_name.c_str(), vs_scipy.objective, vs_scipy.fitted,
      vs_ref.objective, vs_ref.fitted);
}

// Random adversarial problems (the fixture families and more, with random sizes and scales):
// whatever the solver returns, kConverged must be true. Most must converge.
TEST(NnlsFamilies, ConvergedAlwaysMeansKktOnRandomAdversarialProblems) {
  std::mt19937 rng(20240611);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  NnlsSolver solver(NnlsParams{24, 160, 0});
  int converged = 0, total = 0;
  double worst = 0.0;
  for (int t = 0; t < 4000; ++t) {
    const int kind = t % 8;
    const int m = kind == 7 ? 6 + 3 * static_cast<int>(u(rng) * 6) : 6;
    const int n = 1 + static_cast<int>(u(rng) * 159);
    MatrixXd a = MatrixXd::NullaryExpr(m, n, [&]() { return nd(rng); });
    switch (kind) {
      case 0: {  // rank 1-3 plus noise
        const int rank = 1 + t % 3;
        const MatrixXd uu = MatrixXd::NullaryExpr(m, rank, [&]() { return nd(rng); });
        const MatrixXd vv = MatrixXd::NullaryExpr(rank, n, [&]() { return nd(rng); });
        a = uu * vv + std::pow(10.0, -12.0 + 6.0 * u(rng)) * a;
        break;
      }
      case 1:  // duplicates and zero columns
        for (int j = 1; j < n; j += 3)
          a.col(j) = a.col(j - 1) * (j % 2 ? 1.0 : std::pow(10.0, 6.0 * u(rng) - 3.0));
        for (int j = 2; j < n; j += 7)
          a.col(j).setZero();
        break;
      case 2:  // column scales over 8 decades
        for (int j = 0; j < n; ++j)
          a.col(j) *= std::pow(10.0, 8.0 * u(rng) - 8.0 * u(rng) * (t % 2));
        break;
      case 3:  // rows scaled over 10 decades
        for (int i = 0; i < m; ++i)
          a.row(i) *= std::pow(10.0, -5.0 + 10.0 * i / (m - 1));
        break;
      case 4:  // global scale over most of the double range (applied below)
        break;
      case 5:  // cone-like columns, moment arms up to 1e4 (far from the moment point)
        for (int j = 0; j < n; ++j) {
          a(2, j) = std::abs(a(2, j)) + 1.0;
          a.col(j).tail<3>() *= std::pow(10.0, 4.0 * u(rng));
        }
        break;
      default:
        break;
    }
    VectorXd b = VectorXd::NullaryExpr(m, [&]() { return nd(rng); });
    if (t % 5 == 0) {  // exactly feasible
      const VectorXd x0 = VectorXd::NullaryExpr(n, [&]() { return std::max(0.0, nd(rng)); });
      b = a * x0;
    }
    const double eps_scale = a.colwise().squaredNorm().maxCoeff();
    double eps = t % 4 == 0 ? 0.0 : std::pow(10.0, -14.0 + 14.0 * u(rng)) * eps_scale;
    if (kind == 4) {  // A * 2^ka, b * 2^kb, eps * 2^(2 ka): the same problem, x * 2^(kb - ka)
      const int ka = static_cast<int>(std::round(-500.0 + 1000.0 * u(rng)));
      const int kb = static_cast<int>(std::round(-500.0 + 1000.0 * u(rng)));
      a *= std::ldexp(1.0, ka);
      b *= std::ldexp(1.0, kb);
      eps = std::ldexp(eps, 2 * ka);
    }
    const NnlsResult r = solver.solve(a, b, eps, t % 3 != 0);
    ++total;
    if (r.status != NnlsStatus::kConverged) continue;
    ++converged;
    const KktReport k = evaluate_kkt(a, b, eps, solver.x());
    ASSERT_LE(k.kkt, kNnlsKktTolerance) << "problem " << t << " kind " << kind << " eps " << eps;
    mcpc::test::keep_max(worst, static_cast<double>(k.kkt));
  }
  std::printf("[ random ] %d / %d converged, worst KKT error of the converged %.2e\n", converged,
              total, worst);
  EXPECT_GE(converged, total - total / 200);  // at most 0.5 % honest failures
}

}  // namespace
