// One control update() of the whole pipeline for the paper's contact sets (A), (B), (C)
// (Table IV: 124 / 186 / 409 us on an i7-9750H; target here: (C) <= 10 us median).
#include <benchmark/benchmark.h>

#include "../contact/paper_contact_sets.hpp"
#include "mcpc/control/controller.hpp"

namespace {

class SteppingReference final : public mcpc::CentroidalReferenceSource {
 public:
  explicit SteppingReference(const mcpc::Vector3d& com) : com_(com) {}
  // The CoM reference moves by 2 cm every 0.8 s, so the plan keeps moving.
  mcpc::CentroidalReference reference(double t) const noexcept override {
    mcpc::CentroidalReference r;
    r.com = com_ + mcpc::Vector3d(0.02 * (static_cast<long>(t / 0.8) % 2), 0.0, 0.0);
    return r;
  }

 private:
  mcpc::Vector3d com_;
};

void controller_update(benchmark::State& state, const mcpc::contact::scenes::PaperScene& scene) {
  mcpc::Controller controller;
  const mcpc::CentroidalState init = mcpc::CentroidalState::from_euler(
      scene.com, mcpc::Vector3d::Zero(), mcpc::Vector3d::Zero(), mcpc::Vector3d::Zero());
  controller.reset(init);
  const SteppingReference ref(scene.com);
  mcpc::ControllerInput in;
  in.contacts = &scene.contacts;
  for (int i = 0; i < scene.contacts.size(); ++i) {
    const auto& c = scene.contacts[i];
    auto& li = in.limbs[static_cast<std::size_t>(c.limb())];
    li.desired_position = c.position();
    li.desired_rotation = c.rotation();
  }
  double stages[4] = {0, 0, 0, 0};
  for (auto _ : state) {
    // The "actual" state follows the desired one with a small offset, as a stabilized robot does.
    in.actual = controller.output().desired;
    in.actual.com.x() += 0.002;
    const mcpc::ControllerOutput& out = controller.update(in, ref);
    benchmark::DoNotOptimize(out.desired.com);
    stages[0] += out.times.reference;
    stages[1] += out.times.preview;
    stages[2] += out.times.projection;
    stages[3] += out.times.distribution;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["reference_us"] = stages[0] / n;
  state.counters["preview_us"] = stages[1] / n;
  state.counters["projection_us"] = stages[2] / n;
  state.counters["distribution_us"] = stages[3] / n;
}

void BM_ControllerUpdateA(benchmark::State& s) {
  controller_update(s, mcpc::contact::scenes::scene_a());
}
void BM_ControllerUpdateB(benchmark::State& s) {
  controller_update(s, mcpc::contact::scenes::scene_b());
}
void BM_ControllerUpdateC(benchmark::State& s) {
  controller_update(s, mcpc::contact::scenes::scene_c());
}
BENCHMARK(BM_ControllerUpdateA);
BENCHMARK(BM_ControllerUpdateB);
BENCHMARK(BM_ControllerUpdateC);

}  // namespace
