// The constrained centroidal MPC (include/mcpc/mpc/centroidal_mpc.hpp) on the paper's ladder
// contact set (C): toes on two rungs + two grasping hands, 96 generator columns per interval.
// One update = set_sample() for every interval + solve().
//
// A receding horizon at 50 Hz over 256 updates (5.1 s): the reference CoM moves smoothly
// (a few cm), the initial state is the reference's state at the update time. cold: the warm start
// is reset before every solve; warm: each solve starts from the previous one's dual point.
// BM_CentroidalMpc_ladder/N/warm: N intervals over 3 s (N = 20 is [5]'s horizon).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "contact/paper_contact_sets.hpp"
#include "mcpc/mpc/centroidal_mpc.hpp"

namespace {

using namespace mcpc;
using namespace mcpc::contact;

Vector3d ref_com(const Vector3d& c0, double t) {
  return c0 + Vector3d(0.03 * std::sin(0.8 * t), 0.05 * std::sin(0.6 * t), 0.1 * std::sin(0.4 * t));
}

Vector3d ref_vel(double t) {
  return Vector3d(0.024 * std::cos(0.8 * t), 0.03 * std::cos(0.6 * t), 0.04 * std::cos(0.4 * t));
}

void run(benchmark::State& state, int n, bool warm) {
  const scenes::PaperScene s = scenes::scene_c();
  CentroidalMpcParams params;
  params.mass = scenes::kRobotMass;
  params.horizon_steps = n;
  params.horizon_dt = 3.0 / n;
  CentroidalMpc mpc(params);
  constexpr int kUpdates = 256;
  constexpr double kPeriod = 0.02;
  std::vector<CentroidalPlanState> initial(kUpdates);
  std::vector<CentroidalReference> refs(static_cast<std::size_t>(kUpdates * n));
  for (int u = 0; u < kUpdates; ++u) {
    const double t0 = u * kPeriod;
    initial[static_cast<std::size_t>(u)].com = ref_com(s.com, t0);
    initial[static_cast<std::size_t>(u)].com_vel = ref_vel(t0);
    for (int k = 0; k < n; ++k)
      refs[static_cast<std::size_t>(u * n + k)].com =
          ref_com(s.com, t0 + (k + 1) * params.horizon_dt);
  }
  int u = 0;
  long steps = 0, not_converged = 0, solves = 0;
  for (auto _ : state) {
    for (int k = 0; k < n; ++k)
      mpc.set_sample(k, s.contacts, refs[static_cast<std::size_t>(u * n + k)]);
    if (!warm) mpc.reset_warm_start();
    const MpcResult r = mpc.solve(initial[static_cast<std::size_t>(u)], true);
    benchmark::DoNotOptimize(r.objective);
    steps += r.iterations;
    not_converged += r.status == MpcStatus::kConverged ? 0 : 1;
    ++solves;
    u = (u + 1) % kUpdates;
  }
  state.counters["N"] = n;
  state.counters["columns"] = n * s.contacts.num_generators();
  state.counters["newton"] = static_cast<double>(steps) / static_cast<double>(solves);
  state.counters["not_converged"] = static_cast<double>(not_converged);
}

void BM_CentroidalMpc_ladder_N20_cold(benchmark::State& s) { run(s, 20, false); }
void BM_CentroidalMpc_ladder_N20_warm(benchmark::State& s) { run(s, 20, true); }
void BM_CentroidalMpc_ladder(benchmark::State& s) {
  run(s, static_cast<int>(s.range(0)), s.range(1) != 0);
}

BENCHMARK(BM_CentroidalMpc_ladder_N20_cold)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CentroidalMpc_ladder_N20_warm)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_CentroidalMpc_ladder)
    ->ArgNames({"N", "warm"})
    ->ArgsProduct({{10, 20, 40, 80}, {0, 1}})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
