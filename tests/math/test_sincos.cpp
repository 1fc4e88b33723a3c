// The forward kinematics' sin and cos of many angles (math/detail/sincos_kernels.hpp): the AVX2
// form against the long double C library, over joint-sized angles, large ones, angles next to
// the multiples of pi/2 (where cos or sin is small and any error of the reduction shows), and
// the inputs it hands to the C library (beyond its reduction's range, infinite, NaN), in every
// position of the last, partial vector.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "mcpc/math/detail/sincos_kernels.hpp"

namespace {

using mcpc::math::detail::kSinCosReducedLimit;
using mcpc::math::detail::sincos_many;

// Allowed error: 3.5 units in the last place of the true value (an ulp is at least u |v|,
// u = 2^-53), and an absolute 2^-1074 for results in the subnormal range. Sources (angle within
// the reduction's range), relative to the result: the reduced angle r = x - k pi/2 is off by at
// most 2 u |r| (the first fused subtraction is exact, the next two round once each; pi/2 -
// (P1 + P2 + P3) < 2^-120 times k < 2^19 is far below), which moves sin r by 2 u r / tan r <= 2 u
// of itself and cos r by 2 u r tan r <= 1.6 u; the Taylor truncation is below 1e-19; the Horner
// sums and the final addition round to about 1.5 u (the leading terms r and 1 - r^2/2 are exact
// or compensated). Measured over 10^7 angles per range up to 8e5: 1.05 ulp within +-0.8 rad,
// 1.4 within +-4, 2.4 at the largest.
double ulp(double v) {
  const double a = std::abs(v);
  if (a < std::numeric_limits<double>::min()) return std::numeric_limits<double>::denorm_min();
  return std::nextafter(a, std::numeric_limits<double>::infinity()) - a;
}

void expect_close(double got, long double want, double x, const char* what) {
  const double w = static_cast<double>(want);
  if (std::isnan(w)) {
    EXPECT_TRUE(std::isnan(got)) << what << "(" << x << ")";
    return;
  }
  const long double err = std::fabs(static_cast<long double>(got) - want);
  EXPECT_LE(static_cast<double>(err), 3.5 * ulp(w))
      << what << "(" << x << ") = " << got << ", want " << w;
}

void check(const std::vector<double>& x, bool simd) {
  const int n = static_cast<int>(x.size());
  std::vector<double> s(x.size() + 1, 7.0), c(x.size() + 1, 7.0);
  sincos_many(x.data(), n, s.data(), c.data(), simd);
  for (int i = 0; i < n; ++i) {
    const auto xi = static_cast<long double>(x[static_cast<std::size_t>(i)]);
    expect_close(s[static_cast<std::size_t>(i)], std::sin(xi), x[static_cast<std::size_t>(i)],
                 "sin");
    expect_close(c[static_cast<std::size_t>(i)], std::cos(xi), x[static_cast<std::size_t>(i)],
                 "cos");
  }
  // Nothing written past n (the masked stores of the last vector).
  EXPECT_EQ(s[x.size()], 7.0);
  EXPECT_EQ(c[x.size()], 7.0);
}

bool have_avx2() { return mcpc::detail::cpu_has_avx2_fma(); }

TEST(SinCos, Avx2FormMatchesTheLongDoubleLibrary) {
  if (!have_avx2()) GTEST_SKIP() << "no AVX2 + FMA on this CPU";
  std::mt19937 rng(5);
  for (double range : {0.8, 4.0, 100.0, 1e4, 1e5, kSinCosReducedLimit}) {
    std::uniform_real_distribution<double> u(-range, range);
    std::vector<double> x(100001);
    for (double& v : x)
      v = u(rng);
    check(x, true);
  }
}

TEST(SinCos, Avx2FormIsAccurateNextToTheMultiplesOfHalfPi) {
  if (!have_avx2()) GTEST_SKIP() << "no AVX2 + FMA on this CPU";
  // The doubles nearest k pi/2 and a few of their neighbours: there sin or cos is as small as
  // 1e-17 and its relative accuracy is that of the reduction.
  std::vector<double> x;
  for (int k = -2000; k <= 2000; ++k) {
    double v = static_cast<double>(static_cast<long double>(k) * 1.5707963267948966192313216916L);
    for (int step = 0; step < 3; ++step) {
      x.push_back(v);
      v = std::nextafter(v, std::numeric_limits<double>::infinity());
    }
  }
  for (long long k : {100000LL, 300001LL, 509295LL}) {
    x.push_back(static_cast<double>(static_cast<long double>(k) * 1.5707963267948966192313216916L));
  }
  check(x, true);
}

TEST(SinCos, SpecialAnglesInEveryLaneOfThePartialVector) {
  const double inf = std::numeric_limits<double>::infinity();
  const double specials[] = {0.0,
                             -0.0,
                             std::numeric_limits<double>::denorm_min(),
                             -1e-300,
                             1e-8,
                             kSinCosReducedLimit,
                             -kSinCosReducedLimit,
                             std::nextafter(kSinCosReducedLimit, inf),
                             1e6,
                             -3e9,
                             1e300,
                             inf,
                             -inf,
                             std::numeric_limits<double>::quiet_NaN()};
  for (bool simd : {true, false}) {
    if (simd && !have_avx2()) continue;
    for (double special : specials) {
      for (int n = 1; n <= 9; ++n) {  // every length of the last vector, 0 to 2 full ones before
        for (int at = 0; at < n; ++at) {
          std::vector<double> x(static_cast<std::size_t>(n));
          for (int i = 0; i < n; ++i)
            x[static_cast<std::size_t>(i)] = 0.3 * i - 1.0;
          x[static_cast<std::size_t>(at)] = special;
          check(x, simd);
        }
      }
    }
    // No angle at all: nothing is read or written.
    double s = 7.0, c = 7.0;
    sincos_many(nullptr, 0, &s, &c, simd);
    EXPECT_EQ(s, 7.0);
    EXPECT_EQ(c, 7.0);
  }
}

}  // namespace
