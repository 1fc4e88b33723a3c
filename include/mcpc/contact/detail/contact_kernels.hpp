// Kernels of the wrench layer over a contact's 6-row generators: the moment shift of eq. (8) over
// generators stored by rows (each of the six rows contiguous: the layout the 6-row NNLS works on,
// see nnls_row_kernels.hpp), and the weighted sum of eq. (14) over columns (6 per column,
// contiguous), each in a portable form and an AVX2 + FMA form chosen at run time (see
// mcpc/config/simd.hpp). The two forms differ by rounding only. Plain `inline`: internal,
// included by the contact implementation and the tests.
#pragma once

#include <Eigen/Core>

#include "mcpc/config/simd.hpp"

namespace mcpc::contact::detail {

using mcpc::detail::cpu_has_avx2_fma;

/// eq. (8) for n columns src_j = [f_j; tau_j] stored by rows (entry (i, j) at src[i * lds + j]):
/// out_j = [f_j; tau_j + d x f_j], written by rows (leading dimension ldo), d [m] the lever arm
/// from the new moment point to the contact origin.
inline void shift_moments_rows(const double* src, Eigen::Index lds, int n, const double* d,
                               double* out, Eigen::Index ldo) noexcept {
  const double ax = d[0], ay = d[1], az = d[2];
  const double* fx = src;
  const double* fy = src + lds;
  const double* fz = src + 2 * lds;
  for (int i = 0; i < 3; ++i) {
    const double* s = src + i * lds;
    double* o = out + i * ldo;
    for (int j = 0; j < n; ++j)
      o[j] = s[j];
  }
  double* o3 = out + 3 * ldo;
  double* o4 = out + 4 * ldo;
  double* o5 = out + 5 * ldo;
  const double* s3 = src + 3 * lds;
  const double* s4 = src + 4 * lds;
  const double* s5 = src + 5 * lds;
  for (int j = 0; j < n; ++j) {
    o3[j] = s3[j] + (ay * fz[j] - az * fy[j]);
    o4[j] = s4[j] + (az * fx[j] - ax * fz[j]);
    o5[j] = s5[j] + (ax * fy[j] - ay * fx[j]);
  }
}

/// The same shift written as columns (6 x n, leading dimension ldo) from the rows of src.
inline void shift_moments_to_columns(const double* src, Eigen::Index lds, int n, const double* d,
                                     double* out, Eigen::Index ldo) noexcept {
  const double ax = d[0], ay = d[1], az = d[2];
  for (int j = 0; j < n; ++j) {
    double* dst = out + j * ldo;
    const double fx = src[j], fy = src[lds + j], fz = src[2 * lds + j];
    dst[0] = fx;
    dst[1] = fy;
    dst[2] = fz;
    dst[3] = src[3 * lds + j] + (ay * fz - az * fy);
    dst[4] = src[4 * lds + j] + (az * fx - ax * fz);
    dst[5] = src[5 * lds + j] + (ax * fy - ay * fx);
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
/// shift_moments_rows() four columns at a time (the last n mod 4 through a lane mask).
MCPC_TARGET_AVX2 inline void shift_moments_rows_avx2(const double* src, Eigen::Index lds, int n,
                                                     const double* d, double* out,
                                                     Eigen::Index ldo) noexcept {
  const __m256d ax = _mm256_set1_pd(d[0]), ay = _mm256_set1_pd(d[1]), az = _mm256_set1_pd(d[2]);
  auto block = [&](int j, auto load, auto store) MCPC_TARGET_AVX2 {
    const __m256d fx = load(src + j), fy = load(src + lds + j), fz = load(src + 2 * lds + j);
    store(out + j, fx);
    store(out + ldo + j, fy);
    store(out + 2 * ldo + j, fz);
    // s + (a f - b g) with the difference rounded once: fmsub(a, f, b g), then the add.
    const __m256d m3 = _mm256_fmsub_pd(ay, fz, _mm256_mul_pd(az, fy));
    const __m256d m4 = _mm256_fmsub_pd(az, fx, _mm256_mul_pd(ax, fz));
    const __m256d m5 = _mm256_fmsub_pd(ax, fy, _mm256_mul_pd(ay, fx));
    store(out + 3 * ldo + j, _mm256_add_pd(load(src + 3 * lds + j), m3));
    store(out + 4 * ldo + j, _mm256_add_pd(load(src + 4 * lds + j), m4));
    store(out + 5 * ldo + j, _mm256_add_pd(load(src + 5 * lds + j), m5));
  };
  int j = 0;
  for (; j + 3 < n; j += 4)
    block(j, mcpc::detail::avx2::Load4{}, mcpc::detail::avx2::Store4{});
  if (j < n) {
    const __m256i mask = mcpc::detail::avx2::head_mask(n - j);
    block(j, mcpc::detail::avx2::LoadHead{mask}, mcpc::detail::avx2::StoreHead{mask});
  }
}

/// shift_moments_to_columns() four columns at a time: the shift over rows as in
/// shift_moments_rows_avx2(), then a 6 x 4 transpose in registers (rows 0..3 as a 4 x 4 block,
/// rows 4 and 5 as pairs); the last n mod 4 columns by the portable loop.
MCPC_TARGET_AVX2 inline void shift_moments_to_columns_avx2(const double* src, Eigen::Index lds,
                                                           int n, const double* d, double* out,
                                                           Eigen::Index ldo) noexcept {
  const __m256d ax = _mm256_set1_pd(d[0]), ay = _mm256_set1_pd(d[1]), az = _mm256_set1_pd(d[2]);
  int j = 0;
  for (; j + 3 < n; j += 4) {
    const __m256d fx = _mm256_loadu_pd(src + j), fy = _mm256_loadu_pd(src + lds + j),
                  fz = _mm256_loadu_pd(src + 2 * lds + j);
    const __m256d m3 = _mm256_add_pd(_mm256_loadu_pd(src + 3 * lds + j),
                                     _mm256_fmsub_pd(ay, fz, _mm256_mul_pd(az, fy)));
    const __m256d m4 = _mm256_add_pd(_mm256_loadu_pd(src + 4 * lds + j),
                                     _mm256_fmsub_pd(az, fx, _mm256_mul_pd(ax, fz)));
    const __m256d m5 = _mm256_add_pd(_mm256_loadu_pd(src + 5 * lds + j),
                                     _mm256_fmsub_pd(ax, fy, _mm256_mul_pd(ay, fx)));
    const __m256d t0 = _mm256_unpacklo_pd(fx, fy), t1 = _mm256_unpackhi_pd(fx, fy);
    const __m256d t2 = _mm256_unpacklo_pd(fz, m3), t3 = _mm256_unpackhi_pd(fz, m3);
    const __m256d u0 = _mm256_unpacklo_pd(m4, m5), u1 = _mm256_unpackhi_pd(m4, m5);
    double* const c0 = out + j * ldo;
    double* const c1 = c0 + ldo;
    double* const c2 = c1 + ldo;
    double* const c3 = c2 + ldo;
    _mm256_storeu_pd(c0, _mm256_permute2f128_pd(t0, t2, 0x20));
    _mm256_storeu_pd(c1, _mm256_permute2f128_pd(t1, t3, 0x20));
    _mm256_storeu_pd(c2, _mm256_permute2f128_pd(t0, t2, 0x31));
    _mm256_storeu_pd(c3, _mm256_permute2f128_pd(t1, t3, 0x31));
    _mm_storeu_pd(c0 + 4, _mm256_castpd256_pd128(u0));
    _mm_storeu_pd(c1 + 4, _mm256_castpd256_pd128(u1));
    _mm_storeu_pd(c2 + 4, _mm256_extractf128_pd(u0, 1));
    _mm_storeu_pd(c3 + 4, _mm256_extractf128_pd(u1, 1));
  }
  if (j < n) shift_moments_to_columns(src + j, lds, n - j, d, out + j * ldo, ldo);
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
