// The preview planner's Riccati solve (3 states, 1 input), compiled once into
// mcpc::core_compiled with MCPC_SEPARATE_COMPILATION (dare.hpp declares it extern there).
// Instantiating solve_dare<3, 1> cost about 25 s of g++ time per translation unit while its
// checks used Eigen's eigenvalue, SVD and LU solvers; on plain arrays (math/detail/small_dense.hpp)
// it costs under a second, which header-only mode (mcpc::core) pays where it is used.
#pragma once

#include "mcpc/math/dare.hpp"

#ifdef MCPC_SEPARATE_COMPILATION
namespace mcpc {
template DareResult<3> solve_dare<3, 1>(const Eigen::Matrix<double, 3, 3>&,
                                        const Eigen::Matrix<double, 3, 1>&,
                                        const Eigen::Matrix<double, 3, 3>&,
                                        const Eigen::Matrix<double, 1, 1>&,
                                        const DareOptions&) noexcept;
}  // namespace mcpc
#endif
