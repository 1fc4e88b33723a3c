// Binary compatibility of mcpc's types across compiler flags (-march=native, -mavx2, ...).
//
// Eigen's fixed-size types (Vector6d, Matrix6d, ...) are aligned to EIGEN_MAX_STATIC_ALIGN_BYTES
// and its heap blocks to EIGEN_MAX_ALIGN_BYTES, and both default to what the instruction set
// allows: 16 bytes with SSE2, 32 with AVX, 64 with AVX-512. A struct holding Eigen members then has
// another size and layout in a translation unit built with -mavx2 than in the compiled part of
// mcpc, and a heap block allocated with one alignment rule is freed with the other: consumers
// built with -march=native crashed in free() (issue "defects", item 1).
//
// mcpc therefore fixes two things everywhere, as PUBLIC compile definitions of its CMake targets,
// and this header (included by every public mcpc header before Eigen) defines them when the build
// system did not and refuses to compile when Eigen was already configured otherwise:
// - EIGEN_MAX_ALIGN_BYTES=16: fixed-size members are 16-byte aligned whatever the instruction
//   set, so every struct has one size and layout (Eigen still vectorizes with AVX where the
//   consumer enables it, with unaligned loads of the wider packets);
// - EIGEN_MALLOC_ALREADY_ALIGNED=0: every translation unit allocates Eigen's heap blocks with
//   Eigen's own aligned allocator, which stores the block's malloc pointer in front of it, so a
//   block allocated with one alignment (16 bytes in the library) is freed correctly by code
//   compiled for another (64 bytes with AVX-512). Eigen 3.4 aligns heap blocks to the larger of
//   the instruction set's ideal alignment and EIGEN_MAX_ALIGN_BYTES, and uses plain malloc/free
//   only when that is 16: without this definition a library built for SSE2 frees with free()
//   what an AVX consumer allocated with the offset allocator, and the other way round (the
//   -march=native crash of ~Controller). Cost: up to one alignment's worth of bytes per block.
//
// Every translation unit of a program that passes Eigen objects to or from mcpc must see the same
// definition; targets linking mcpc::mcpc (or mcpc::core) get it automatically.
#pragma once

#ifndef EIGEN_MAX_ALIGN_BYTES
#define EIGEN_MAX_ALIGN_BYTES 16
#endif
#ifndef EIGEN_MALLOC_ALREADY_ALIGNED
#define EIGEN_MALLOC_ALREADY_ALIGNED 0
#endif

#include <Eigen/Core>

/// The alignment bound [bytes] mcpc's compiled code and headers agree on.
#define MCPC_EIGEN_MAX_ALIGN_BYTES 16

#if EIGEN_MAX_ALIGN_BYTES != MCPC_EIGEN_MAX_ALIGN_BYTES ||        \
    EIGEN_MAX_STATIC_ALIGN_BYTES != MCPC_EIGEN_MAX_ALIGN_BYTES || \
    EIGEN_MALLOC_ALREADY_ALIGNED != 0
#error \
    "mcpc needs -DEIGEN_MAX_ALIGN_BYTES=16 -DEIGEN_MALLOC_ALREADY_ALIGNED=0 in every translation unit that includes it (Eigen was configured otherwise, e.g. by -march=native, EIGEN_DONT_ALIGN or an earlier #include of Eigen): link the CMake target mcpc::mcpc, or add both definitions"
#endif
