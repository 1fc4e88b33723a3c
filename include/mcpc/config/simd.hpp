// Run-time choice of AVX2 + FMA kernels. The library is compiled for the baseline instruction
// set of its target; on x86-64 (GCC or Clang) a few hot kernels also have an AVX2 + FMA form,
// compiled for that target alone through a function attribute (MCPC_TARGET_AVX2) and called only
// when cpu_has_avx2_fma() says the CPU can run it. So one build runs on every x86-64 CPU and is
// fast on the ones that have AVX2, whatever -march the integrator builds with.
// -DMCPC_NO_SIMD_DISPATCH compiles the portable forms only.
#pragma once

#include "mcpc/config/inline.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && \
    !defined(MCPC_NO_SIMD_DISPATCH)
#define MCPC_AVX2 1
#include <immintrin.h>
#define MCPC_TARGET_AVX2 __attribute__((target("avx2,fma")))
#else
#define MCPC_AVX2 0
#define MCPC_TARGET_AVX2
#endif

namespace mcpc::detail {

/// Whether the AVX2 + FMA kernels can run here: an x86-64 CPU with both, and an operating system
/// that saves the AVX registers (the compiler's CPU check tests both). Computed once.
inline bool cpu_has_avx2_fma() noexcept {
#if MCPC_AVX2
  static const bool ok = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return ok;
#else
  return false;
#endif
}

#if MCPC_AVX2
namespace avx2 {
// Four consecutive doubles: all four, or the first r (1..3) through a lane mask (masked lanes
// are neither read nor written, so an array needs no padding past its end). Functors, so that
// one loop body written as a generic lambda serves the full blocks and the tail.
alignas(32) inline constexpr long long kHeadMask[4][4] = {
    {0, 0, 0, 0}, {-1, 0, 0, 0}, {-1, -1, 0, 0}, {-1, -1, -1, 0}};
/// The mask of the first r lanes (r = 1..3).
MCPC_TARGET_AVX2 inline __m256i head_mask(int r) noexcept {
  return _mm256_load_si256(reinterpret_cast<const __m256i*>(kHeadMask[r]));
}
struct Load4 {
  MCPC_TARGET_AVX2 __m256d operator()(const double* q) const noexcept { return _mm256_loadu_pd(q); }
};
struct LoadHead {
  __m256i mask;
  MCPC_TARGET_AVX2 __m256d operator()(const double* q) const noexcept {
    return _mm256_maskload_pd(q, mask);
  }
};
struct Store4 {
  MCPC_TARGET_AVX2 void operator()(double* q, __m256d v) const noexcept { _mm256_storeu_pd(q, v); }
};
struct StoreHead {
  __m256i mask;
  MCPC_TARGET_AVX2 void operator()(double* q, __m256d v) const noexcept {
    _mm256_maskstore_pd(q, mask, v);
  }
};
}  // namespace avx2
#endif

}  // namespace mcpc::detail
