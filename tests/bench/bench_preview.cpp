// Preview-control benchmarks (issue: BM_PreviewGains <= 1 ms, BM_PlannerStep <= 1 us median).
#include <benchmark/benchmark.h>

#include "mcpc/math/dare.hpp"
#include "mcpc/preview/centroidal_planner.hpp"

namespace {

// The Riccati solve alone for the paper's linear axis (m = 105 kg, Table I).
void BM_PreviewGainsDareLinearAxis(benchmark::State& state) {
  const double dt = 0.005, m = 105.0;
  Eigen::Matrix3d a;
  a << 1, dt, dt * dt / 2, 0, 1, dt, 0, 0, 1;
  const Eigen::Vector3d b(dt * dt * dt / 6, dt * dt / 2, dt);
  const Eigen::Matrix3d q = Eigen::Vector3d(2e2, 0.0, 5e-4 * m * m).asDiagonal();
  Eigen::Matrix<double, 1, 1> r;
  r << 1e-8;
  for (auto _ : state) {
    auto res = mcpc::solve_dare<3, 1>(a, b, q, r);
    benchmark::DoNotOptimize(res);
  }
}
BENCHMARK(BM_PreviewGainsDareLinearAxis);

// All gains of the six axes at N_h = 400: what the planner constructor does (plus the ring).
void BM_PreviewGainsSixAxesN400(benchmark::State& state) {
  mcpc::CentroidalPlannerParams p;
  for (auto _ : state) {
    mcpc::CentroidalPlanner planner(p);
    benchmark::DoNotOptimize(planner);
  }
}
BENCHMARK(BM_PreviewGainsSixAxesN400)->Unit(benchmark::kMicrosecond);

// Re-tuning for a new mass (three linear axes), the out-of-loop path.
void BM_PreviewGainsSetMass(benchmark::State& state) {
  mcpc::CentroidalPlanner planner;
  double m = 105.0;
  for (auto _ : state) {
    m = m == 105.0 ? 110.0 : 105.0;
    planner.set_mass(m);
  }
}
BENCHMARK(BM_PreviewGainsSetMass)->Unit(benchmark::kMicrosecond);

// One control cycle at N_h = 400, including pushing the newly visible reference samples.
void planner_step(benchmark::State& state, double control_dt, bool wrench_reference) {
  mcpc::CentroidalPlannerParams p;
  p.control_dt = control_dt;
  mcpc::CentroidalPlanner planner(p);
  mcpc::CentroidalPlanState init;
  init.com = Eigen::Vector3d(0, 0, 0.95);
  planner.reset(init);
  long k = 0;
  for (auto _ : state) {
    while (planner.needs_reference()) {
      mcpc::CentroidalReference r;
      const double t = planner.next_reference_time();
      r.com =
          Eigen::Vector3d(0.15 * std::floor(t / 0.8), 0.1 * (static_cast<long>(t / 0.8) % 2), 0.95);
      if (wrench_reference) r.wrench(0) = 1.0;
      planner.push_reference(r);
    }
    const mcpc::PlannerOutput& out = planner.update();
    benchmark::DoNotOptimize(out);
    if (++k == 100000) {  // keep the plan in a bounded region
      state.PauseTiming();
      planner.reset(init);
      k = 0;
      state.ResumeTiming();
    }
  }
}
void BM_PlannerStep2ms(benchmark::State& state) { planner_step(state, 0.002, false); }
void BM_PlannerStepOnGrid5ms(benchmark::State& state) { planner_step(state, 0.005, false); }
void BM_PlannerStep2msWithWrenchReference(benchmark::State& state) {
  planner_step(state, 0.002, true);
}
BENCHMARK(BM_PlannerStep2ms);
BENCHMARK(BM_PlannerStepOnGrid5ms);
BENCHMARK(BM_PlannerStep2msWithWrenchReference);

}  // namespace
