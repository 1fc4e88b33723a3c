// The interface through which the controllers pull the planner's horizon samples.
#pragma once

#include "mcpc/config/abi.hpp"

#include "mcpc/preview/centroidal_planner.hpp"

namespace mcpc {

/// Where the planner's horizon samples come from (the motion layer implements it).
class CentroidalReferenceSource {
 public:
  virtual ~CentroidalReferenceSource() = default;
  /// The reference at time t [s]; called for every newly visible horizon sample. Must be
  /// noexcept and allocation-free to keep update() so.
  virtual CentroidalReference reference(double t) const noexcept = 0;
};

}  // namespace mcpc
