// Kernels of the 6-row NNLS (a plain wrench): the Gram matrix of the passive columns, A^T w and
// the squared column norms, each in a portable form (SSE2, every x86-64 CPU, and any other
// architecture) and, on x86-64, an AVX2 + FMA form chosen at run time when the CPU has both
// (NnlsParams::simd). The library is compiled for the baseline instruction set, so a consumer
// built for an older CPU still runs it; the AVX2 forms are compiled for that target alone
// (function attributes) and only called after the CPU check.
//
// The two forms sum in different orders (and the AVX2 one rounds a * b + c once): results
// differ by rounding, well inside what the solver's certificate accounts for (it bounds the
// KKT error of the returned x from A itself, whatever the kernels computed).
//
// Plain `inline` (not MCPC_INLINE): internal, included by nnls_impl.hpp and by the kernel tests.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include "mcpc/config/simd.hpp"

namespace mcpc::contact::detail {

using mcpc::detail::cpu_has_avx2_fma;

// ---- Portable forms ------------------------------------------------------------------------

/// M = eps I + sum over the columns j with p[j] != 0 of a_j a_j^T, for 6 rows (the lower
/// triangle of M is written, column-major with leading dimension ldm). Register-blocked: twelve
/// two-lane accumulators hold the lower triangle (three entries above the diagonal ride along in
/// lanes), so the columns stream through without a load or store of M per term, and a 0/1
/// factor on each column replaces a branch on the support (which the predictor cannot learn
/// when it changes). About 27 two-lane operations per column against 42 scalar ones and 21
/// stores.
inline void gram6(const double* a, Eigen::Index lda, const unsigned char* p, int n, double eps,
                  double* m, Eigen::Index ldm) noexcept {
  using V2 = Eigen::Matrix<double, 2, 1>;
  using In = Eigen::Map<const V2>;
  V2 m0a = V2::Zero(), m0b = V2::Zero(), m0c = V2::Zero();
  V2 m1a = V2::Zero(), m1b = V2::Zero(), m1c = V2::Zero();
  V2 m2b = V2::Zero(), m2c = V2::Zero(), m3b = V2::Zero(), m3c = V2::Zero();
  V2 m4c = V2::Zero(), m5c = V2::Zero();
  for (int j = 0; j < n; ++j) {
    const double* c = a + j * lda;
    const double w = p[j] != 0 ? 1.0 : 0.0;
    const V2 c01 = w * In(c);
    const V2 c23 = w * In(c + 2);
    const V2 c45 = w * In(c + 4);
    m0a += c[0] * c01;
    m0b += c[0] * c23;
    m0c += c[0] * c45;
    m1a += c[1] * c01;
    m1b += c[1] * c23;
    m1c += c[1] * c45;
    m2b += c[2] * c23;
    m2c += c[2] * c45;
    m3b += c[3] * c23;
    m3c += c[3] * c45;
    m4c += c[4] * c45;
    m5c += c[5] * c45;
  }
  double* k0 = m;
  double* k1 = m + ldm;
  double* k2 = m + 2 * ldm;
  double* k3 = m + 3 * ldm;
  double* k4 = m + 4 * ldm;
  double* k5 = m + 5 * ldm;
  k0[0] = m0a(0) + eps;
  k0[1] = m0a(1);
  k0[2] = m0b(0);
  k0[3] = m0b(1);
  k0[4] = m0c(0);
  k0[5] = m0c(1);
  k1[1] = m1a(1) + eps;
  k1[2] = m1b(0);
  k1[3] = m1b(1);
  k1[4] = m1c(0);
  k1[5] = m1c(1);
  k2[2] = m2b(0) + eps;
  k2[3] = m2b(1);
  k2[4] = m2c(0);
  k2[5] = m2c(1);
  k3[3] = m3b(1) + eps;
  k3[4] = m3c(0);
  k3[5] = m3c(1);
  k4[4] = m4c(0) + eps;
  k4[5] = m4c(1);
  k5[5] = m5c(1) + eps;
}

/// out_j = a_j^T w for the n columns of an m-row A (leading dimension lda); the passes of the
/// active-set stages (plain loops: Eigen's general matrix-vector product cost every unit that
/// includes the solver about a second of compile time).
inline void at_times(const double* a, Eigen::Index lda, int m, int n, const double* w,
                     double* out) noexcept {
  for (int j = 0; j < n; ++j) {
    const double* c = a + j * lda;
    double acc = 0.0;
    for (int i = 0; i < m; ++i)
      acc += c[i] * w[i];
    out[j] = acc;
  }
}

/// v -= sum_j c_j a_j over the k columns of an m-row A (leading dimension lda).
inline void sub_times(const double* a, Eigen::Index lda, int m, int k, const double* c,
                      double* v) noexcept {
  for (int j = 0; j < k; ++j) {
    const double* col = a + j * lda;
    const double cj = c[j];
    for (int i = 0; i < m; ++i)
      v[i] -= col[i] * cj;
  }
}

/// out_j = a_j^T w for the n columns of a 6-row A (leading dimension lda).
inline void at_times6(const double* a, Eigen::Index lda, int n, const double* w,
                      double* out) noexcept {
  for (int j = 0; j < n; ++j) {
    const double* c = a + j * lda;
    double acc = 0.0;
    for (int i = 0; i < 6; ++i)
      acc += c[i] * w[i];
    out[j] = acc;
  }
}

/// Whether the passive set p agrees with the signs of s = A^T y: no column with
/// (s_j > 0) != p_j whose |s_j| exceeds sqrt(tol2 |a_j|^2) (cs: squared column norms). One
/// branch-free pass (a mismatch is rare once the method has converged).
inline bool signs_consistent(const double* s, const unsigned char* p, const double* cs, double tol2,
                             int n) noexcept {
  unsigned bad = 0;
  for (int j = 0; j < n; ++j) {
    const double v = s[j];
    bad |= static_cast<unsigned>((v > 0.0) != (p[j] != 0)) &
           static_cast<unsigned>(v * v > tol2 * cs[j]);
  }
  return bad == 0;
}

/// x_j = s_j where p_j != 0 and s_j > 0, else 0; the indices of the non-zero x_j into support
/// (in order); returns their count, with max_j x_j and sum_j x_j^2. A bit mask selects x_j
/// (the conditional form compiled to branches on the support, which the predictor cannot learn)
/// and two interleaved chains carry the maximum and the sum. kList = false: the same without the
/// list (support unused), for the row kernels, whose residual runs over all columns.
template <bool kList>
MCPC_ALWAYS_INLINE int keep_positive(const double* s, const unsigned char* p, int n, double* x,
                                     int* support, double& x_max, double& x2) noexcept {
  auto keep = [&](int j) {
    const double v = s[j];
    const std::uint64_t mask = 0u - static_cast<std::uint64_t>(static_cast<unsigned>(p[j] != 0) &
                                                               static_cast<unsigned>(v > 0.0));
    std::uint64_t bits;
    std::memcpy(&bits, &v, sizeof bits);
    bits &= mask;
    double xj;
    std::memcpy(&xj, &bits, sizeof xj);
    return xj;
  };
  double max0 = 0.0, max1 = 0.0, sum0 = 0.0, sum1 = 0.0;
  int k = 0;
  int j = 0;
  for (; j + 1 < n; j += 2) {
    const double x0 = keep(j);
    const double x1 = keep(j + 1);
    x[j] = x0;
    x[j + 1] = x1;
    max0 = std::max(max0, x0);
    max1 = std::max(max1, x1);
    sum0 += x0 * x0;
    sum1 += x1 * x1;
    if constexpr (kList) support[k] = j;
    k += static_cast<int>(x0 > 0.0);
    if constexpr (kList) support[k] = j + 1;
    k += static_cast<int>(x1 > 0.0);
  }
  if (j < n) {
    const double x0 = keep(j);
    x[j] = x0;
    max0 = std::max(max0, x0);
    sum0 += x0 * x0;
    if constexpr (kList) support[k] = j;
    k += static_cast<int>(x0 > 0.0);
  }
  x_max = std::max(max0, max1);
  x2 = sum0 + sum1;
  return k;
}

/// keep_positive() with the list. Not inlined: inside the Newton method the compiler kept its
/// accumulators in memory (a store-to-load chain per column).
MCPC_NOINLINE inline int compact_support(const double* s, const unsigned char* p, int n, double* x,
                                         int* support, double& x_max, double& x2) noexcept {
  return keep_positive<true>(s, p, n, x, support, x_max, x2);
}

/// keep_positive() without the list (the row kernels; its store addresses made a chain through
/// the count).
MCPC_NOINLINE inline int positive_part(const double* s, const unsigned char* p, int n, double* x,
                                       double& x_max, double& x2) noexcept {
  return keep_positive<false>(s, p, n, x, nullptr, x_max, x2);
}

/// p_j = (x_j > 0) for the n entries of x; returns their count.
inline int positive_flags(const double* x, int n, unsigned char* p) noexcept {
  int count = 0;
  for (int j = 0; j < n; ++j) {
    const unsigned char f = x[j] > 0.0 ? 1 : 0;
    p[j] = f;
    count += f;
  }
  return count;
}

/// r = b - sum_i x_j a_j and xd2 = sum_i (cs_j + eps) x_j^2 over the k columns j = support[i]
/// of a 6-row A (two interleaved chains of each, joined at the end).
inline void support_residual6(const double* a, Eigen::Index lda, const int* support, int k,
                              const double* x, const double* cs, double eps, const double* b,
                              double* r, double& xd2) noexcept {
  using V6 = Eigen::Matrix<double, 6, 1>;
  using Col = Eigen::Map<const V6>;
  V6 r0 = Col(b), r1 = V6::Zero();
  double d0 = 0.0, d1 = 0.0;
  int i = 0;
  for (; i + 1 < k; i += 2) {
    const int j0 = support[i];
    const int j1 = support[i + 1];
    r0.noalias() -= x[j0] * Col(a + j0 * lda);
    r1.noalias() -= x[j1] * Col(a + j1 * lda);
    d0 += (cs[j0] + eps) * x[j0] * x[j0];
    d1 += (cs[j1] + eps) * x[j1] * x[j1];
  }
  if (i < k) {
    const int j0 = support[i];
    r0.noalias() -= x[j0] * Col(a + j0 * lda);
    d0 += (cs[j0] + eps) * x[j0] * x[j0];
  }
  Eigen::Map<V6> out(r);
  out = r0 + r1;
  xd2 = d0 + d1;
}

#if MCPC_AVX2
// ---- AVX2 + FMA forms (call only when cpu_has_avx2_fma()) ----------------------------------

/// gram6() with four-lane fused multiply-adds, 6 per column against 24 multiplies and adds.
/// With lo = (c0, c1, c2, c3) and mid = (c2, c3, c4, c5) of a (masked) column c, five
/// accumulators hold lo c_k for k = 0, 1, 2, 4, 5 (rows 0..3 of columns 0, 1, 2, 4, 5 of M; the
/// lanes above the diagonal are not stored) and the sixth (c3, c4, c5, c5) (c3, c4, c4, c5), i.e.
/// (M33, M44, M54, M55): with M(4..5, k) = M(k, 4..5) that is the whole lower triangle. Two sets
/// of accumulators (even and odd columns) halve the dependency chains, which otherwise bound the
/// loop by the FMA latency; 12 accumulators leave the loop its registers (a seventh per set
/// spilled one to the stack). The support flag scales the column by an exact 0 or 1 (no branch;
/// from a table: converting it to double made a false dependency on the register).
MCPC_TARGET_AVX2 inline void gram6_avx2(const double* a, Eigen::Index lda, const unsigned char* p,
                                        int n, double eps, double* m, Eigen::Index ldm) noexcept {
  static constexpr double kFlag[2] = {0.0, 1.0};
  struct Acc {
    __m256d k0, k1, k2, k3, k4, k5;
  };
  auto add = [](Acc& q, const double* c, unsigned char flag) MCPC_TARGET_AVX2 {
    const __m256d w = _mm256_broadcast_sd(&kFlag[flag != 0]);
    const __m256d lo = _mm256_mul_pd(w, _mm256_loadu_pd(c));
    const __m256d mid = _mm256_mul_pd(w, _mm256_loadu_pd(c + 2));
    q.k0 = _mm256_fmadd_pd(lo, _mm256_broadcast_sd(c), q.k0);
    q.k1 = _mm256_fmadd_pd(lo, _mm256_broadcast_sd(c + 1), q.k1);
    q.k2 = _mm256_fmadd_pd(lo, _mm256_broadcast_sd(c + 2), q.k2);
    q.k4 = _mm256_fmadd_pd(lo, _mm256_broadcast_sd(c + 4), q.k4);
    q.k5 = _mm256_fmadd_pd(lo, _mm256_broadcast_sd(c + 5), q.k5);
    // lanes (1, 2, 3, 3) and (1, 2, 2, 3) of mid: (c3, c4, c5, c5) and (c3, c4, c4, c5)
    q.k3 =
        _mm256_fmadd_pd(_mm256_permute4x64_pd(mid, 0xF9), _mm256_permute4x64_pd(mid, 0xE9), q.k3);
  };
  const __m256d z = _mm256_setzero_pd();
  Acc e{z, z, z, z, z, z}, o{z, z, z, z, z, z};
  int j = 0;
  for (; j + 1 < n; j += 2) {
    add(e, a + j * lda, p[j]);
    add(o, a + (j + 1) * lda, p[j + 1]);
  }
  if (j < n) add(e, a + j * lda, p[j]);
  alignas(32) double r[6][4];
  _mm256_store_pd(r[0], _mm256_add_pd(e.k0, o.k0));
  _mm256_store_pd(r[1], _mm256_add_pd(e.k1, o.k1));
  _mm256_store_pd(r[2], _mm256_add_pd(e.k2, o.k2));
  _mm256_store_pd(r[3], _mm256_add_pd(e.k3, o.k3));
  _mm256_store_pd(r[4], _mm256_add_pd(e.k4, o.k4));
  _mm256_store_pd(r[5], _mm256_add_pd(e.k5, o.k5));
  // Columns 0..2: rows k..3 from r[k], rows 4 and 5 from r[4][k] = M(k, 4) and r[5][k].
  for (int k = 0; k < 3; ++k) {
    double* mk = m + k * ldm;
    for (int i = k; i < 4; ++i)
      mk[i] = r[k][i];
    mk[4] = r[4][k];
    mk[5] = r[5][k];
    mk[k] += eps;
  }
  m[3 * ldm + 3] = r[3][0] + eps;
  m[3 * ldm + 4] = r[4][3];
  m[3 * ldm + 5] = r[5][3];
  m[4 * ldm + 4] = r[3][1] + eps;
  m[4 * ldm + 5] = r[3][2];
  m[5 * ldm + 5] = r[3][3] + eps;
}

/// at_times6() two columns at a time: rows 0..3 as one four-lane product, rows 4..5 as a
/// two-lane one, joined by horizontal adds.
MCPC_TARGET_AVX2 inline void at_times6_avx2(const double* a, Eigen::Index lda, int n,
                                            const double* w, double* out) noexcept {
  const __m256d w03 = _mm256_loadu_pd(w);
  const __m128d w45 = _mm_loadu_pd(w + 4);
  int j = 0;
  for (; j + 1 < n; j += 2) {
    const double* c0 = a + j * lda;
    const double* c1 = c0 + lda;
    const __m256d h = _mm256_hadd_pd(_mm256_mul_pd(_mm256_loadu_pd(c0), w03),
                                     _mm256_mul_pd(_mm256_loadu_pd(c1), w03));
    // h = (c0 rows 0+1, c1 rows 0+1, c0 rows 2+3, c1 rows 2+3)
    const __m128d s03 = _mm_add_pd(_mm256_castpd256_pd128(h), _mm256_extractf128_pd(h, 1));
    const __m128d s45 =
        _mm_hadd_pd(_mm_mul_pd(_mm_loadu_pd(c0 + 4), w45), _mm_mul_pd(_mm_loadu_pd(c1 + 4), w45));
    _mm_storeu_pd(out + j, _mm_add_pd(s03, s45));
  }
  if (j < n) at_times6(a + j * lda, lda, 1, w, out + j);
}

/// Squared norms of the n columns of a 6-row A into sq (two columns at a time, like
/// at_times6_avx2), their maximum and minimum (a NaN norm is in neither); returns whether every
/// norm is <= DBL_MAX (false for a NaN or infinite one).
MCPC_TARGET_AVX2 inline bool column_norms6_avx2(const double* a, Eigen::Index lda, int n,
                                                double* sq, double& max2, double& min2) noexcept {
  const __m128d big = _mm_set1_pd(std::numeric_limits<double>::max());
  __m128d vmax = _mm_setzero_pd();
  __m128d vmin = _mm_set1_pd(std::numeric_limits<double>::infinity());
  __m128d bad = _mm_setzero_pd();
  int j = 0;
  for (; j + 1 < n; j += 2) {
    const double* c0 = a + j * lda;
    const double* c1 = c0 + lda;
    const __m256d u0 = _mm256_loadu_pd(c0);
    const __m256d u1 = _mm256_loadu_pd(c1);
    const __m256d h = _mm256_hadd_pd(_mm256_mul_pd(u0, u0), _mm256_mul_pd(u1, u1));
    const __m128d v0 = _mm_loadu_pd(c0 + 4);
    const __m128d v1 = _mm_loadu_pd(c1 + 4);
    const __m128d s = _mm_add_pd(_mm_add_pd(_mm256_castpd256_pd128(h), _mm256_extractf128_pd(h, 1)),
                                 _mm_hadd_pd(_mm_mul_pd(v0, v0), _mm_mul_pd(v1, v1)));
    _mm_storeu_pd(sq + j, s);
    bad = _mm_or_pd(bad, _mm_cmp_pd(s, big, _CMP_NLE_UQ));  // !(s <= DBL_MAX), NaN included
    vmax = _mm_max_pd(s, vmax);                             // the second operand where s is NaN
    vmin = _mm_min_pd(s, vmin);
  }
  alignas(16) double hi[2], lo[2];
  _mm_store_pd(hi, vmax);
  _mm_store_pd(lo, vmin);
  max2 = std::max(hi[0], hi[1]);
  min2 = std::min(lo[0], lo[1]);
  bool ok = _mm_movemask_pd(bad) == 0;
  if (j < n) {
    const double* c = a + j * lda;
    double s = 0.0;
    for (int i = 0; i < 6; ++i)
      s += c[i] * c[i];
    sq[j] = s;
    ok = ok && s <= std::numeric_limits<double>::max();
    max2 = std::max(max2, s);  // NaN: max2 and min2 unchanged
    min2 = std::min(min2, s);
  }
  return ok;
}

namespace avx2 {
// The positions of the set bits of a 4-bit mask, in order (then padding), and their count.
alignas(16) inline constexpr int kCompress[16][4] = {
    {0, 0, 0, 0}, {0, 0, 0, 0}, {1, 0, 0, 0}, {0, 1, 0, 0}, {2, 0, 0, 0}, {0, 2, 0, 0},
    {1, 2, 0, 0}, {0, 1, 2, 0}, {3, 0, 0, 0}, {0, 3, 0, 0}, {1, 3, 0, 0}, {0, 1, 3, 0},
    {2, 3, 0, 0}, {0, 2, 3, 0}, {1, 2, 3, 0}, {0, 1, 2, 3}};
inline constexpr int kBits[16] = {0, 1, 1, 2, 1, 2, 2, 3, 1, 2, 2, 3, 2, 3, 3, 4};

// All bits set in the lanes whose flag p[0..3] is non-zero.
MCPC_TARGET_AVX2 inline __m256d flags4(const unsigned char* p) noexcept {
  int word;
  std::memcpy(&word, p, sizeof word);
  const __m256i wide = _mm256_cvtepu8_epi64(_mm_cvtsi32_si128(word));
  return _mm256_castsi256_pd(_mm256_cmpgt_epi64(wide, _mm256_setzero_si256()));
}
}  // namespace avx2

/// signs_consistent() four columns at a time.
MCPC_TARGET_AVX2 inline bool signs_consistent_avx2(const double* s, const unsigned char* p,
                                                   const double* cs, double tol2, int n) noexcept {
  const __m256d zero = _mm256_setzero_pd();
  const __m256d t = _mm256_set1_pd(tol2);
  __m256d bad = zero;
  int j = 0;
  for (; j + 3 < n; j += 4) {
    const __m256d v = _mm256_loadu_pd(s + j);
    const __m256d mismatch = _mm256_xor_pd(_mm256_cmp_pd(v, zero, _CMP_GT_OQ), avx2::flags4(p + j));
    const __m256d large =
        _mm256_cmp_pd(_mm256_mul_pd(v, v), _mm256_mul_pd(t, _mm256_loadu_pd(cs + j)), _CMP_GT_OQ);
    bad = _mm256_or_pd(bad, _mm256_and_pd(mismatch, large));
  }
  return _mm256_movemask_pd(bad) == 0 && signs_consistent(s + j, p + j, cs + j, tol2, n - j);
}

/// keep_positive() four columns at a time: with the list, the kept lanes' mask picks the positions
/// to store from a table (four indices are written at support + k, k <= j, inside the n entries).
template <bool kList>
MCPC_TARGET_AVX2 MCPC_ALWAYS_INLINE int keep_positive_avx2(const double* s, const unsigned char* p,
                                                           int n, double* x, int* support,
                                                           double& x_max, double& x2) noexcept {
  const __m256d zero = _mm256_setzero_pd();
  __m256d vmax = zero, vsum = zero;
  int k = 0;
  int j = 0;
  for (; j + 3 < n; j += 4) {
    const __m256d v = _mm256_loadu_pd(s + j);
    const __m256d keep = _mm256_and_pd(avx2::flags4(p + j), _mm256_cmp_pd(v, zero, _CMP_GT_OQ));
    const __m256d xv = _mm256_and_pd(v, keep);
    _mm256_storeu_pd(x + j, xv);
    vmax = _mm256_max_pd(xv, vmax);
    vsum = _mm256_fmadd_pd(xv, xv, vsum);
    const int mask = _mm256_movemask_pd(keep);
    if constexpr (kList) {
      const __m128i idx =
          _mm_add_epi32(_mm_set1_epi32(j),
                        _mm_load_si128(reinterpret_cast<const __m128i*>(avx2::kCompress[mask])));
      _mm_storeu_si128(reinterpret_cast<__m128i*>(support + k), idx);
    }
    k += avx2::kBits[mask];
  }
  alignas(32) double hm[4], hs[4];
  _mm256_store_pd(hm, vmax);
  _mm256_store_pd(hs, vsum);
  double tail_max = 0.0, tail2 = 0.0;
  const int kt = keep_positive<kList>(s + j, p + j, n - j, x + j, kList ? support + k : nullptr,
                                      tail_max, tail2);
  if constexpr (kList) {
    for (int i = 0; i < kt; ++i)
      support[k + i] += j;
  }
  x_max = std::max(std::max(std::max(hm[0], hm[1]), std::max(hm[2], hm[3])), tail_max);
  x2 = (hs[0] + hs[1]) + (hs[2] + hs[3]) + tail2;
  return k + kt;
}

/// compact_support() four columns at a time.
MCPC_TARGET_AVX2 inline int compact_support_avx2(const double* s, const unsigned char* p, int n,
                                                 double* x, int* support, double& x_max,
                                                 double& x2) noexcept {
  return keep_positive_avx2<true>(s, p, n, x, support, x_max, x2);
}

/// positive_part() four columns at a time.
MCPC_TARGET_AVX2 inline int positive_part_avx2(const double* s, const unsigned char* p, int n,
                                               double* x, double& x_max, double& x2) noexcept {
  return keep_positive_avx2<false>(s, p, n, x, nullptr, x_max, x2);
}

/// positive_flags() four entries at a time (the four flag bytes from a table).
MCPC_TARGET_AVX2 inline int positive_flags_avx2(const double* x, int n, unsigned char* p) noexcept {
  // Byte i of kBytes[mask] is bit i of mask (little-endian store of four 0/1 bytes).
  static constexpr std::uint32_t kBytes[16] = {0x00000000u, 0x00000001u, 0x00000100u, 0x00000101u,
                                               0x00010000u, 0x00010001u, 0x00010100u, 0x00010101u,
                                               0x01000000u, 0x01000001u, 0x01000100u, 0x01000101u,
                                               0x01010000u, 0x01010001u, 0x01010100u, 0x01010101u};
  const __m256d zero = _mm256_setzero_pd();
  int count = 0;
  int j = 0;
  for (; j + 3 < n; j += 4) {
    const int mask = _mm256_movemask_pd(_mm256_cmp_pd(_mm256_loadu_pd(x + j), zero, _CMP_GT_OQ));
    std::memcpy(p + j, &kBytes[mask], 4);
    count += avx2::kBits[mask];
  }
  return count + positive_flags(x + j, n - j, p + j);
}

/// support_residual6() with fused multiply-adds (rows 0..3 four-lane, 4..5 two-lane).
MCPC_TARGET_AVX2 inline void support_residual6_avx2(const double* a, Eigen::Index lda,
                                                    const int* support, int k, const double* x,
                                                    const double* cs, double eps, const double* b,
                                                    double* r, double& xd2) noexcept {
  __m256d lo0 = _mm256_loadu_pd(b), lo1 = _mm256_setzero_pd();
  __m128d hi0 = _mm_loadu_pd(b + 4), hi1 = _mm_setzero_pd();
  double d0 = 0.0, d1 = 0.0;
  int i = 0;
  for (; i + 1 < k; i += 2) {
    const int j0 = support[i];
    const int j1 = support[i + 1];
    const double* c0 = a + j0 * lda;
    const double* c1 = a + j1 * lda;
    const double x0 = x[j0], x1 = x[j1];
    lo0 = _mm256_fnmadd_pd(_mm256_set1_pd(x0), _mm256_loadu_pd(c0), lo0);
    lo1 = _mm256_fnmadd_pd(_mm256_set1_pd(x1), _mm256_loadu_pd(c1), lo1);
    hi0 = _mm_fnmadd_pd(_mm_set1_pd(x0), _mm_loadu_pd(c0 + 4), hi0);
    hi1 = _mm_fnmadd_pd(_mm_set1_pd(x1), _mm_loadu_pd(c1 + 4), hi1);
    d0 += (cs[j0] + eps) * x0 * x0;
    d1 += (cs[j1] + eps) * x1 * x1;
  }
  if (i < k) {
    const int j0 = support[i];
    const double* c0 = a + j0 * lda;
    const double x0 = x[j0];
    lo0 = _mm256_fnmadd_pd(_mm256_set1_pd(x0), _mm256_loadu_pd(c0), lo0);
    hi0 = _mm_fnmadd_pd(_mm_set1_pd(x0), _mm_loadu_pd(c0 + 4), hi0);
    d0 += (cs[j0] + eps) * x0 * x0;
  }
  _mm256_storeu_pd(r, _mm256_add_pd(lo0, lo1));
  _mm_storeu_pd(r + 4, _mm_add_pd(hi0, hi1));
  xd2 = d0 + d1;
}
#endif

}  // namespace mcpc::contact::detail
