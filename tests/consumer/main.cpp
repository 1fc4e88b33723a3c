// A downstream program built against the installed package: plans a CoM step with the preview
// planner and distributes the weight over one sole, then checks the results.
#include <cmath>
#include <cstdio>
#include <mcpc/mcpc.hpp>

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
    out = planner.step();
  }
  mcpc::contact::SurfaceContactParams sole;
  sole.vertices = {{-0.1, -0.07, 0}, {0.14, -0.07, 0}, {0.14, 0.07, 0}, {-0.1, 0.07, 0}};
  mcpc::contact::ContactSet contacts(2);
  contacts.add(mcpc::contact::Contact::surface(sole));
  mcpc::contact::ContactWrenchSolver solver;
  const auto& w = solver.solve(contacts, out.contact_wrench, out.planned.com);
  const bool ok = std::abs(out.planned.com.x() - 0.1) < 1e-4 &&
                  w.status == mcpc::contact::WrenchStatus::kConverged &&
                  std::abs(w.resultant(2) - 105.0 * mcpc::kGravity) < 1.0;
  std::printf("consumer: mcpc %s, CoM x %.5f m, support force %.1f N: %s\n", mcpc::version(),
              out.planned.com.x(), w.resultant(2), ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
