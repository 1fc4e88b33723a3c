// libFuzzer target: NnlsSolver::solve and solve_transposed (A given as A^T; the 6-row Newton
// method on the rows) (include/mcpc/contact/detail/nnls_impl.hpp) on random sizes
// and values, NaN and inf, and degenerate structures (low rank, duplicate and zero columns, scaled
// rows and columns, feasible right-hand sides), warm and cold, one solver reused across inputs
// (warm starts carry over). Contract (nnls.hpp), checked here in long double
// (tests/contact/nnls_kkt.hpp), for both kernel sets (NnlsParams::simd):
//   * non-finite A or b, or eps < 0 or not finite: kInvalidInput and x = 0, nothing else;
//   * otherwise x >= 0 and finite, the reported objective is f(x) (inf only beyond the double
//     range, and then the status is kOutOfRange), and kConverged means the KKT error in the
//     caller's units is <= kNnlsKktTolerance and f(x) <= |b|^2 to rounding. A violation aborts
//     (a finding).
#include <Eigen/Dense>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>

#include "../contact/nnls_kkt.hpp"
#include "fuzz_input.hpp"
#include "mcpc/contact/nnls.hpp"

namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;
using mcpc::contact::NnlsResult;
using mcpc::contact::NnlsStatus;

constexpr int kMaxRows = 24;
constexpr int kMaxCols = 64;

[[noreturn]] void fail(const char* what, const NnlsResult& r, double value) {
  std::fprintf(stderr, "nnls: %s (status %s, value %.17g, kkt_error %.3g, objective %.17g)\n", what,
               mcpc::contact::to_string(r.status), value, r.kkt_error, r.objective);
  std::abort();
}

// Solves with one solver (through A^T when `transposed`) and checks the contract; aborts on a
// violation.
void check(mcpc::contact::NnlsSolver& solver, const MatrixXd& a, const VectorXd& b, double eps,
           bool warm, bool transposed) {
  const int rows = static_cast<int>(a.rows());
  const int cols = static_cast<int>(a.cols());
  const MatrixXd at = transposed ? MatrixXd(a.transpose()) : MatrixXd();
  const NnlsResult r =
      transposed ? solver.solve_transposed(at, b, eps, warm) : solver.solve(a, b, eps, warm);
  const bool finite_input = a.allFinite() && b.allFinite() && std::isfinite(eps) && eps >= 0.0;
  const VectorXd x = solver.x();
  if (!finite_input) {
    if (r.status != NnlsStatus::kInvalidInput) fail("invalid input not reported", r, eps);
    if (x.size() > 0 && x.cwiseAbs().maxCoeff() != 0.0) fail("x not zero on invalid input", r, 0);
    return;
  }
  if (r.status == NnlsStatus::kInvalidInput) fail("valid input reported invalid", r, eps);
  for (int j = 0; j < cols; ++j) {
    if (!(x(j) >= 0.0) || !std::isfinite(x(j))) fail("x negative or not finite", r, x(j));
  }
  const mcpc::test::KktReport k = mcpc::test::evaluate_kkt(a, b, eps, x);
  // The reported objective is f(x) to the rounding of its evaluation (nnls_kkt.hpp), inf when
  // f surely exceeds DBL_MAX, and an infinite objective is kOutOfRange, never kConverged.
  const long double f = k.objective;
  if (!mcpc::test::objective_matches(r.objective, k, rows, cols)) {
    fail("reported objective is not f(x)", r, static_cast<double>(f));
  }
  if (std::isinf(r.objective) != (r.status == NnlsStatus::kOutOfRange) &&
      !(r.status == NnlsStatus::kOutOfRange && x.squaredNorm() == 0.0)) {
    fail("infinite objective and kOutOfRange do not go together", r, static_cast<double>(f));
  }
  if (r.status == NnlsStatus::kConverged) {
    if (!(k.kkt <= mcpc::contact::kNnlsKktTolerance)) {
      fail("kConverged with a KKT error above the tolerance", r, static_cast<double>(k.kkt));
    }
    long double b2 = 0.0L;
    for (int i = 0; i < rows; ++i)
      b2 += static_cast<long double>(b(i)) * b(i);
    if (f > b2 * (1.0L + 2.0L * mcpc::contact::kNnlsKktTolerance)) {
      fail("kConverged with f(x) > |b|^2", r, static_cast<double>(f / b2));
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static mcpc::contact::NnlsSolver fast(mcpc::contact::NnlsParams{kMaxRows, kMaxCols, 0});
  static mcpc::contact::NnlsSolver portable([] {
    mcpc::contact::NnlsParams p{kMaxRows, kMaxCols, 0};
    p.simd = false;
    return p;
  }());
  static mcpc::contact::NnlsSolver fast_t = fast;
  static mcpc::contact::NnlsSolver portable_t = portable;
  mcpc::fuzz::FuzzInput in(data, size);
  const int rows = in.integer(1, in.flag() ? kMaxRows : 6);
  const int cols = in.integer(0, kMaxCols);
  const int structure = in.integer(0, 7);
  const double scale = std::pow(10.0, in.real(-8.0, 8.0));
  MatrixXd a(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i)
      a(i, j) = in.adversarial(scale);
  switch (structure) {
    case 0: {  // low rank plus noise
      const int rank = in.integer(1, 3);
      MatrixXd u(rows, rank), v(rank, cols);
      for (int i = 0; i < u.size(); ++i)
        u(i) = in.real(-1.0, 1.0);
      for (int i = 0; i < v.size(); ++i)
        v(i) = in.real(-1.0, 1.0);
      a = scale * u * v + std::pow(10.0, in.real(-14.0, -4.0)) * a;
      break;
    }
    case 1:  // duplicate, scaled duplicate and zero columns
      for (int j = 1; j < cols; ++j) {
        const int kind = in.integer(0, 3);
        if (kind == 0) a.col(j) = a.col(j - 1);
        if (kind == 1) a.col(j) = a.col(j - 1) * in.magnitude(-6.0, 6.0);
        if (kind == 2) a.col(j).setZero();
      }
      break;
    case 2:  // column scales over many decades
      for (int j = 0; j < cols; ++j)
        a.col(j) *= std::pow(10.0, in.real(-12.0, 12.0));
      break;
    case 3:  // row scales over many decades (a row of an empty A is a block of a null pointer)
      for (int i = 0; i < rows && cols > 0; ++i)
        a.row(i) *= std::pow(10.0, in.real(-10.0, 10.0));
      break;
    case 4:  // cone-like generators: positive normal component, moment arms
      if (rows >= 6) {
        for (int j = 0; j < cols; ++j) {
          a(2, j) = std::abs(a(2, j)) + scale;
          a.col(j).segment(3, 3) *= std::pow(10.0, in.real(-3.0, 5.0));
        }
      }
      break;
    default:
      break;
  }
  VectorXd b(rows);
  for (int i = 0; i < rows; ++i)
    b(i) = in.adversarial(scale);
  if (in.integer(0, 3) == 0) {  // exactly (or nearly) feasible right-hand side
    VectorXd x0(cols);
    for (int j = 0; j < cols; ++j)
      x0(j) = in.flag() ? 0.0 : in.real(0.0, 10.0);
    b = a * x0;
  }
  double eps = 0.0;
  switch (in.integer(0, 5)) {
    case 0:
      break;
    case 1:
      eps = std::pow(10.0, in.real(-16.0, 0.0)) * scale * scale;
      break;
    case 2:
      eps = std::pow(10.0, in.real(-300.0, 300.0));
      break;
    case 3:
      eps = in.adversarial();
      break;
    default:
      eps = 1e-6 * scale * scale;
      break;
  }
  const bool warm = in.flag();

  // The same problem for the AVX2 kernels (where the CPU has them) and the portable ones, by
  // columns and by rows, each solver with its own warm start.
  check(fast, a, b, eps, warm, false);
  check(portable, a, b, eps, warm, false);
  check(fast_t, a, b, eps, warm, true);
  check(portable_t, a, b, eps, warm, true);
  return 0;
}
