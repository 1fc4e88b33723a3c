// A downstream program built against the installed package with the real-time core alone
// (mcpc::core: headers and Eigen, no library): plans a CoM step with the preview planner,
// distributes the weight over one sole, and runs the whole Controller for a while, then checks
// the results. ctest builds it three ways (check.cmake): default flags, -march=native
// (AVX-512 here: Eigen's default alignment would be 64 bytes instead of the library's 16) and
// -mavx2 with AddressSanitizer, so a layout or allocator mismatch between the consumer's inline
// code and the compiled components shows up as a crash or an ASan report.
#include <cmath>
#include <cstdio>
#include <mcpc/config/version.hpp>
#include <mcpc/contact/contact_set.hpp>
#include <mcpc/contact/wrench_distribution.hpp>
#include <mcpc/control/controller.hpp>
#include <mcpc/preview/centroidal_planner.hpp>
#include <memory>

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
  mcpc::contact::SurfaceContactParams one_sole;
  one_sole.vertices = {{-0.1, -0.07, 0}, {0.14, -0.07, 0}, {0.14, 0.07, 0}, {-0.1, 0.07, 0}};
  mcpc::contact::ContactSet contacts(2);
  contacts.add(mcpc::contact::Contact::surface(one_sole));
  mcpc::contact::ContactWrenchSolver solver;
  const auto& w = solver.solve(contacts, out.contact_wrench, out.planned.com);
  bool ok = std::abs(out.planned.com.x() - 0.1) < 1e-4 &&
            w.status == mcpc::contact::WrenchStatus::kConverged &&
            std::abs(w.resultant(2) - 105.0 * mcpc::kGravity) < 1.0;
  std::printf("consumer: mcpc %s, CoM x %.5f m, support force %.1f N: %s\n", mcpc::version(),
              out.planned.com.x(), w.resultant(2), ok ? "ok" : "FAILED");

  // The whole pipeline, on the heap and on the stack, standing on two feet (the ideal "actual"
  // state is the desired one): every inline destructor of the library's types runs here.
  {
    auto heap = std::make_unique<mcpc::Controller>();
    mcpc::Controller controller;
    mcpc::contact::ContactSet feet(4);
    feet.add(sole(mcpc::to_index(mcpc::Limb::kLeftFoot), 0.1));
    feet.add(sole(mcpc::to_index(mcpc::Limb::kRightFoot), -0.1));
    const mcpc::Vector3d zero = mcpc::Vector3d::Zero();
    const auto init = mcpc::CentroidalState::from_euler({0.0, 0.0, 0.95}, zero, zero, zero);
    controller.reset(init);
    heap->reset(init);
    mcpc::ControllerInput in;
    in.contacts = &feet;
    in.actual = init;
    const Hold hold;
    for (int k = 0; k < 1000; ++k) {
      const mcpc::ControllerOutput& o = controller.update(in, hold);
      heap->update(in, hold);
      in.actual = o.desired;
    }
    const mcpc::ControllerOutput& o = controller.output();
    const double fz = o.limbs[0].desired_wrench_world(2) + o.limbs[1].desired_wrench_world(2);
    const bool pipeline_ok = o.status == mcpc::ControllerStatus::kOk &&
                             std::abs(o.desired.com.x() - 0.02) < 1e-3 &&
                             std::abs(fz - 105.0 * mcpc::kGravity) < 5.0;
    std::printf("consumer: controller %s, CoM x %.4f m, feet %.1f N: %s\n",
                mcpc::to_string(o.status), o.desired.com.x(), fz, pipeline_ok ? "ok" : "FAILED");
    ok = ok && pipeline_ok;
  }
  return ok ? 0 : 1;
}
