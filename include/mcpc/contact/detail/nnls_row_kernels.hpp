// Kernels of the 6-row NNLS over A stored by rows: entry (i, j) at at[i * ldt + j], so that each
// of the six rows is contiguous (the layout of Eigen's column-major n x 6 A^T). Over rows the
// per-column quantities (squared norms, A^T w) are vertical sums of four columns at a time,
// where over columns every one of them ended in horizontal adds, the shuffles of which bounded
// those passes. Each kernel has a portable form and an AVX2 + FMA one (see nnls_kernels.hpp for
// the dispatch); the two differ by rounding only.
//
// The AVX2 forms read the last n mod 4 columns of a row through a lane mask (the masked lanes
// are neither read nor written), so a row needs no padding.
//
// Plain `inline`: internal, included by nnls_impl.hpp and by the kernel tests.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstring>
#include <limits>

#include "mcpc/config/simd.hpp"
#include "mcpc/contact/detail/nnls_kernels.hpp"

namespace mcpc::contact::detail {

// ---- Portable forms ------------------------------------------------------------------------

/// Squared norms of the n columns of the 6-row A (by rows) into sq, their maximum and minimum
/// (a NaN norm is in neither); returns whether every norm is <= DBL_MAX.
inline bool row_norms6(const double* at, Eigen::Index ldt, int n, double* sq, double& max2,
                       double& min2) noexcept {
  const double* r0 = at;
  const double* r1 = at + ldt;
  const double* r2 = at + 2 * ldt;
  const double* r3 = at + 3 * ldt;
  const double* r4 = at + 4 * ldt;
  const double* r5 = at + 5 * ldt;
  double hi = 0.0, lo = std::numeric_limits<double>::infinity();
  bool ok = true;
  for (int j = 0; j < n; ++j) {
    const double s = (r0[j] * r0[j] + r1[j] * r1[j]) + (r2[j] * r2[j] + r3[j] * r3[j]) +
                     (r4[j] * r4[j] + r5[j] * r5[j]);
    sq[j] = s;
    ok &= s <= std::numeric_limits<double>::max();
    hi = std::max(hi, s);  // NaN: unchanged
    lo = std::min(lo, s);
  }
  max2 = hi;
  min2 = lo;
  return ok;
}

/// out_j = a_j^T w for the n columns of the 6-row A (by rows).
inline void at_times6_rows(const double* at, Eigen::Index ldt, int n, const double* w,
                           double* out) noexcept {
  const double* r0 = at;
  const double* r1 = at + ldt;
  const double* r2 = at + 2 * ldt;
  const double* r3 = at + 3 * ldt;
  const double* r4 = at + 4 * ldt;
  const double* r5 = at + 5 * ldt;
  const double w0 = w[0], w1 = w[1], w2 = w[2], w3 = w[3], w4 = w[4], w5 = w[5];
  for (int j = 0; j < n; ++j)
    out[j] = (r0[j] * w0 + r1[j] * w1) + (r2[j] * w2 + r3[j] * w3) + (r4[j] * w4 + r5[j] * w5);
}

/// M = eps I + sum over the columns j with p[j] != 0 of a_j a_j^T (the lower triangle of the
/// 6 x 6 M, column-major with leading dimension ldm), A by rows: the 21 entries are dot products
/// of two rows, the one masked by the flags.
inline void gram6_rows(const double* at, Eigen::Index ldt, const unsigned char* p, int n,
                       double eps, double* m, Eigen::Index ldm) noexcept {
  double acc[21] = {};
  for (int j = 0; j < n; ++j) {
    const double w = p[j] != 0 ? 1.0 : 0.0;
    double c[6];
    for (int i = 0; i < 6; ++i)
      c[i] = at[i * ldt + j];
    int t = 0;
    for (int k = 0; k < 6; ++k) {
      const double ck = w * c[k];
      for (int i = k; i < 6; ++i)
        acc[t++] += ck * c[i];
    }
  }
  int t = 0;
  for (int k = 0; k < 6; ++k) {
    for (int i = k; i < 6; ++i)
      m[k * ldm + i] = acc[t++] + (i == k ? eps : 0.0);
  }
}

/// r = b - A x and xd2 = sum_j (cs_j + eps) x_j^2 over the n columns of the 6-row A (by rows).
/// x is zero off the support, and adding an exact zero rounds nothing, so this is the sum over
/// the support alone (in another order).
inline void residual6_rows(const double* at, Eigen::Index ldt, int n, const double* x,
                           const double* cs, double eps, const double* b, double* r,
                           double& xd2) noexcept {
  double acc[6] = {};
  double d = 0.0;
  for (int j = 0; j < n; ++j) {
    const double xj = x[j];
    for (int i = 0; i < 6; ++i)
      acc[i] += at[i * ldt + j] * xj;
    d += (cs[j] + eps) * xj * xj;
  }
  for (int i = 0; i < 6; ++i)
    r[i] = b[i] - acc[i];
  xd2 = d;
}

#if MCPC_AVX2
// ---- AVX2 + FMA forms (call only when cpu_has_avx2_fma()) ----------------------------------

namespace avx2 {
using mcpc::detail::avx2::head_mask;
using Full = mcpc::detail::avx2::Load4;
using Part = mcpc::detail::avx2::LoadHead;
// The sum of the four lanes of each of a, b, c, d, as the lanes of one vector.
MCPC_TARGET_AVX2 inline __m256d sum4x4(__m256d a, __m256d b, __m256d c, __m256d d) noexcept {
  const __m256d ab = _mm256_hadd_pd(a, b);                  // a01 b01 a23 b23
  const __m256d cd = _mm256_hadd_pd(c, d);                  // c01 d01 c23 d23
  const __m256d lo = _mm256_permute2f128_pd(ab, cd, 0x20);  // a01 b01 c01 d01
  const __m256d hi = _mm256_permute2f128_pd(ab, cd, 0x31);  // a23 b23 c23 d23
  return _mm256_add_pd(lo, hi);
}
// All bits set in the lanes whose flag p[0..live) is non-zero (live <= 4).
MCPC_TARGET_AVX2 inline __m256d flag_lanes(const unsigned char* p, int live) noexcept {
  unsigned char b[4] = {0, 0, 0, 0};
  for (int i = 0; i < live; ++i)
    b[i] = p[i];
  int word;
  std::memcpy(&word, b, sizeof word);
  const __m256i wide = _mm256_cvtepu8_epi64(_mm_cvtsi32_si128(word));
  return _mm256_castsi256_pd(_mm256_cmpgt_epi64(wide, _mm256_setzero_si256()));
}
MCPC_TARGET_AVX2 inline double sum4(__m256d v) noexcept {
  const __m128d s = _mm_add_pd(_mm256_castpd256_pd128(v), _mm256_extractf128_pd(v, 1));
  return _mm_cvtsd_f64(_mm_add_sd(s, _mm_unpackhi_pd(s, s)));
}
}  // namespace avx2

/// row_norms6() four columns at a time.
MCPC_TARGET_AVX2 inline bool row_norms6_avx2(const double* at, Eigen::Index ldt, int n, double* sq,
                                             double& max2, double& min2) noexcept {
  const __m256d big = _mm256_set1_pd(std::numeric_limits<double>::max());
  __m256d vmax = _mm256_setzero_pd();
  __m256d vmin = _mm256_set1_pd(std::numeric_limits<double>::infinity());
  __m256d bad = _mm256_setzero_pd();
  auto norms = [&](int j, auto load) MCPC_TARGET_AVX2 {
    const __m256d u0 = load(at + j), u1 = load(at + ldt + j);
    const __m256d u2 = load(at + 2 * ldt + j), u3 = load(at + 3 * ldt + j);
    const __m256d u4 = load(at + 4 * ldt + j), u5 = load(at + 5 * ldt + j);
    const __m256d s01 = _mm256_fmadd_pd(u1, u1, _mm256_mul_pd(u0, u0));
    const __m256d s23 = _mm256_fmadd_pd(u3, u3, _mm256_mul_pd(u2, u2));
    const __m256d s45 = _mm256_fmadd_pd(u5, u5, _mm256_mul_pd(u4, u4));
    return _mm256_add_pd(_mm256_add_pd(s01, s23), s45);
  };
  int j = 0;
  for (; j + 3 < n; j += 4) {
    const __m256d s = norms(j, avx2::Full{});
    _mm256_storeu_pd(sq + j, s);
    bad = _mm256_or_pd(bad, _mm256_cmp_pd(s, big, _CMP_NLE_UQ));  // !(s <= DBL_MAX), NaN too
    vmax = _mm256_max_pd(s, vmax);  // the second operand where s is NaN
    vmin = _mm256_min_pd(s, vmin);
  }
  if (j < n) {
    const __m256i mask = avx2::head_mask(n - j);
    const __m256d s = norms(j, avx2::Part{mask});
    _mm256_maskstore_pd(sq + j, mask, s);
    const __m256d live = _mm256_castsi256_pd(mask);
    bad = _mm256_or_pd(bad, _mm256_and_pd(live, _mm256_cmp_pd(s, big, _CMP_NLE_UQ)));
    // Dead lanes hold 0: they cannot raise the maximum (>= 0) but must not lower the minimum.
    vmax = _mm256_max_pd(s, vmax);
    vmin = _mm256_min_pd(_mm256_blendv_pd(vmin, s, live), vmin);
  }
  alignas(32) double hi[4], lo[4];
  _mm256_store_pd(hi, vmax);
  _mm256_store_pd(lo, vmin);
  max2 = std::max(std::max(hi[0], hi[1]), std::max(hi[2], hi[3]));
  min2 = std::min(std::min(lo[0], lo[1]), std::min(lo[2], lo[3]));
  return _mm256_movemask_pd(bad) == 0;
}

/// at_times6_rows() four columns at a time.
MCPC_TARGET_AVX2 inline void at_times6_rows_avx2(const double* at, Eigen::Index ldt, int n,
                                                 const double* w, double* out) noexcept {
  const __m256d w0 = _mm256_broadcast_sd(w), w1 = _mm256_broadcast_sd(w + 1);
  const __m256d w2 = _mm256_broadcast_sd(w + 2), w3 = _mm256_broadcast_sd(w + 3);
  const __m256d w4 = _mm256_broadcast_sd(w + 4), w5 = _mm256_broadcast_sd(w + 5);
  auto dot = [&](int j, auto load) MCPC_TARGET_AVX2 {
    const __m256d s01 = _mm256_fmadd_pd(load(at + ldt + j), w1, _mm256_mul_pd(load(at + j), w0));
    const __m256d s23 =
        _mm256_fmadd_pd(load(at + 3 * ldt + j), w3, _mm256_mul_pd(load(at + 2 * ldt + j), w2));
    const __m256d s45 =
        _mm256_fmadd_pd(load(at + 5 * ldt + j), w5, _mm256_mul_pd(load(at + 4 * ldt + j), w4));
    return _mm256_add_pd(_mm256_add_pd(s01, s23), s45);
  };
  int j = 0;
  for (; j + 3 < n; j += 4)
    _mm256_storeu_pd(out + j, dot(j, avx2::Full{}));
  if (j < n) {
    const __m256i mask = avx2::head_mask(n - j);
    _mm256_maskstore_pd(out + j, mask, dot(j, avx2::Part{mask}));
  }
}

/// gram6_rows() four columns at a time, in two passes over the rows so that the accumulators fit
/// the sixteen registers: the 11 entries of columns 0 and 1 of M, then the 10 of columns 2..5.
/// One factor of each product is the row ANDed with the support flags (an exact 0 or the entry).
MCPC_TARGET_AVX2 inline void gram6_rows_avx2(const double* at, Eigen::Index ldt,
                                             const unsigned char* p, int n, double eps, double* m,
                                             Eigen::Index ldm) noexcept {
  const __m256d z = _mm256_setzero_pd();
  const int full = n & ~3;
  const double* r0 = at;
  const double* r1 = at + ldt;
  const double* r2 = at + 2 * ldt;
  const double* r3 = at + 3 * ldt;
  const double* r4 = at + 4 * ldt;
  const double* r5 = at + 5 * ldt;
  alignas(32) double r[21][4];
  {  // columns 0 and 1 of M: (i, 0) for i = 0..5 and (i, 1) for i = 1..5
    __m256d a00 = z, a10 = z, a20 = z, a30 = z, a40 = z, a50 = z;
    __m256d a11 = z, a21 = z, a31 = z, a41 = z, a51 = z;
    auto block = [&](int j, __m256d f, auto load) MCPC_TARGET_AVX2 {
      const __m256d v0 = load(r0 + j), v1 = load(r1 + j), v2 = load(r2 + j);
      const __m256d v3 = load(r3 + j), v4 = load(r4 + j), v5 = load(r5 + j);
      const __m256d u0 = _mm256_and_pd(f, v0), u1 = _mm256_and_pd(f, v1);
      a00 = _mm256_fmadd_pd(u0, v0, a00);
      a10 = _mm256_fmadd_pd(u0, v1, a10);
      a20 = _mm256_fmadd_pd(u0, v2, a20);
      a30 = _mm256_fmadd_pd(u0, v3, a30);
      a40 = _mm256_fmadd_pd(u0, v4, a40);
      a50 = _mm256_fmadd_pd(u0, v5, a50);
      a11 = _mm256_fmadd_pd(u1, v1, a11);
      a21 = _mm256_fmadd_pd(u1, v2, a21);
      a31 = _mm256_fmadd_pd(u1, v3, a31);
      a41 = _mm256_fmadd_pd(u1, v4, a41);
      a51 = _mm256_fmadd_pd(u1, v5, a51);
    };
    for (int j = 0; j < full; j += 4)
      block(j, avx2::flags4(p + j), avx2::Full{});
    if (full < n) {
      block(full, avx2::flag_lanes(p + full, n - full), avx2::Part{avx2::head_mask(n - full)});
    }
    // One store per accumulator: gathered into an array and stored in a loop, they were
    // spilled (this pass about 20 % longer in the profile).
    _mm256_store_pd(r[0], a00);
    _mm256_store_pd(r[1], a10);
    _mm256_store_pd(r[2], a20);
    _mm256_store_pd(r[3], a30);
    _mm256_store_pd(r[4], a40);
    _mm256_store_pd(r[5], a50);
    _mm256_store_pd(r[6], a11);
    _mm256_store_pd(r[7], a21);
    _mm256_store_pd(r[8], a31);
    _mm256_store_pd(r[9], a41);
    _mm256_store_pd(r[10], a51);
  }
  {  // columns 2..5: (i, 2) for i = 2..5, (i, 3) for 3..5, (4, 4), (5, 4), (5, 5)
    __m256d a22 = z, a32 = z, a42 = z, a52 = z, a33 = z, a43 = z, a53 = z, a44 = z, a54 = z;
    __m256d a55 = z;
    auto block = [&](int j, __m256d f, auto load) MCPC_TARGET_AVX2 {
      const __m256d v2 = load(r2 + j), v3 = load(r3 + j), v4 = load(r4 + j), v5 = load(r5 + j);
      const __m256d u2 = _mm256_and_pd(f, v2), u3 = _mm256_and_pd(f, v3);
      const __m256d u4 = _mm256_and_pd(f, v4), u5 = _mm256_and_pd(f, v5);
      a22 = _mm256_fmadd_pd(u2, v2, a22);
      a32 = _mm256_fmadd_pd(u2, v3, a32);
      a42 = _mm256_fmadd_pd(u2, v4, a42);
      a52 = _mm256_fmadd_pd(u2, v5, a52);
      a33 = _mm256_fmadd_pd(u3, v3, a33);
      a43 = _mm256_fmadd_pd(u3, v4, a43);
      a53 = _mm256_fmadd_pd(u3, v5, a53);
      a44 = _mm256_fmadd_pd(u4, v4, a44);
      a54 = _mm256_fmadd_pd(u4, v5, a54);
      a55 = _mm256_fmadd_pd(u5, v5, a55);
    };
    for (int j = 0; j < full; j += 4)
      block(j, avx2::flags4(p + j), avx2::Full{});
    if (full < n) {
      block(full, avx2::flag_lanes(p + full, n - full), avx2::Part{avx2::head_mask(n - full)});
    }
    _mm256_store_pd(r[11], a22);
    _mm256_store_pd(r[12], a32);
    _mm256_store_pd(r[13], a42);
    _mm256_store_pd(r[14], a52);
    _mm256_store_pd(r[15], a33);
    _mm256_store_pd(r[16], a43);
    _mm256_store_pd(r[17], a53);
    _mm256_store_pd(r[18], a44);
    _mm256_store_pd(r[19], a54);
    _mm256_store_pd(r[20], a55);
  }
  // r is ordered by columns of the lower triangle: (0..5, 0), (1..5, 1), ..., (5, 5).
  int t = 0;
  for (int k = 0; k < 6; ++k) {
    for (int i = k; i < 6; ++i, ++t)
      m[k * ldm + i] = (r[t][0] + r[t][1]) + (r[t][2] + r[t][3]) + (i == k ? eps : 0.0);
  }
}

/// residual6_rows() four columns at a time.
MCPC_TARGET_AVX2 inline void residual6_rows_avx2(const double* at, Eigen::Index ldt, int n,
                                                 const double* x, const double* cs, double eps,
                                                 const double* b, double* r, double& xd2) noexcept {
  const __m256d z = _mm256_setzero_pd();
  const __m256d e = _mm256_set1_pd(eps);
  __m256d a0 = z, a1 = z, a2 = z, a3 = z, a4 = z, a5 = z, d = z;
  auto step = [&](int j, auto load) MCPC_TARGET_AVX2 {
    const __m256d xj = load(x + j);
    a0 = _mm256_fmadd_pd(load(at + j), xj, a0);
    a1 = _mm256_fmadd_pd(load(at + ldt + j), xj, a1);
    a2 = _mm256_fmadd_pd(load(at + 2 * ldt + j), xj, a2);
    a3 = _mm256_fmadd_pd(load(at + 3 * ldt + j), xj, a3);
    a4 = _mm256_fmadd_pd(load(at + 4 * ldt + j), xj, a4);
    a5 = _mm256_fmadd_pd(load(at + 5 * ldt + j), xj, a5);
    d = _mm256_fmadd_pd(_mm256_mul_pd(_mm256_add_pd(load(cs + j), e), xj), xj, d);
  };
  int j = 0;
  for (; j + 3 < n; j += 4)
    step(j, avx2::Full{});
  if (j < n) step(j, avx2::Part{avx2::head_mask(n - j)});
  const __m256d s03 = avx2::sum4x4(a0, a1, a2, a3);
  _mm256_storeu_pd(r, _mm256_sub_pd(_mm256_loadu_pd(b), s03));
  r[4] = b[4] - avx2::sum4(a4);
  r[5] = b[5] - avx2::sum4(a5);
  xd2 = avx2::sum4(d);
}
#endif

}  // namespace mcpc::contact::detail
