// The preview planner's Riccati solve (3 states, 1 input), compiled once into
// mcpc::core_compiled with MCPC_SEPARATE_COMPILATION (dare.hpp declares it extern there).
// Instantiating solve_dare<3, 1> costs about 25 s of g++ time per translation unit (Eigen's
// eigenvalue, SVD and LU solvers for the checks); every file that built a planner or a preview
// controller paid it again. Header-only mode (mcpc::core) instantiates it where it is used.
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
