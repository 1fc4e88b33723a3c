// libFuzzer target: the Riccati solver solve_dare (include/mcpc/math/dare.hpp) on random systems:
// the preview planner's shape (3 states, 1 input: the jerk-input triple integrator of eq. 3-5,
// perturbed), 2 states with 1 and 2 inputs; entries from ordinary to extreme (NaN, inf,
// 1e+-300), weights over many decades, random options. (Larger sizes are left out: the
// fixed-size N^2 x N^2 Kronecker step of dare.hpp costs minutes of compile time under ASan.)
// Contract (dare.hpp): noexcept, never loops forever; kConverged means P solves the DARE and the
// closed loop is stable. Checked: a converged P is finite and symmetric, its relative residual
// is small (1e-6: the iteration stops at tolerance <= 1e-6 here and Newton steps refine it) and
// the spectral radius is < 1; every other status returns an all-NaN P. A violation aborts.
#include <Eigen/Dense>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "fuzz_input.hpp"
#include "mcpc/math/dare.hpp"

namespace {

template <int N, int M>
void run(mcpc::fuzz::FuzzInput& in) {
  using MatN = Eigen::Matrix<double, N, N>;
  Eigen::Matrix<double, N, N> a;
  Eigen::Matrix<double, N, M> b;
  const bool structured = N == 3 && M == 1 && in.flag();
  if (structured) {  // eq. (3): x = [c, c', c''], jerk input, period dt
    const double dt = std::pow(10.0, in.real(-6.0, 1.0));
    a << 1, dt, dt * dt / 2, 0, 1, dt, 0, 0, 1;
    b << dt * dt * dt / 6, dt * dt / 2, dt;
    for (int i = 0; i < N * N; ++i)
      if (in.integer(0, 7) == 0) a(i) += in.adversarial(1e-3);
  } else {
    for (int i = 0; i < N * N; ++i)
      a(i) = in.adversarial(2.0);
    for (int i = 0; i < N * M; ++i)
      b(i) = in.adversarial(2.0);
  }
  // Q = C' C (+ adversarial symmetric perturbation), R = D' D + r I.
  MatN c;
  for (int i = 0; i < N * N; ++i)
    c(i) = in.flag() ? 0.0 : in.real(-1.0, 1.0) * std::pow(10.0, in.real(-6.0, 6.0));
  MatN q = c.transpose() * c;
  if (in.integer(0, 7) == 0) {
    const int i = in.integer(0, N - 1), j = in.integer(0, N - 1);
    const double v = in.adversarial();
    q(i, j) += v;
    if (i != j) q(j, i) += v;
  }
  Eigen::Matrix<double, M, M> d;
  for (int i = 0; i < M * M; ++i)
    d(i) = in.real(-1.0, 1.0);
  Eigen::Matrix<double, M, M> r = d.transpose() * d;
  r.diagonal().array() += in.flag() ? std::pow(10.0, in.real(-12.0, 6.0)) : in.adversarial();
  mcpc::DareOptions options;
  if (in.flag()) {
    options.max_iterations = in.integer(-2, 200);
    options.tolerance = in.flag() ? std::pow(10.0, in.real(-16.0, -6.0)) : in.adversarial();
  }

  const mcpc::DareResult<N> res = mcpc::solve_dare<N, M>(a, b, q, r, options);
  if (res.status == mcpc::DareStatus::kConverged) {
    const bool strict = options.tolerance <= 1e-6;
    if (!res.p.allFinite() || (res.p - res.p.transpose()).norm() > 1e-9 * res.p.norm() ||
        !(res.spectral_radius < 1.0) || (strict && !(res.residual <= 1e-6))) {
      std::fprintf(stderr,
                   "dare %dx%d: kConverged but residual %.3g, spectral radius %.17g, |P| %.3g "
                   "(tolerance %.3g)\n",
                   N, M, res.residual, res.spectral_radius, res.p.norm(), options.tolerance);
      std::abort();
    }
  } else if (res.status != mcpc::DareStatus::kIterationLimit && !res.p.array().isNaN().all()) {
    std::fprintf(stderr, "dare: status %s with a non-NaN P\n", mcpc::to_string(res.status));
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  mcpc::fuzz::FuzzInput in(data, size);
  switch (in.integer(0, 2)) {
    case 0:
      run<3, 1>(in);
      break;
    case 1:
      run<2, 1>(in);
      break;
    default:
      run<2, 2>(in);
      break;
  }
  return 0;
}
