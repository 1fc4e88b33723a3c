// Run-time choice of AVX2 + FMA kernels. The library is compiled for the baseline instruction
// set of its target; on x86-64 (GCC or Clang) a few hot kernels also have an AVX2 + FMA form,
// compiled for that target alone through a function attribute (MCPC_TARGET_AVX2) and called only
// when cpu_has_avx2_fma() says the CPU can run it. So one build runs on every x86-64 CPU and is
// fast on the ones that have AVX2, whatever -march the integrator builds with.
// -DMCPC_NO_SIMD_DISPATCH compiles the portable forms only.
#pragma once

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && \
    !defined(MCPC_NO_SIMD_DISPATCH)
#define MCPC_AVX2 1
#include <immintrin.h>
#define MCPC_TARGET_AVX2 __attribute__((target("avx2,fma")))
#else
#define MCPC_AVX2 0
#define MCPC_TARGET_AVX2
#endif

#if defined(__GNUC__) || defined(__clang__)
#define MCPC_NOINLINE __attribute__((noinline))
// Inlined into each caller, an MCPC_TARGET_AVX2 one included: a loop written once is then
// compiled for both instruction sets (the AVX2 caller's copy contracts products and sums into
// fused multiply-adds).
#define MCPC_ALWAYS_INLINE __attribute__((always_inline)) inline
#else
#define MCPC_NOINLINE
#define MCPC_ALWAYS_INLINE inline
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

}  // namespace mcpc::detail
