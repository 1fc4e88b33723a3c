// One-file consumer of the header-only core (mcpc::core, Eigen alone), as an integrator writes
// it: plans a CoM step with the preview planner, projects the planned wrench on a sole and runs
// the whole Controller pipeline. With MCPC_BUDGET_WHOLE_BODY it also builds and runs a
// WholeBodyController (sensor readings in, joint commands out) on a model the caller passes in.
// tests/compile_budget/CMakeLists.txt compiles it header-only at -O2 and fails when the compiler
// takes more CPU time or memory than the budget there (see docs/performance.md, "Compile time").
#include <cmath>
#include <cstdio>
#include <mcpc/contact/contact_set.hpp>
#include <mcpc/contact/wrench_distribution.hpp>
#include <mcpc/control/controller.hpp>
#include <mcpc/preview/centroidal_planner.hpp>
#ifdef MCPC_BUDGET_WHOLE_BODY
#include <mcpc/control/whole_body_controller.hpp>
#endif

#ifndef MCPC_HEADER_ONLY
#error "the compile budget is for the header-only core"
#endif

namespace {
class Hold final : public mcpc::CentroidalReferenceSource {
 public:
  mcpc::CentroidalReference reference(double) const noexcept override {
    mcpc::CentroidalReference r;
    r.com = {0.02, 0.0, 0.95};
    return r;
  }
};

mcpc::contact::Contact sole(int limb, double y) {
  mcpc::contact::SurfaceContactParams p;
  p.limb = limb;
  p.vertices = {{-0.1, -0.07, 0}, {0.14, -0.07, 0}, {0.14, 0.07, 0}, {-0.1, 0.07, 0}};
  auto c = mcpc::contact::Contact::surface(p);
  c.set_pose(mcpc::Matrix3d::Identity(), {0.0, y, 0.0});
  return c;
}
}  // namespace

#ifdef MCPC_BUDGET_WHOLE_BODY
/// Runs the whole-body controller for `cycles` periods on `model` with `sensors`; not called here
/// (the budget is about compiling it), declared for a caller with a model.
int run_whole_body(const mcpc::robot::RobotModel& model, const mcpc::HalLayout& layout,
                   const mcpc::SensorReadings& sensors, int cycles) {
  mcpc::WholeBodyController wbc(model, layout);
  mcpc::contact::ContactSet feet(4);
  feet.add(sole(mcpc::to_index(mcpc::Limb::kLeftFoot), 0.1));
  feet.add(sole(mcpc::to_index(mcpc::Limb::kRightFoot), -0.1));
  mcpc::WholeBodyInput in;
  in.contacts = &feet;
  const Hold hold;
  if (!wbc.reset(sensors, in, 0.0, hold)) return -1;
  int ok = 0;
  for (int k = 0; k < cycles; ++k) {
    ok += wbc.update(sensors, in, hold).status == mcpc::WholeBodyStatus::kOk ? 1 : 0;
  }
  return ok;
}
#endif

int main() {
  mcpc::CentroidalPlanner planner;
  mcpc::CentroidalPlanState start;
  start.com = {0.0, 0.0, 0.95};
  planner.reset(start);
  mcpc::CentroidalReference ref;
  ref.com = {0.1, 0.0, 0.95};
  mcpc::PlannerOutput out;
  for (int k = 0; k < 4000; ++k) {
    while (planner.needs_reference())
      planner.push_reference(ref);
    out = planner.update();
  }
  mcpc::contact::ContactSet one(2);
  one.add(sole(mcpc::to_index(mcpc::Limb::kLeftFoot), 0.0));
  mcpc::contact::ContactWrenchSolver projector;
  const auto& w = projector.solve(one, out.contact_wrench, out.planned.com);
  bool ok = std::abs(out.planned.com.x() - 0.1) < 1e-4 &&
            w.status == mcpc::contact::WrenchStatus::kConverged;

  mcpc::Controller controller;
  mcpc::contact::ContactSet feet(4);
  feet.add(sole(mcpc::to_index(mcpc::Limb::kLeftFoot), 0.1));
  feet.add(sole(mcpc::to_index(mcpc::Limb::kRightFoot), -0.1));
  const mcpc::Vector3d zero = mcpc::Vector3d::Zero();
  const auto init = mcpc::CentroidalState::from_euler({0.0, 0.0, 0.95}, zero, zero, zero);
  controller.reset(init);
  mcpc::ControllerInput in;
  in.contacts = &feet;
  in.actual = init;
  const Hold hold;
  for (int k = 0; k < 1000; ++k)
    in.actual = controller.update(in, hold).desired;
  ok = ok && controller.output().status == mcpc::ControllerStatus::kOk &&
       std::abs(controller.output().desired.com.x() - 0.02) < 1e-3;
  std::printf("compile-budget consumer: %s\n", ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
