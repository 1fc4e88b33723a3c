// Built by consumer_pkg_config with nothing but `pkg-config --cflags --libs mcpc-core` (no CMake,
// no library): distributes the weight of 105 kg over two soles with the contact wrench solver
// and checks the split. It leaves out the preview planner on purpose: the planner's Riccati
// set-up (Eigen's eigenvalue solver) is what makes a core translation unit cost about 100 s
// with gcc 12, and consumer_core already builds the whole pipeline header-only.
#include <cmath>
#include <cstdio>
#include <mcpc/config/version.hpp>
#include <mcpc/contact/contact_set.hpp>
#include <mcpc/contact/wrench_distribution.hpp>

int main() {
  mcpc::contact::ContactSet contacts(2);
  for (const double y : {-0.1, 0.1}) {
    mcpc::contact::SurfaceContactParams p;
    p.limb = y < 0.0 ? 1 : 0;
    p.vertices = {{-0.1, -0.07, 0}, {0.14, -0.07, 0}, {0.14, 0.07, 0}, {-0.1, 0.07, 0}};
    auto c = mcpc::contact::Contact::surface(p);
    c.set_pose(mcpc::Matrix3d::Identity(), {0.0, y, 0.0});
    contacts.add(c);
  }
  mcpc::Vector6d weight = mcpc::Vector6d::Zero();
  weight(2) = 105.0 * mcpc::kGravity;
  mcpc::contact::ContactWrenchSolver solver;
  const auto& w = solver.solve(contacts, weight, mcpc::Vector3d(0.0, 0.0, 0.95));
  // CoM over the middle of two equal soles: each carries half the weight (the solver's residual
  // is below 1e-6 of the weight here, docs/contact.md).
  const double half = 0.5 * weight(2);
  const bool ok = w.status == mcpc::contact::WrenchStatus::kConverged &&
                  std::abs(w.resultant(2) - weight(2)) < 1e-6 * weight(2) &&
                  std::abs(w.contacts[0].world(2) - half) < 1e-3 * half &&
                  std::abs(w.contacts[1].world(2) - half) < 1e-3 * half;
  std::printf("consumer (pkg-config core): mcpc %s, soles %.2f / %.2f N of %.2f N: %s\n",
              mcpc::version(), w.contacts[0].world(2), w.contacts[1].world(2), weight(2),
              ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
