// How the real-time core is compiled: header-only (the default) or separately.
//
// The core's definitions live in include/mcpc/**/detail/*_impl.hpp. By default every public
// header includes its impl at its end and MCPC_INLINE is `inline`, so the core needs no library:
// include the headers and link Eigen (CMake target mcpc::core).
//
// With MCPC_SEPARATE_COMPILATION defined, the public headers declare only, MCPC_INLINE is empty,
// and one translation unit per impl header compiles the definitions (the build tree's
// mcpc_core_compiled, which the tests, benchmarks, examples and tools link so that the core is
// compiled once rather than in every test file). Every translation unit of a program must agree:
// mixing the two modes in one program is not supported.
#pragma once

#ifdef MCPC_SEPARATE_COMPILATION
#define MCPC_INLINE
#else
#define MCPC_INLINE inline
#define MCPC_HEADER_ONLY 1
#endif
