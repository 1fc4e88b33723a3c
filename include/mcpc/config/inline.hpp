// How the real-time core is compiled: header-only (the default) or separately.
//
// The core's definitions live in include/mcpc/**/detail/*_impl.hpp. By default every public
// header includes its impl at its end and MCPC_INLINE is `inline`, so the core needs no library:
// include the headers and link Eigen (CMake target mcpc::core).
//
// With MCPC_SEPARATE_COMPILATION defined, the public headers declare only, MCPC_INLINE is empty,
// and one translation unit per impl header compiles the definitions: the library
// mcpc::core_compiled (libmcpc_core_compiled.a). The compiled components mcpc::io, mcpc::sim and
// mcpc::mujoco, and so mcpc::mcpc, link it and pass the definition on to their users: a program
// using them has the core compiled once, not analysed and compiled again in each of its files.
// Only a program that links mcpc::core alone is header-only. Every file of a program must be in
// the same mode (the CMake targets see to it; by hand, -DMCPC_SEPARATE_COMPILATION everywhere
// and -lmcpc_core_compiled, as `pkg-config --cflags --libs mcpc` gives).
//
// Cost of header-only: a file that includes the umbrella header analyses the whole core (about
// 2.5 CPU minutes with -fsyntax-only on the shared 2-core development machine, more with -O3
// code for the solver and the controller); include only the headers a file needs.
//
// The helpers of the impl headers are in <namespace>::detail, which a using-directive makes
// visible in their namespace (the function bodies call them unqualified). A consumer's own
// unqualified function of the same name and signature, after `using namespace mcpc`, can then be
// ambiguous: qualify the call.
#pragma once

// MCPC_COLD marks the parameter checks and their messages, which run once at construction: the
// compiler optimizes them for size, which in a header-only unit is less code to generate.
#if defined(__GNUC__) || defined(__clang__)
#define MCPC_COLD __attribute__((cold))
#else
#define MCPC_COLD
#endif

// MCPC_NOINLINE keeps a function out of its callers (the kernels chosen at run time, the
// parameter checks' throwers); MCPC_ALWAYS_INLINE puts one into each caller, an
// MCPC_TARGET_AVX2 one included: a loop written once is then compiled for both instruction
// sets (the AVX2 caller's copy contracts products and sums into fused multiply-adds).
#if defined(__GNUC__) || defined(__clang__)
#define MCPC_NOINLINE __attribute__((noinline))
#define MCPC_ALWAYS_INLINE __attribute__((always_inline)) inline
#else
#define MCPC_NOINLINE
#define MCPC_ALWAYS_INLINE inline
#endif

#ifdef MCPC_SEPARATE_COMPILATION
#define MCPC_INLINE
#else
#define MCPC_INLINE inline
#define MCPC_HEADER_ONLY 1
#endif
