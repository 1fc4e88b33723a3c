// sin and cos of many angles at once, for the forward kinematics (one angle per joint, every
// update): an AVX2 + FMA form, four angles per instruction, chosen at run time (see
// mcpc/config/simd.hpp), and the portable form, std::sin and std::cos per angle.
//
// The AVX2 form: x = k pi/2 + r with k = round(2 x / pi) and r in [-pi/4, pi/4] (Cody-Waite:
// pi/2 split into three parts of 33, 33 and 53 bits, so k times the first two is exact for
// |k| < 2^20 and r is exact to a few units of 2^-53 |r| for |x| <= kSinCosReducedLimit), then
// Taylor polynomials in r: sin to r^17 and cos to r^16, whose truncation errors at |r| = pi/4
// are below 1e-19, and the quadrant of k. Its results are within a few units in the last place
// of the correctly rounded values (tests/math: max error against std::sin and std::cos); angles
// beyond the limit, infinite or NaN go through std::sin and std::cos.
//
// Why: glibc's sincos cost about 30 cycles per call in update(), and each call spilled the
// registers of the kinematic chain (every vector register is caller-saved): half of an update().
#pragma once

#include <cmath>

#include "mcpc/config/simd.hpp"

namespace mcpc::math::detail {

/// |x| up to which the AVX2 form reduces the angle itself (k = 2 x / pi < 2^19).
inline constexpr double kSinCosReducedLimit = 8.0e5;

/// s[i] = sin(x[i]), c[i] = cos(x[i]) for i < n, through the C library.
inline void sincos_portable(const double* x, int n, double* s, double* c) noexcept {
  for (int i = 0; i < n; ++i) {
    s[i] = std::sin(x[i]);
    c[i] = std::cos(x[i]);
  }
}

#if MCPC_AVX2
namespace avx2 {

/// c[0] t^(N-1) + c[1] t^(N-2) + ... + c[N-1] in four lanes (Horner's rule).
template <int N>
MCPC_TARGET_AVX2 inline __m256d horner(const double (&c)[N], __m256d t) noexcept {
  __m256d p = _mm256_set1_pd(c[0]);
  for (int i = 1; i < N; ++i)
    p = _mm256_fmadd_pd(p, t, _mm256_set1_pd(c[i]));
  return p;
}

/// Four lanes of sin and cos; lanes with |x| > kSinCosReducedLimit or not finite are wrong here
/// and redone by the caller.
MCPC_TARGET_AVX2 inline void sincos4(__m256d x, __m256d& sin_x, __m256d& cos_x) noexcept {
  // pi/2 = kP1 + kP2 + kP3 (33 + 33 + 53 significant bits).
  constexpr double kP1 = 1.57079632673412561417e+00;
  constexpr double kP2 = 6.07710050630396597660e-11;
  constexpr double kP3 = 2.02226624879595063154e-21;
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  const __m256d k = _mm256_round_pd(_mm256_mul_pd(x, _mm256_set1_pd(kTwoOverPi)),
                                    _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m256d r = _mm256_fnmadd_pd(k, _mm256_set1_pd(kP1), x);
  r = _mm256_fnmadd_pd(k, _mm256_set1_pd(kP2), r);
  r = _mm256_fnmadd_pd(k, _mm256_set1_pd(kP3), r);
  const __m256d r2 = _mm256_mul_pd(r, r);
  // sin r = r + r^3 (-1/3! + r^2 (1/5! - ... + r^2 / 17!)) and cos r = (1 - r^2/2) + r^4 (1/4! -
  // r^2 (1/6! - ... + r^2 / 16!)), the brackets by Horner's rule in r^2 from the top; 1 - r^2/2
  // >= 0.69 is formed with its rounding error added back, so the sum keeps the last bit.
  static constexpr double kSin[8] = {1.0 / 355687428096000.0,
                                     -1.0 / 1307674368000.0,
                                     1.0 / 6227020800.0,
                                     -1.0 / 39916800.0,
                                     1.0 / 362880.0,
                                     -1.0 / 5040.0,
                                     1.0 / 120.0,
                                     -1.0 / 6.0};  // 1/17! .. -1/3!
  static constexpr double kCos[7] = {
      1.0 / 20922789888000.0, -1.0 / 87178291200.0, 1.0 / 479001600.0, -1.0 / 3628800.0,
      1.0 / 40320.0,          -1.0 / 720.0,         1.0 / 24.0};  // 1/16! .. 1/4!
  const __m256d sp = _mm256_fmadd_pd(_mm256_mul_pd(horner(kSin, r2), r2), r, r);
  const __m256d pc = horner(kCos, r2);
  const __m256d one = _mm256_set1_pd(1.0);
  const __m256d hr = _mm256_mul_pd(_mm256_set1_pd(0.5), r2);  // exact up to its own rounding
  const __m256d w = _mm256_sub_pd(one, hr);
  const __m256d w_err = _mm256_sub_pd(_mm256_sub_pd(one, w), hr);  // (1 - w) - hr, exact
  const __m256d tail = _mm256_fmadd_pd(_mm256_mul_pd(r2, r2), pc, w_err);
  const __m256d cp = _mm256_add_pd(w, tail);
  // Quadrant q = k mod 4: sin x = (s, c, -s, -c)[q], cos x = (c, -s, -c, s)[q].
  const __m256d q = _mm256_sub_pd(
      k,
      _mm256_mul_pd(_mm256_set1_pd(4.0), _mm256_floor_pd(_mm256_mul_pd(k, _mm256_set1_pd(0.25)))));
  const __m256d odd = _mm256_or_pd(_mm256_cmp_pd(q, one, _CMP_EQ_OQ),
                                   _mm256_cmp_pd(q, _mm256_set1_pd(3.0), _CMP_EQ_OQ));
  const __m256d sign = _mm256_set1_pd(-0.0);
  const __m256d sin_neg = _mm256_and_pd(_mm256_cmp_pd(q, _mm256_set1_pd(1.5), _CMP_GT_OQ), sign);
  const __m256d cos_neg =
      _mm256_and_pd(_mm256_and_pd(_mm256_cmp_pd(q, _mm256_set1_pd(0.5), _CMP_GT_OQ),
                                  _mm256_cmp_pd(q, _mm256_set1_pd(2.5), _CMP_LT_OQ)),
                    sign);
  sin_x = _mm256_xor_pd(_mm256_blendv_pd(sp, cp, odd), sin_neg);
  cos_x = _mm256_xor_pd(_mm256_blendv_pd(cp, sp, odd), cos_neg);
}

/// sincos_portable() four angles at a time.
MCPC_TARGET_AVX2 inline void sincos(const double* x, int n, double* s, double* c) noexcept {
  const __m256d limit = _mm256_set1_pd(kSinCosReducedLimit);
  const __m256d abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
  int bad = 0;  // !(|x| <= limit) in some lane: beyond the reduction's range, infinite or NaN
  for (int i = 0; i < n; i += 4) {
    // A full vector, or the last one to three angles through a masked load and store.
    const int lanes = n - i < 4 ? n - i : 4;
    const __m256i mask =
        _mm256_setr_epi64x(-1, lanes > 1 ? -1 : 0, lanes > 2 ? -1 : 0, lanes > 3 ? -1 : 0);
    const __m256d v = lanes == 4 ? _mm256_loadu_pd(x + i) : _mm256_maskload_pd(x + i, mask);
    __m256d sv, cv;
    sincos4(v, sv, cv);
    bad |= _mm256_movemask_pd(_mm256_cmp_pd(_mm256_and_pd(v, abs_mask), limit, _CMP_NLE_UQ));
    if (lanes == 4) {
      _mm256_storeu_pd(s + i, sv);
      _mm256_storeu_pd(c + i, cv);
    } else {
      _mm256_maskstore_pd(s + i, mask, sv);
      _mm256_maskstore_pd(c + i, mask, cv);
    }
  }
  if (bad != 0) {  // rare: redo the lanes the reduction cannot take
    for (int j = 0; j < n; ++j) {
      if (!(std::abs(x[j]) <= kSinCosReducedLimit)) {
        s[j] = std::sin(x[j]);
        c[j] = std::cos(x[j]);
      }
    }
  }
}

}  // namespace avx2
#endif

/// sin and cos of n angles: the AVX2 form when `simd` (the caller checked cpu_has_avx2_fma()),
/// else the portable one.
inline void sincos_many(const double* x, int n, double* s, double* c,
                        [[maybe_unused]] bool simd) noexcept {
#if MCPC_AVX2
  if (simd) {
    avx2::sincos(x, n, s, c);
    return;
  }
#endif
  sincos_portable(x, n, s, c);
}

}  // namespace mcpc::math::detail
