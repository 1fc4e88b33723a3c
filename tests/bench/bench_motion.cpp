// Motion-layer benchmarks: the per-cycle queries the controller makes (one reference sample per
// cycle on average, the contact set, the limb targets) and loading a motion file.
#include <benchmark/benchmark.h>

#include <string>

#include "mcpc/motion/motion_file.hpp"

namespace {

using namespace mcpc::motion;

std::string path(const char* name) {
  return std::string(MCPC_SOURCE_DIR) + "/examples/motions/" + name + ".yaml";
}

// One reference sample (the planner's 2 ms cycle pushes 0.4 of one on average).
void BM_ReferenceSample(benchmark::State& state) {
  const Motion m = load_motion_file(path("handrail_stairs"));
  const ReferenceTimeline tl = m.make_timeline();
  double t = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(tl.sample(t));
    t += 0.005;
    if (t > 13.0) t = 0.0;
  }
}
BENCHMARK(BM_ReferenceSample);

// The whole per-cycle motion query: contact set plus the four limb targets.
void BM_ContactSetAndLimbTargets(benchmark::State& state) {
  const Motion m = load_motion_file(path("handrail_stairs"));
  double t = 0.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(m.sequence.contacts_at(t));
    for (int l = 0; l < 4; ++l)
      benchmark::DoNotOptimize(m.sequence.limb_target(l, t));
    t += 0.002;
    if (t > 12.0) t = 0.0;
  }
}
BENCHMARK(BM_ContactSetAndLimbTargets);

// Loading, validating and building the reference timeline of a scenario (out of the loop).
void BM_LoadMotionFile(benchmark::State& state) {
  for (auto _ : state) {
    const Motion m = load_motion_file(path("handrail_stairs"));
    benchmark::DoNotOptimize(m.make_timeline());
  }
}
BENCHMARK(BM_LoadMotionFile)->Unit(benchmark::kMicrosecond);

}  // namespace
