// Kernels of the wrench layer over a contact's generator columns (6 rows, stored contiguously):
// the moment shift of eq. (8) and the weighted sum of eq. (14), each in a portable form and an
// AVX2 + FMA form chosen at run time (see mcpc/detail/simd.hpp). The two forms differ by
// rounding only. Plain `inline`: internal, included by the contact implementation and the tests.
#pragma once

#include <Eigen/Core>

#include "mcpc/detail/simd.hpp"

namespace mcpc::contact::detail {

using mcpc::detail::cpu_has_avx2_fma;

/// eq. (8) for n columns src_j = [f_j; tau_j] (contiguous, 6 per column): out_j = [f_j; tau_j +
/// d x f_j] (out: leading dimension ldo), d [m] the lever arm from the new moment point to the
/// contact origin.
inline void shift_moments(const double* src, int n, const double* d, double* out,
                          Eigen::Index ldo) noexcept {
  const double ax = d[0], ay = d[1], az = d[2];
  for (int j = 0; j < n; ++j, src += 6) {
    double* dst = out + j * ldo;
    const double fx = src[0], fy = src[1], fz = src[2];
    dst[0] = fx;
    dst[1] = fy;
    dst[2] = fz;
    dst[3] = src[3] + ay * fz - az * fy;
    dst[4] = src[4] + az * fx - ax * fz;
    dst[5] = src[5] + ax * fy - ay * fx;
  }
}

/// eq. (14): w = sum_j lambda_j g_j over n contiguous 6-row columns g (two interleaved sums).
inline void weighted_sum6(const double* g, int n, const double* lambda, double* w) noexcept {
  using V6 = Eigen::Matrix<double, 6, 1>;
  using Col = Eigen::Map<const V6>;
  V6 w0 = V6::Zero(), w1 = V6::Zero();
  int j = 0;
  for (; j + 1 < n; j += 2) {
    w0 += Col(g + 6 * j) * lambda[j];
    w1 += Col(g + 6 * (j + 1)) * lambda[j + 1];
  }
  if (j < n) w0 += Col(g + 6 * j) * lambda[j];
  Eigen::Map<V6> out(w);
  out = w0 + w1;
}

#if MCPC_AVX2
/// shift_moments() without shuffles: out rows 0..3 = src rows 0..3 + (0, 0, 0, ay fz - az fy)
/// and rows 4..5 = src rows 4..5 + (az fx - ax fz, ax fy - ay fx), each term a constant vector
/// times a broadcast force component: 5 FMAs per column against 6 multiplies and 6 adds.
MCPC_TARGET_AVX2 inline void shift_moments_avx2(const double* src, int n, const double* d,
                                                double* out, Eigen::Index ldo) noexcept {
  const double ax = d[0], ay = d[1], az = d[2];
  const __m256d ly = _mm256_set_pd(-az, 0.0, 0.0, 0.0);  // lane 3 of the fy term
  const __m256d lz = _mm256_set_pd(ay, 0.0, 0.0, 0.0);   // lane 3 of the fz term
  const __m128d hx = _mm_set_pd(-ay, az);                // (az, -ay) for fx
  const __m128d hy = _mm_set_pd(ax, 0.0);                // (0, ax) for fy
  const __m128d hz = _mm_set_pd(0.0, -ax);               // (-ax, 0) for fz
  for (int j = 0; j < n; ++j, src += 6) {
    double* dst = out + j * ldo;
    const __m256d fy4 = _mm256_broadcast_sd(src + 1);
    const __m256d fz4 = _mm256_broadcast_sd(src + 2);
    const __m256d lo = _mm256_fmadd_pd(lz, fz4, _mm256_fmadd_pd(ly, fy4, _mm256_loadu_pd(src)));
    const __m128d fx2 = _mm_loaddup_pd(src);
    const __m128d hi = _mm_fmadd_pd(hz, _mm256_castpd256_pd128(fz4),
                                    _mm_fmadd_pd(hy, _mm256_castpd256_pd128(fy4),
                                                 _mm_fmadd_pd(hx, fx2, _mm_loadu_pd(src + 4))));
    _mm256_storeu_pd(dst, lo);
    _mm_storeu_pd(dst + 4, hi);
  }
}

/// weighted_sum6() with fused multiply-adds (rows 0..3 four-lane, 4..5 two-lane).
MCPC_TARGET_AVX2 inline void weighted_sum6_avx2(const double* g, int n, const double* lambda,
                                                double* w) noexcept {
  __m256d lo0 = _mm256_setzero_pd(), lo1 = lo0;
  __m128d hi0 = _mm_setzero_pd(), hi1 = hi0;
  int j = 0;
  for (; j + 1 < n; j += 2) {
    const double* c0 = g + 6 * j;
    const double* c1 = c0 + 6;
    lo0 = _mm256_fmadd_pd(_mm256_broadcast_sd(lambda + j), _mm256_loadu_pd(c0), lo0);
    lo1 = _mm256_fmadd_pd(_mm256_broadcast_sd(lambda + j + 1), _mm256_loadu_pd(c1), lo1);
    hi0 = _mm_fmadd_pd(_mm_loaddup_pd(lambda + j), _mm_loadu_pd(c0 + 4), hi0);
    hi1 = _mm_fmadd_pd(_mm_loaddup_pd(lambda + j + 1), _mm_loadu_pd(c1 + 4), hi1);
  }
  if (j < n) {
    const double* c0 = g + 6 * j;
    lo0 = _mm256_fmadd_pd(_mm256_broadcast_sd(lambda + j), _mm256_loadu_pd(c0), lo0);
    hi0 = _mm_fmadd_pd(_mm_loaddup_pd(lambda + j), _mm_loadu_pd(c0 + 4), hi0);
  }
  _mm256_storeu_pd(w, _mm256_add_pd(lo0, lo1));
  _mm_storeu_pd(w + 4, _mm_add_pd(hi0, hi1));
}
#endif

}  // namespace mcpc::contact::detail
