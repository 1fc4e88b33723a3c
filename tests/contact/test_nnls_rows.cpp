// The 6-row NNLS over A stored by rows (nnls_row_kernels.hpp, NnlsSolver::solve_transposed) and
// the wrench layer's moment shift over rows (contact_kernels.hpp): each kernel, in both forms,
// against a long double evaluation of its definition with the rounding bound of its sums, and
// nothing written past the n columns; solve_transposed against solve() and the independent KKT
// evaluation (nnls_kkt.hpp), on the fast path and on every path that goes through the columns.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "common/keep_max.hpp"
#include "mcpc/contact/detail/contact_kernels.hpp"
#include "mcpc/contact/detail/nnls_row_kernels.hpp"
#include "mcpc/contact/nnls.hpp"
#include "mcpc/math/types.hpp"
#include "nnls_kkt.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
namespace k = mcpc::contact::detail;
using ld = long double;
using mcpc::contact::kNnlsKktTolerance;
using mcpc::contact::NnlsParams;
using mcpc::contact::NnlsResult;
using mcpc::contact::NnlsSolver;
using mcpc::contact::NnlsStatus;

constexpr double kU = std::numeric_limits<double>::epsilon() / 2.0;  // unit roundoff
constexpr double kSentinel = 9.0;

// Column counts around the four-column blocks and the paper's sizes.
const int kCounts[] = {1, 2, 3, 4, 5, 6, 7, 8, 9, 31, 48, 64, 96, 97, 130};

// gamma_k = k u / (1 - k u): the bound of a sum of k + 1 terms (any order), relative to the sum
// of their absolute values.
double gamma(int k) { return k * kU / (1.0 - k * kU); }

// The six rows of A (6 x n) stored with leading dimension ld >= n; entries past n are sentinels
// the kernels must not read into their results.
struct Rows {
  MatrixXd a;       // 6 x n
  MatrixXd stored;  // ld x 6: column i is row i of A
  const double* data() const { return stored.data(); }
  Eigen::Index ld() const { return stored.rows(); }
};

Rows random_rows(std::mt19937& rng, int n, int pad) {
  std::normal_distribution<double> nd(0.0, 1.0);
  Rows r;
  r.a = MatrixXd::NullaryExpr(6, n, [&]() { return nd(rng) * std::exp(2.0 * nd(rng)); });
  r.stored = MatrixXd::Constant(n + pad, 6, std::numeric_limits<double>::quiet_NaN());
  r.stored.topRows(n) = r.a.transpose();
  return r;
}

std::vector<unsigned char> random_flags(std::mt19937& rng, int n) {
  std::uniform_int_distribution<int> coin(0, 3);
  std::vector<unsigned char> p(static_cast<std::size_t>(n));
  for (auto& f : p)
    f = static_cast<unsigned char>(coin(rng) == 0 ? 0 : coin(rng) + 1);  // non-zero flags != 1
  return p;
}

bool have_avx2() { return k::cpu_has_avx2_fma(); }

// The forms to run: the portable one, and the AVX2 one where the CPU has it.
std::vector<bool> forms() {
  std::vector<bool> f{false};
  if (have_avx2()) f.push_back(true);
  return f;
}

TEST(NnlsRowKernels, NormsAndProductsMatchTheirDefinitions) {
  std::mt19937 rng(11);
  std::normal_distribution<double> nd(0.0, 1.0);
  for ([[maybe_unused]] const bool avx2 : forms()) {
    for (const int n : kCounts) {
      for (const int pad : {0, 3}) {
        const Rows r = random_rows(rng, n, pad);
        const std::string at = (avx2 ? "avx2 n " : "portable n ") + std::to_string(n);
        VectorXd sq = VectorXd::Constant(n + 1, kSentinel);
        double max2 = -1.0, min2 = -1.0;
#if MCPC_AVX2
        const bool ok = avx2 ? k::row_norms6_avx2(r.data(), r.ld(), n, sq.data(), max2, min2)
                             : k::row_norms6(r.data(), r.ld(), n, sq.data(), max2, min2);
#else
        const bool ok = k::row_norms6(r.data(), r.ld(), n, sq.data(), max2, min2);
#endif
        EXPECT_TRUE(ok) << at;
        double emax = 0.0, emin = std::numeric_limits<double>::infinity();
        for (int j = 0; j < n; ++j) {
          ld e = 0.0L;
          for (int i = 0; i < 6; ++i)
            e += static_cast<ld>(r.a(i, j)) * r.a(i, j);
          EXPECT_NEAR(sq(j), static_cast<double>(e), gamma(6) * static_cast<double>(e)) << at;
          mcpc::test::keep_max(emax, sq(j));
          emin = std::min(emin, sq(j));
        }
        EXPECT_EQ(max2, emax) << at;
        EXPECT_EQ(min2, emin) << at;
        EXPECT_EQ(sq(n), kSentinel) << at;

        const VectorXd w = VectorXd::NullaryExpr(6, [&]() { return nd(rng); });
        VectorXd out = VectorXd::Constant(n + 1, kSentinel);
#if MCPC_AVX2
        if (avx2) {
          k::at_times6_rows_avx2(r.data(), r.ld(), n, w.data(), out.data());
        } else {
          k::at_times6_rows(r.data(), r.ld(), n, w.data(), out.data());
        }
#else
        k::at_times6_rows(r.data(), r.ld(), n, w.data(), out.data());
#endif
        for (int j = 0; j < n; ++j) {
          ld e = 0.0L, mag = 0.0L;
          for (int i = 0; i < 6; ++i) {
            e += static_cast<ld>(r.a(i, j)) * w(i);
            mag += std::abs(static_cast<ld>(r.a(i, j)) * w(i));
          }
          EXPECT_NEAR(out(j), static_cast<double>(e), gamma(6) * static_cast<double>(mag))
              << at << " column " << j;
        }
        EXPECT_EQ(out(n), kSentinel) << at;
      }
    }
  }
}

// A NaN or an overflowing squared norm in any lane of a full or partial block is reported, and
// is in neither the maximum nor the minimum.
TEST(NnlsRowKernels, NormsReportNonFiniteColumns) {
  for ([[maybe_unused]] const bool avx2 : forms()) {
    for (const int n : {1, 3, 4, 7, 9}) {
      for (int bad = 0; bad < n; ++bad) {
        for (const double v : {std::numeric_limits<double>::quiet_NaN(), 1e200}) {
          MatrixXd stored = MatrixXd::Constant(n, 6, 0.5);
          stored(bad, 2) = v;
          VectorXd sq(n);
          double max2 = -1.0, min2 = -1.0;
#if MCPC_AVX2
          const bool ok = avx2 ? k::row_norms6_avx2(stored.data(), n, n, sq.data(), max2, min2)
                               : k::row_norms6(stored.data(), n, n, sq.data(), max2, min2);
#else
          const bool ok = k::row_norms6(stored.data(), n, n, sq.data(), max2, min2);
#endif
          EXPECT_FALSE(ok) << n << " " << bad << " " << v;
          if (n > 1) {
            EXPECT_EQ(min2, 1.5) << n << " " << bad;
          }
          if (std::isnan(v) && n > 1) {
            EXPECT_EQ(max2, 1.5) << n << " " << bad;
          }
        }
      }
    }
  }
}

// M = eps I + sum over the flagged columns of a_j a_j^T, lower triangle; the rest of M and the
// rows past 6 of its storage untouched.
TEST(NnlsRowKernels, GramMatrixMatchesItsDefinition) {
  std::mt19937 rng(13);
  for ([[maybe_unused]] const bool avx2 : forms()) {
    for (const int n : kCounts) {
      const Rows r = random_rows(rng, n, 5);
      const std::vector<unsigned char> p = random_flags(rng, n);
      const double eps = 0.125;
      MatrixXd m = MatrixXd::Constant(8, 6, kSentinel);  // leading dimension 8
#if MCPC_AVX2
      if (avx2) {
        k::gram6_rows_avx2(r.data(), r.ld(), p.data(), n, eps, m.data(), 8);
      } else {
        k::gram6_rows(r.data(), r.ld(), p.data(), n, eps, m.data(), 8);
      }
#else
      k::gram6_rows(r.data(), r.ld(), p.data(), n, eps, m.data(), 8);
#endif
      int count = 0;
      for (const unsigned char f : p)
        count += f != 0 ? 1 : 0;
      for (int c = 0; c < 6; ++c) {
        for (int i = 0; i < 8; ++i) {
          if (i < c || i >= 6) {
            EXPECT_EQ(m(i, c), kSentinel) << "n " << n << " (" << i << ", " << c << ")";
            continue;
          }
          ld e = i == c ? eps : 0.0L, mag = e;
          for (int j = 0; j < n; ++j) {
            if (p[static_cast<std::size_t>(j)] == 0) continue;
            const ld t = static_cast<ld>(r.a(i, j)) * r.a(c, j);
            e += t;
            mag += std::abs(t);
          }
          EXPECT_NEAR(m(i, c), static_cast<double>(e), gamma(count + 2) * static_cast<double>(mag))
              << (avx2 ? "avx2" : "portable") << " n " << n << " (" << i << ", " << c << ")";
        }
      }
    }
  }
}

// r = b - A x and sum_j (cs_j + eps) x_j^2, x zero off a support; positive_part() keeps the
// flagged positive entries exactly and counts them.
TEST(NnlsRowKernels, ResidualAndPositivePartMatchTheirDefinitions) {
  std::mt19937 rng(17);
  std::normal_distribution<double> nd(0.0, 1.0);
  for ([[maybe_unused]] const bool avx2 : forms()) {
    for (const int n : kCounts) {
      const Rows r = random_rows(rng, n, 2);
      const std::vector<unsigned char> p = random_flags(rng, n);
      VectorXd s = VectorXd::NullaryExpr(n, [&]() { return nd(rng); });
      if (n > 2) s(1) = 0.0;
      VectorXd x = VectorXd::Constant(n + 1, kSentinel);
      double x_max = -1.0, x2 = -1.0;
#if MCPC_AVX2
      const int kept = avx2 ? k::positive_part_avx2(s.data(), p.data(), n, x.data(), x_max, x2)
                            : k::positive_part(s.data(), p.data(), n, x.data(), x_max, x2);
#else
      const int kept = k::positive_part(s.data(), p.data(), n, x.data(), x_max, x2);
#endif
      int expected = 0;
      double emax = 0.0;
      ld e2 = 0.0L;
      for (int j = 0; j < n; ++j) {
        const bool keep = p[static_cast<std::size_t>(j)] != 0 && s(j) > 0.0;
        EXPECT_EQ(x(j), keep ? s(j) : 0.0) << "n " << n << " entry " << j;
        expected += keep ? 1 : 0;
        mcpc::test::keep_max(emax, x(j));
        e2 += static_cast<ld>(x(j)) * x(j);
      }
      EXPECT_EQ(kept, expected) << "n " << n;
      EXPECT_EQ(x(n), kSentinel);
      EXPECT_EQ(x_max, emax);
      EXPECT_NEAR(x2, static_cast<double>(e2), gamma(expected + 1) * static_cast<double>(e2));

      const VectorXd b = VectorXd::NullaryExpr(6, [&]() { return 10.0 * nd(rng); });
      const VectorXd cs = r.a.colwise().squaredNorm().transpose();
      const double eps = 0.01;
      double res[6], xd2 = -1.0;
#if MCPC_AVX2
      if (avx2) {
        k::residual6_rows_avx2(r.data(), r.ld(), n, x.data(), cs.data(), eps, b.data(), res, xd2);
      } else {
        k::residual6_rows(r.data(), r.ld(), n, x.data(), cs.data(), eps, b.data(), res, xd2);
      }
#else
      k::residual6_rows(r.data(), r.ld(), n, x.data(), cs.data(), eps, b.data(), res, xd2);
#endif
      for (int i = 0; i < 6; ++i) {
        ld e = b(i), mag = std::abs(static_cast<ld>(b(i)));
        for (int j = 0; j < n; ++j) {
          e -= static_cast<ld>(r.a(i, j)) * x(j);
          mag += std::abs(static_cast<ld>(r.a(i, j)) * x(j));
        }
        // The bound of the solver's certificate: gamma_(k+1), k the support's size.
        EXPECT_NEAR(res[i], static_cast<double>(e), gamma(expected + 1) * static_cast<double>(mag))
            << (avx2 ? "avx2" : "portable") << " n " << n << " row " << i;
      }
      ld ed = 0.0L;
      for (int j = 0; j < n; ++j)
        ed += (static_cast<ld>(cs(j)) + eps) * x(j) * x(j);
      EXPECT_NEAR(xd2, static_cast<double>(ed), gamma(expected + 3) * static_cast<double>(ed));
    }
  }
}

// eq. (8) over rows: forces copied exactly, moments tau + d x f within the rounding of their
// three terms; the columns form (from the same rows, transposed in registers) the same; nothing
// written past the n columns.
TEST(NnlsRowKernels, MomentShiftOverRowsMatchesEquation8) {
  std::mt19937 rng(19);
  std::normal_distribution<double> nd(0.0, 1.0);
  for ([[maybe_unused]] const bool avx2 : forms()) {
    for (const int n : kCounts) {
      const MatrixXd g = MatrixXd::NullaryExpr(6, n, [&]() { return 100.0 * nd(rng); });
      const MatrixXd src = g.transpose();  // n x 6
      const mcpc::Vector3d d(nd(rng), nd(rng), nd(rng));
      MatrixXd out = MatrixXd::Constant(n + 1, 6, kSentinel);  // leading dimension n + 1
#if MCPC_AVX2
      if (avx2) {
        k::shift_moments_rows_avx2(src.data(), n, n, d.data(), out.data(), n + 1);
      } else {
        k::shift_moments_rows(src.data(), n, n, d.data(), out.data(), n + 1);
      }
#else
      k::shift_moments_rows(src.data(), n, n, d.data(), out.data(), n + 1);
#endif
      MatrixXd cols = MatrixXd::Constant(7, n, kSentinel);
#if MCPC_AVX2
      if (avx2) {
        k::shift_moments_to_columns_avx2(src.data(), n, n, d.data(), cols.data(), 7);
      } else {
        k::shift_moments_to_columns(src.data(), n, n, d.data(), cols.data(), 7);
      }
#else
      k::shift_moments_to_columns(src.data(), n, n, d.data(), cols.data(), 7);
#endif
      for (int j = 0; j < n; ++j) {
        const mcpc::Vector3d f = g.col(j).head<3>();
        const mcpc::Vector3d tau = g.col(j).tail<3>() + d.cross(f);
        for (int i = 0; i < 3; ++i) {
          EXPECT_EQ(out(j, i), f(i));
          EXPECT_EQ(cols(i, j), f(i));
          const double scale = std::abs(g(3 + i, j)) + 2.0 * d.norm() * f.norm();
          EXPECT_NEAR(out(j, 3 + i), tau(i), gamma(3) * scale) << "n " << n << " column " << j;
          EXPECT_NEAR(cols(3 + i, j), tau(i), gamma(3) * scale) << "n " << n << " column " << j;
        }
        EXPECT_EQ(cols(6, j), kSentinel);
      }
      for (int i = 0; i < 6; ++i)
        EXPECT_EQ(out(n, i), kSentinel) << "n " << n << " row " << i;
    }
  }
}

// solve_transposed(A^T) against solve(A): the same status on every path (the Newton method on
// the rows; eps = 0, tiny, dominant; scaled data; non-finite data; other row counts), and where
// it converges a KKT error within the tolerance by the independent evaluation and solutions
// within the distance two such points can be apart (nnls_kkt.hpp).
class NnlsTransposed : public ::testing::TestWithParam<bool> {};

TEST_P(NnlsTransposed, AgreesWithTheColumnSolveOnEveryPath) {
  const bool simd = GetParam();
  std::mt19937 rng(simd ? 23 : 29);
  std::normal_distribution<double> nd(0.0, 1.0);
  std::uniform_int_distribution<int> cols(1, 130);
  std::uniform_int_distribution<int> coin(0, 1);
  NnlsParams p{9, 130, 0};
  p.simd = simd;
  NnlsSolver by_rows(p), by_cols(p);
  // A Newton stage capped at 2 steps leaves many solves uncertified on the rows: those take the
  // columns (the exact check, the stable fallback).
  NnlsParams capped = p;
  capped.max_iterations = 2;
  NnlsSolver capped_rows(capped), capped_cols(capped);
  int on_rows = 0, newton_kinds = 0, capped_fallbacks = 0;
  for (int t = 0; t < 3000; ++t) {
    const int kind = t % 12;
    const int m = kind == 9 ? 9 : 6;
    const int n = cols(rng);
    // Kinds 5 and 6: A and b far outside the working window with eps in the Newton method's
    // range relative to A (these must be scaled, through the columns); 10: b alone outside it.
    const double a_scale = kind == 5 ? 1e-130 : kind == 6 ? 1e130 : 1.0;
    const double b_scale = kind == 5 ? 1e-120 : kind == 6 ? 1e140 : kind == 10 ? 1e-150 : 1.0;
    MatrixXd a = MatrixXd::NullaryExpr(m, n, [&]() { return a_scale * nd(rng); });
    if (kind == 7) a.col(n / 2).setZero();
    if (kind == 8) a(t % m, n - 1) = t % 24 < 12 ? std::numeric_limits<double>::quiet_NaN() : 1e300;
    const VectorXd b = VectorXd::NullaryExpr(m, [&]() { return 3.0 * b_scale * nd(rng); });
    const double relative = std::pow(10.0, -8.0 * std::abs(nd(rng)) / 3.0);
    const double eps = kind == 1   ? 0.0
                       : kind == 2 ? 1e-13
                       : kind == 3 ? 1e25
                       : kind == 4 ? 1e-300
                                   : relative * a_scale * a_scale;
    const bool newton = kind == 0 || kind == 7 || kind == 11;
    newton_kinds += newton ? 1 : 0;
    const bool warm = t % 3 != 0;
    const MatrixXd at = a.transpose();
    const bool cap = kind == 11 && coin(rng) == 1;
    NnlsSolver& rows_solver = cap ? capped_rows : by_rows;
    NnlsSolver& cols_solver = cap ? capped_cols : by_cols;
    const NnlsResult r1 = rows_solver.solve_transposed(at, b, eps, warm);
    const NnlsResult r2 = cols_solver.solve(a, b, eps, warm);
    const std::string at_t = "problem " + std::to_string(t) + " kind " + std::to_string(kind);
    ASSERT_EQ(r1.status, r2.status) << at_t;
    EXPECT_FALSE(r2.by_rows) << at_t;
    // Only the Newton method's kinds can be certified on the rows; the others never are.
    if (!newton) {
      EXPECT_FALSE(r1.by_rows) << at_t;
    }
    on_rows += r1.by_rows ? 1 : 0;
    capped_fallbacks += cap && !r1.by_rows ? 1 : 0;
    if (r1.status != NnlsStatus::kConverged) continue;
    const mcpc::test::KktReport k1 = mcpc::test::evaluate_kkt(a, b, eps, rows_solver.x());
    const mcpc::test::KktReport k2 = mcpc::test::evaluate_kkt(a, b, eps, cols_solver.x());
    EXPECT_LE(k1.kkt, static_cast<long double>(kNnlsKktTolerance)) << at_t;
    EXPECT_EQ(r1.passive, (rows_solver.x().array() > 0.0).count()) << at_t;
    const VectorXd dx = rows_solver.x() - cols_solver.x();
    const long double dist = (a * dx).squaredNorm() + eps * dx.squaredNorm();
    EXPECT_LE(dist, 2.0L * (k1.kkt * k1.scale + k2.kkt * k2.scale) * (k1.scale + k2.scale) +
                        1e-28L * k1.scale * k1.scale)
        << at_t;
  }
  // Most of the Newton method's problems are certified on the rows, and some capped ones are
  // not (they took the columns).
  EXPECT_GT(on_rows, newton_kinds / 2);
  EXPECT_GT(capped_fallbacks, 10);
}

// The paper's contact problems by rows: NnlsBothKernels.PaperContactProblemsTakeTheFastPath
// (test_nnls_kernels.cpp).

// Capacities and shapes outside the solver's are invalid input, as for solve().
TEST(NnlsTransposedShapes, OutOfCapacityIsInvalidInput) {
  NnlsSolver solver(NnlsParams{6, 10, 0});
  const VectorXd b6 = VectorXd::Ones(6);
  EXPECT_EQ(solver.solve_transposed(MatrixXd::Ones(11, 6), b6, 1e-3).status,
            NnlsStatus::kInvalidInput);
  EXPECT_EQ(solver.solve_transposed(MatrixXd::Ones(4, 7), VectorXd::Ones(7), 1e-3).status,
            NnlsStatus::kInvalidInput);
  EXPECT_EQ(solver.solve_transposed(MatrixXd::Ones(4, 6), VectorXd::Ones(5), 1e-3).status,
            NnlsStatus::kInvalidInput);
  const NnlsResult r = solver.solve_transposed(MatrixXd::Ones(4, 6), b6, 1e-3);
  EXPECT_EQ(r.status, NnlsStatus::kConverged);
  EXPECT_EQ(solver.x().size(), 4);
}

INSTANTIATE_TEST_SUITE_P(Simd, NnlsTransposed, ::testing::Values(true, false),
                         [](const ::testing::TestParamInfo<bool>& i) {
                           return std::string(i.param ? "Avx2WhereAvailable" : "Portable");
                         });

}  // namespace
