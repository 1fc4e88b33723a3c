// The 6-row NNLS kernels (include/mcpc/contact/detail/nnls_kernels.hpp) and the wrench layer's
// (contact_kernels.hpp): each AVX2 + FMA form against its portable form on random data, and the
// solvers run both ways (NnlsParams::simd, ContactWrenchSolverParams::simd) on random and on the
// paper's contact problems, checked with the independent long-double KKT evaluation. On a CPU
// without AVX2 + FMA the AVX2 comparisons are skipped and both solver runs take the portable path.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "common/keep_max.hpp"
#include "mcpc/contact/detail/contact_kernels.hpp"
#include "mcpc/contact/detail/nnls_kernels.hpp"
#include "mcpc/contact/nnls.hpp"
#include "mcpc/contact/wrench_distribution.hpp"
#include "nnls_kkt.hpp"
#include "paper_contact_sets.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
namespace k = mcpc::contact::detail;
using mcpc::contact::kNnlsKktTolerance;
using mcpc::contact::NnlsParams;
using mcpc::contact::NnlsResult;
using mcpc::contact::NnlsSolver;
using mcpc::contact::NnlsStatus;

constexpr double kU = std::numeric_limits<double>::epsilon() / 2.0;  // unit roundoff

// Column counts around the kernels' blocking (2 and 4 columns) and the paper's sizes.
const int kCounts[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 31, 48, 64, 96, 97};

struct Data {
  MatrixXd a;  // 6 + pad rows: the kernels see the top 6 rows with leading dimension 6 + pad
  std::vector<unsigned char> p;
  VectorXd s;  // a value per column, some exactly 0, some negative
  VectorXd cs;
};

Data random_data(std::mt19937& rng, int n, int pad) {
  std::normal_distribution<double> nd(0.0, 1.0);
  std::uniform_int_distribution<int> coin(0, 4);
  Data d;
  d.a = MatrixXd::NullaryExpr(6 + pad, n, [&]() { return nd(rng) * std::exp(2.0 * nd(rng)); });
  d.p.resize(static_cast<std::size_t>(n));
  d.s.resize(n);
  d.cs.resize(n);
  for (int j = 0; j < n; ++j) {
    const int c = coin(rng);
    d.p[static_cast<std::size_t>(j)] = static_cast<unsigned char>(c == 0 ? 0 : c);  // flags != 1
    d.s(j) = c == 1 ? 0.0 : nd(rng);
    d.cs(j) = d.a.col(j).head<6>().squaredNorm();
  }
  return d;
}

bool have_avx2() { return k::cpu_has_avx2_fma(); }

#if MCPC_AVX2
// Both forms of the Gram matrix: every lower-triangle entry within the rounding of two sums of
// n + 1 terms (gamma_(n+1) times the sum of the absolute terms, for each form).
TEST(NnlsKernels, Gram6Avx2MatchesPortable) {
  if (!have_avx2()) GTEST_SKIP() << "no AVX2 + FMA";
  std::mt19937 rng(3);
  for (const int n : kCounts) {
    for (const int pad : {0, 3}) {
      const Data d = random_data(rng, n, pad);
      const long lda = 6 + pad;
      const double eps = 0.25;
      MatrixXd m1 = MatrixXd::Constant(8, 6, 7.0), m2 = m1;  // ldm 8: rows 6, 7 untouched
      k::gram6(d.a.data(), lda, d.p.data(), n, eps, m1.data(), 8);
      k::gram6_avx2(d.a.data(), lda, d.p.data(), n, eps, m2.data(), 8);
      for (int c = 0; c < 6; ++c) {
        for (int r = c; r < 6; ++r) {
          double abs_sum = eps;
          double exact = r == c ? eps : 0.0;
          for (int j = 0; j < n; ++j) {
            if (d.p[static_cast<std::size_t>(j)] == 0) continue;
            abs_sum += std::abs(d.a(r, j) * d.a(c, j));
            exact += d.a(r, j) * d.a(c, j);
          }
          const double tol = 2.0 * (n + 2) * kU * abs_sum;
          EXPECT_NEAR(m1(r, c), exact, tol) << "n " << n << " (" << r << ", " << c << ")";
          EXPECT_NEAR(m2(r, c), m1(r, c), 2.0 * tol) << "n " << n << " (" << r << ", " << c << ")";
        }
        EXPECT_EQ(m2(6, c), 7.0);
        EXPECT_EQ(m2(7, c), 7.0);
      }
    }
  }
}

TEST(NnlsKernels, ProductsAndNormsAvx2MatchPortable) {
  if (!have_avx2()) GTEST_SKIP() << "no AVX2 + FMA";
  std::mt19937 rng(5);
  std::normal_distribution<double> nd(0.0, 1.0);
  for (const int n : kCounts) {
    const Data d = random_data(rng, n, 2);
    const long lda = 8;
    const VectorXd w = VectorXd::NullaryExpr(6, [&]() { return nd(rng); });
    VectorXd o1 = VectorXd::Constant(n + 1, 9.0), o2 = o1;
    k::at_times6(d.a.data(), lda, n, w.data(), o1.data());
    k::at_times6_avx2(d.a.data(), lda, n, w.data(), o2.data());
    for (int j = 0; j < n; ++j) {
      const double abs_dot = d.a.col(j).head<6>().cwiseAbs().dot(w.cwiseAbs());
      EXPECT_NEAR(o2(j), o1(j), 2.0 * 7.0 * kU * abs_dot) << "n " << n << " column " << j;
    }
    EXPECT_EQ(o2(n), 9.0);  // nothing written past n

    VectorXd sq(n + 1);
    sq(n) = 9.0;
    double max2 = -1.0, min2 = -1.0;
    ASSERT_TRUE(k::column_norms6_avx2(d.a.data(), lda, n, sq.data(), max2, min2));
    double emax = 0.0, emin = std::numeric_limits<double>::infinity();
    for (int j = 0; j < n; ++j) {
      EXPECT_NEAR(sq(j), d.cs(j), 7.0 * kU * d.cs(j)) << "n " << n << " column " << j;
      mcpc::test::keep_max(emax, sq(j));
      emin = std::min(emin, sq(j));
    }
    EXPECT_EQ(max2, emax);
    EXPECT_EQ(min2, emin);
    EXPECT_EQ(sq(n), 9.0);
  }
}

// A non-finite entry (NaN, inf, or finite entries whose squared norm overflows) in any column
// position of the block is reported.
TEST(NnlsKernels, ColumnNormsAvx2ReportNonFiniteColumns) {
  if (!have_avx2()) GTEST_SKIP() << "no AVX2 + FMA";
  for (const int n : {1, 2, 3, 5, 8}) {
    for (int j = 0; j < n; ++j) {
      for (const double bad : {std::numeric_limits<double>::quiet_NaN(),
                               std::numeric_limits<double>::infinity(), 1e200}) {
        MatrixXd a = MatrixXd::Ones(6, n);
        a(j % 6, j) = bad;
        VectorXd sq(n);
        double max2 = 0.0, min2 = 0.0;
        EXPECT_FALSE(k::column_norms6_avx2(a.data(), 6, n, sq.data(), max2, min2))
            << "n " << n << " column " << j << " value " << bad;
      }
    }
  }
}

// The index outputs are exact: the same flags, support list, count and (for these exact inputs)
// the same maximum; the sums within rounding.
TEST(NnlsKernels, SupportKernelsAvx2MatchPortable) {
  if (!have_avx2()) GTEST_SKIP() << "no AVX2 + FMA";
  std::mt19937 rng(9);
  for (const int n : kCounts) {
    const Data d = random_data(rng, n, 0);
    std::vector<double> x1(static_cast<std::size_t>(n) + 1, 5.0), x2 = x1;
    std::vector<int> s1(static_cast<std::size_t>(n) + 1, -1), s2 = s1;
    double max1 = -1.0, max2 = -1.0, sum1 = -1.0, sum2 = -1.0;
    const int k1 = k::compact_support(d.s.data(), d.p.data(), n, x1.data(), s1.data(), max1, sum1);
    const int k2 =
        k::compact_support_avx2(d.s.data(), d.p.data(), n, x2.data(), s2.data(), max2, sum2);
    ASSERT_EQ(k1, k2) << "n " << n;
    int expected = 0;
    for (int j = 0; j < n; ++j) {
      const bool keep = d.p[static_cast<std::size_t>(j)] != 0 && d.s(j) > 0.0;
      EXPECT_EQ(x1[static_cast<std::size_t>(j)], keep ? d.s(j) : 0.0);
      EXPECT_EQ(x2[static_cast<std::size_t>(j)], x1[static_cast<std::size_t>(j)]);
      if (keep) {
        EXPECT_EQ(s1[static_cast<std::size_t>(expected)], j);
        ++expected;
      }
    }
    EXPECT_EQ(k1, expected);
    for (int i = 0; i < k1; ++i)
      EXPECT_EQ(s2[static_cast<std::size_t>(i)], s1[static_cast<std::size_t>(i)]) << i;
    EXPECT_EQ(x2[static_cast<std::size_t>(n)], 5.0);
    EXPECT_EQ(max2, max1);
    EXPECT_NEAR(sum2, sum1, 2.0 * (n + 1) * kU * sum1);

    std::vector<unsigned char> f1(static_cast<std::size_t>(n) + 1, 7), f2 = f1;
    const int c1 = k::positive_flags(d.s.data(), n, f1.data());
    const int c2 = k::positive_flags_avx2(d.s.data(), n, f2.data());
    EXPECT_EQ(c1, c2);
    int positives = 0;
    for (int j = 0; j < n; ++j) {
      EXPECT_EQ(f1[static_cast<std::size_t>(j)], d.s(j) > 0.0 ? 1 : 0);
      positives += d.s(j) > 0.0 ? 1 : 0;
    }
    EXPECT_EQ(c1, positives);
    EXPECT_EQ(f2, f1);

    // Consistency: the flags of the signs themselves are consistent; flipping one flag whose
    // value is large is not, one whose value is below the tolerance is.
    std::vector<unsigned char> own(static_cast<std::size_t>(n));
    for (int j = 0; j < n; ++j)
      own[static_cast<std::size_t>(j)] = d.s(j) > 0.0 ? 3 : 0;
    const double tol2 = 1e-6;
    EXPECT_TRUE(k::signs_consistent(d.s.data(), own.data(), d.cs.data(), tol2, n));
    EXPECT_TRUE(k::signs_consistent_avx2(d.s.data(), own.data(), d.cs.data(), tol2, n));
    for (int j = 0; j < n; ++j) {
      std::vector<unsigned char> flipped = own;
      flipped[static_cast<std::size_t>(j)] = own[static_cast<std::size_t>(j)] ? 0 : 1;
      const bool small = !(d.s(j) * d.s(j) > tol2 * d.cs(j));
      EXPECT_EQ(k::signs_consistent(d.s.data(), flipped.data(), d.cs.data(), tol2, n), small);
      EXPECT_EQ(k::signs_consistent_avx2(d.s.data(), flipped.data(), d.cs.data(), tol2, n), small)
          << "n " << n << " column " << j;
    }
  }
}

TEST(NnlsKernels, SupportResidualAvx2MatchesPortable) {
  if (!have_avx2()) GTEST_SKIP() << "no AVX2 + FMA";
  std::mt19937 rng(21);
  std::normal_distribution<double> nd(0.0, 1.0);
  for (const int n : kCounts) {
    const Data d = random_data(rng, n, 1);
    const long lda = 7;
    std::vector<int> support;
    VectorXd x = VectorXd::Zero(n);
    for (int j = 0; j < n; ++j) {
      if (d.p[static_cast<std::size_t>(j)] != 0) {
        support.push_back(j);
        x(j) = std::abs(nd(rng));
      }
    }
    const int count = static_cast<int>(support.size());
    const VectorXd b = VectorXd::NullaryExpr(6, [&]() { return nd(rng); });
    const double eps = 0.5;
    double r1[6], r2[6], xd1 = -1.0, xd2 = -1.0;
    k::support_residual6(d.a.data(), lda, support.data(), count, x.data(), d.cs.data(), eps,
                         b.data(), r1, xd1);
    k::support_residual6_avx2(d.a.data(), lda, support.data(), count, x.data(), d.cs.data(), eps,
                              b.data(), r2, xd2);
    for (int i = 0; i < 6; ++i) {
      double exact = b(i), abs_sum = std::abs(b(i));
      for (const int j : support) {
        exact -= x(j) * d.a(i, j);
        abs_sum += std::abs(x(j) * d.a(i, j));
      }
      const double tol = 2.0 * (count + 2) * kU * abs_sum;
      EXPECT_NEAR(r1[i], exact, tol) << "n " << n << " row " << i;
      EXPECT_NEAR(r2[i], exact, tol) << "n " << n << " row " << i;
    }
    double e = 0.0;
    for (const int j : support)
      e += (d.cs(j) + eps) * x(j) * x(j);
    EXPECT_NEAR(xd1, e, 4.0 * (count + 2) * kU * e);
    EXPECT_NEAR(xd2, e, 4.0 * (count + 2) * kU * e);
  }
}

// The eq. (14) kernel: each output within the rounding of its few terms (eq. (8) over rows:
// test_nnls_rows.cpp).
TEST(NnlsKernels, ContactKernelsAvx2MatchPortable) {
  if (!have_avx2()) GTEST_SKIP() << "no AVX2 + FMA";
  std::mt19937 rng(51);
  std::normal_distribution<double> nd(0.0, 1.0);
  for (const int n : kCounts) {
    const MatrixXd g = MatrixXd::NullaryExpr(6, n, [&]() { return 100.0 * nd(rng); });
    const VectorXd lambda = VectorXd::NullaryExpr(n, [&]() { return std::abs(nd(rng)); });
    double w1[6], w2[6];
    k::weighted_sum6(g.data(), n, lambda.data(), w1);
    k::weighted_sum6_avx2(g.data(), n, lambda.data(), w2);
    for (int i = 0; i < 6; ++i) {
      const double exact = n > 0 ? g.row(i).dot(lambda) : 0.0;
      const double scale = n > 0 ? g.row(i).cwiseAbs().dot(lambda) : 0.0;
      EXPECT_NEAR(w1[i], exact, 2.0 * (n + 1) * kU * scale) << "n " << n << " row " << i;
      EXPECT_NEAR(w2[i], exact, 2.0 * (n + 1) * kU * scale) << "n " << n << " row " << i;
    }
  }
}
#endif

// The wrench layer, both ways, on the ladder (C): both converge, and their resultants and
// contact wrenches agree within what the NNLS tolerance allows at the scale of the problem.
TEST(NnlsKernels, WrenchSolverAgreesWithAndWithoutSimd) {
  using namespace mcpc::contact;
  scenes::PaperScene s = scenes::scene_c();
  ContactWrenchSolverParams fast, portable;
  fast.simd = true;
  portable.simd = false;
  ContactWrenchSolver a(fast), b(portable);
  for (int k = 0; k < 200; ++k) {
    const double t = 0.01 * k;
    const mcpc::Vector3d accel(0.3 * std::sin(2.0 * t), 0.2 * std::sin(3.0 * t), 0.5);
    const mcpc::Vector3d moment(4.0 * std::sin(1.1 * t), 6.0 * std::cos(0.7 * t), 1.0);
    const mcpc::Vector6d w = scenes::support_wrench(accel, moment);
    const WrenchResult& sa = a.solve(s.contacts, w, s.com);
    const WrenchResult& sb = b.solve(s.contacts, w, s.com);
    ASSERT_EQ(sa.status, WrenchStatus::kConverged) << k;
    ASSERT_EQ(sb.status, WrenchStatus::kConverged) << k;
    EXPECT_LE((sa.resultant - sb.resultant).norm(), 1e-8 * w.norm()) << k;
    for (int i = 0; i < sa.num_contacts; ++i) {
      const auto ia = static_cast<std::size_t>(i);
      EXPECT_LE((sa.contacts[ia].world - sb.contacts[ia].world).norm(), 1e-6 * w.norm())
          << k << " contact " << i;
    }
  }
}

// The solver, both ways: simd = false must take the portable kernels and simd = true the AVX2
// ones where the CPU has them; both certify the same problems, and their solutions agree within
// what the KKT tolerance allows (see nnls_kkt.hpp: |A dx|^2 + eps |dx|^2 <= 2 (k1 s1 + k2 s2)
// (s1 + s2)).
class NnlsBothKernels : public ::testing::TestWithParam<bool> {};

TEST_P(NnlsBothKernels, RegularizedSixRowProblemsAreCertified) {
  const bool simd = GetParam();
  std::mt19937 rng(simd ? 31 : 37);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::uniform_int_distribution<int> cols(1, 130);
  std::uniform_real_distribution<double> le(-8.0, 0.0);
  NnlsParams p{6, 130, 0};
  p.simd = simd;
  NnlsSolver solver(p);
  NnlsParams q = p;
  q.simd = !simd;
  NnlsSolver other(q);
  for (int t = 0; t < 600; ++t) {
    const int n = cols(rng);
    const MatrixXd a = MatrixXd::NullaryExpr(6, n, [&]() { return nd(rng); });
    const VectorXd b = VectorXd::NullaryExpr(6, [&]() { return 3.0 * nd(rng); });
    const double eps = std::pow(10.0, le(rng));
    const bool warm = t % 3 != 0;
    const NnlsResult r = solver.solve(a, b, eps, warm);
    ASSERT_EQ(r.status, NnlsStatus::kConverged) << "problem " << t;
    const mcpc::test::KktReport k1 = mcpc::test::evaluate_kkt(a, b, eps, solver.x());
    EXPECT_LE(k1.kkt, static_cast<long double>(kNnlsKktTolerance)) << "problem " << t;
    ASSERT_EQ(other.solve(a, b, eps, false).status, NnlsStatus::kConverged) << "problem " << t;
    const mcpc::test::KktReport k2 = mcpc::test::evaluate_kkt(a, b, eps, other.x());
    const VectorXd dx = solver.x() - other.x();
    const long double dist = (a * dx).squaredNorm() + eps * dx.squaredNorm();
    EXPECT_LE(dist, 2.0L * (k1.kkt * k1.scale + k2.kkt * k2.scale) * (k1.scale + k2.scale) +
                        1e-28L * k1.scale * k1.scale)
        << "problem " << t;
  }
}

// The paper's contact problems, warm, by columns and by rows: both certified by the Newton
// method (no fallback), the row form on the rows.
TEST_P(NnlsBothKernels, PaperContactProblemsTakeTheFastPath) {
  using namespace mcpc::contact;
  const bool simd = GetParam();
  for (const char which : {'A', 'B', 'C'}) {
    scenes::PaperScene s = which == 'A'   ? scenes::scene_a()
                           : which == 'B' ? scenes::scene_b()
                                          : scenes::scene_c();
    ContactWrenchSolver builder;
    NnlsParams p{6, 512, 0};
    p.simd = simd;
    NnlsSolver warm(p), rows(p);  // rows: the same problems through A^T (solve_transposed)
    const double eps = ContactWrenchSolverParams{}.regularization;
    for (int k = 0; k < 200; ++k) {
      const double t = 0.01 * k;
      const mcpc::Vector3d accel(3.0 * std::sin(2.0 * t), 2.0 * std::cos(3.0 * t),
                                 12.0 * std::sin(1.3 * t));
      const mcpc::Vector3d moment(40.0 * std::sin(1.1 * t), 60.0 * std::cos(0.7 * t),
                                  10.0 * std::sin(0.5 * t));
      builder.solve(s.contacts, scenes::support_wrench(accel, moment), s.com);
      const MatrixXd a = builder.last_matrix();
      const VectorXd b = builder.last_rhs();
      const NnlsResult r = warm.solve(a, b, eps, true);
      ASSERT_EQ(r.status, NnlsStatus::kConverged) << which << " cycle " << k;
      EXPECT_FALSE(r.fallback) << which << " cycle " << k;
      const mcpc::test::KktReport rep = mcpc::test::evaluate_kkt(a, b, eps, warm.x());
      EXPECT_LE(rep.kkt, static_cast<long double>(kNnlsKktTolerance)) << which << " cycle " << k;
      EXPECT_EQ(r.passive, (warm.x().array() > 0.0).count()) << which << " cycle " << k;
      // By rows: certified there (no column copy, no fallback).
      const MatrixXd at = a.transpose();
      const NnlsResult rr = rows.solve_transposed(at, b, eps, true);
      ASSERT_EQ(rr.status, NnlsStatus::kConverged) << which << " cycle " << k;
      EXPECT_FALSE(rr.fallback) << which << " cycle " << k;
      EXPECT_TRUE(rr.by_rows) << which << " cycle " << k;
      const mcpc::test::KktReport rep_rows = mcpc::test::evaluate_kkt(a, b, eps, rows.x());
      EXPECT_LE(rep_rows.kkt, static_cast<long double>(kNnlsKktTolerance))
          << which << " cycle " << k;
    }
  }
}

// Non-finite entries make the input invalid in either form, in 6-row problems and in others (the
// column pass of every row count); finite entries whose squared norms overflow (1e200) do not.
TEST_P(NnlsBothKernels, NonFiniteEntriesAreInvalidInputFiniteHugeOnesAreNot) {
  NnlsParams p{9, 40, 0};
  p.simd = GetParam();
  NnlsSolver solver(p);
  std::mt19937 rng(41);
  std::normal_distribution<double> nd(0.0, 1.0);
  for (const int rows : {6, 9}) {
    for (const int cols : {1, 2, 5, 40}) {
      const MatrixXd a0 = MatrixXd::NullaryExpr(rows, cols, [&]() { return nd(rng); });
      const VectorXd b = VectorXd::NullaryExpr(rows, [&]() { return nd(rng); });
      for (int j = 0; j < cols; j += 3) {
        for (const double bad :
             {std::numeric_limits<double>::quiet_NaN(), -std::numeric_limits<double>::infinity()}) {
          MatrixXd a = a0;
          a((j * 5) % rows, j) = bad;
          EXPECT_EQ(solver.solve(a, b, 1e-3, false).status, NnlsStatus::kInvalidInput)
              << rows << " x " << cols << " column " << j << " value " << bad;
        }
        MatrixXd a = a0;
        a((j * 5) % rows, j) = 1e200;
        const NnlsResult r = solver.solve(a, b, 1e-3, false);
        EXPECT_NE(r.status, NnlsStatus::kInvalidInput) << rows << " x " << cols << " column " << j;
        EXPECT_TRUE(solver.x().allFinite());
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Simd, NnlsBothKernels, ::testing::Values(true, false),
                         [](const ::testing::TestParamInfo<bool>& i) {
                           return std::string(i.param ? "Avx2WhereAvailable" : "Portable");
                         });

}  // namespace
