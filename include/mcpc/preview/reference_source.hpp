// The interfaces through which the controllers pull the planner's horizon samples, or the plan
// itself from a planner that replaces the preview planner.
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

/// A planner in place of the preview planner (Controller::update with a plan source): each
/// control period it plans from the desired state r^d at time t [s] to t + dt. The constrained
/// MPC of Sec. V-G implements it (control/mpc_planner.hpp).
class CentroidalPlanSource {
 public:
  virtual ~CentroidalPlanSource() = default;
  /// The plan over [t, t + dt] from r^d `desired` at t: time t + dt, the planned state r^p at
  /// it, the resultant wrench w-bar^p and the contact wrench w^p of the period (moment about
  /// r^p's CoM, as PlannerOutput says). Must be noexcept and allocation-free to keep update() so.
  virtual PlannerOutput plan(double t, double dt, const CentroidalPlanState& desired) noexcept = 0;
};

}  // namespace mcpc
