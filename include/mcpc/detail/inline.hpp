// How the real-time core is compiled: header-only (the default) or separately.
//
// The core's definitions live in include/mcpc/**/detail/*_impl.hpp. By default every public
// header includes its impl at its end and MCPC_INLINE is `inline`, so the core needs no library:
// include the headers and link Eigen (CMake target mcpc::core).
//
// With MCPC_SEPARATE_COMPILATION defined, the public headers declare only, MCPC_INLINE is empty,
// and one translation unit per impl header compiles the definitions (the build tree's
// mcpc_core_compiled, which the tests, benchmarks, examples and tools link so that the core is
// compiled once rather than in every test file).
//
// Cost: a translation unit that includes the umbrella header analyses the whole core (about
// 2.5 CPU minutes here with -fsyntax-only, more with -O3 code for the solver and the controller).
// An integrator with many such files can do as the build tree does: define
// MCPC_SEPARATE_COMPILATION in every file and compile each detail/*_impl.hpp once (a .cpp that
// includes it). The build tree links that with mcpc_io, mcpc_sim and mcpc_mujoco, which are
// compiled header-only like the installed ones: their weak (inline) copies of core functions
// yield to the strong definitions at link time (ELF); both are the same code from the same
// headers and flags. Built with other flags, keep to one mode.
//
// The helpers of the impl headers are in <namespace>::detail, which a using-directive makes
// visible in their namespace (the function bodies call them unqualified). A consumer's own
// unqualified function of the same name and signature, after `using namespace mcpc`, can then be
// ambiguous: qualify the call.
#pragma once

#ifdef MCPC_SEPARATE_COMPILATION
#define MCPC_INLINE
#else
#define MCPC_INLINE inline
#define MCPC_HEADER_ONLY 1
#endif
