// Second translation unit of test_header_only: the umbrella header again, and the planner.
#include "mcpc/mcpc.hpp"

// The old paths of moved headers forward to the new ones for one release.
#include "mcpc/abi.hpp"
#include "mcpc/controller.hpp"
#include "mcpc/mujoco/sensor_noise.hpp"
#include "mcpc/robot/pose.hpp"
#include "mcpc/sim/motion_input.hpp"
#include "mcpc/version.hpp"
#include "mcpc/whole_body_controller.hpp"

#ifndef MCPC_HEADER_ONLY
#error "test_header_only must build the core header-only"
#endif

namespace mcpc::test {
/// CoM x [m] after `steps` planner cycles toward a reference 0.1 m ahead of the start.
double planned_com_x(int steps) {
  CentroidalPlanner planner;
  CentroidalPlanState start;
  start.com = {0.0, 0.0, 0.95};
  planner.reset(start);
  CentroidalReference ref;
  ref.com = {0.1, 0.0, 0.95};
  PlannerOutput out;
  for (int k = 0; k < steps; ++k) {
    while (planner.needs_reference())
      planner.push_reference(ref);
    out = planner.update();
  }
  return out.planned.com.x();
}
}  // namespace mcpc::test
