// Wrench projection (eq. 9-10) and distribution (eq. 13-14) for the paper's contact sets
// (A) two feet + one hand on a wall, (B) two feet + two hands on handrails, (C) ladder: toes on
// rungs + two grasping hands (Table IV). Regularized mode (the library default).
//
// cold: the warm start is reset before every solve. warm: one solver per use across cycles of a
// slowly varying wrench, moment point and contact poses (floor moving, as in Fig. 4 (E)).
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "../contact/paper_contact_sets.hpp"
#include "mcpc/contact/nnls.hpp"
#include "mcpc/contact/wrench_distribution.hpp"

namespace {

using namespace mcpc;
using namespace mcpc::contact;

scenes::PaperScene scene(char motion) {
  switch (motion) {
    case 'A':
      return scenes::scene_a();
    case 'B':
      return scenes::scene_b();
    default:
      return scenes::scene_c();
  }
}

// Cycle k of a slowly varying problem: the planned wrench (projection) or the stabilized one
// (distribution, with a feedback term and the actual CoM c^a).
struct Cycle {
  Vector6d wrench;
  Vector3d point;
};

Cycle cycle(const scenes::PaperScene& s, bool distribution, int k) {
  const double t = 0.002 * k;
  Vector3d accel(0.3 * std::sin(2.0 * t), 0.2 * std::sin(3.0 * t), 0.5 * std::sin(1.5 * t));
  Vector3d moment(4.0 * std::sin(1.1 * t), 6.0 * std::cos(0.7 * t), 1.0 * std::sin(0.5 * t));
  Vector3d point = s.com + Vector3d(0.01 * std::sin(t), 0.01 * std::cos(t), 0.0);
  if (distribution) {
    accel += Vector3d(0.4 * std::sin(17.0 * t), -0.3 * std::cos(13.0 * t), 0.2);
    moment += Vector3d(3.0 * std::sin(11.0 * t), -2.0 * std::cos(9.0 * t), 0.5);
    point += Vector3d(0.005, -0.004, 0.002);
  }
  return {scenes::support_wrench(accel, moment), point};
}

void run(benchmark::State& state, char motion, bool distribution, bool warm) {
  scenes::PaperScene s = scene(motion);
  ContactWrenchSolver solver;
  // Inputs of 1024 consecutive cycles, computed outside the timed loop.
  constexpr int kCycles = 1024;
  std::vector<Cycle> cycles;
  std::vector<Vector3d> floor;
  const Vector3d floor0 = s.contacts[0].position();
  const Matrix3d floor_rot = s.contacts[0].rotation();
  for (int k = 0; k < kCycles; ++k) {
    cycles.push_back(cycle(s, distribution, k));
    // Floor under the first contact moving +-20 mm (Fig. 4 (E)): re-posed every cycle.
    floor.push_back(floor0 + Vector3d(0.0, 0.0, 0.02 * std::sin(0.004 * k)));
  }
  int k = 0;
  long iterations = 0;
  long not_converged = 0;
  for (auto _ : state) {
    s.contacts[0].set_pose(floor_rot, floor[static_cast<std::size_t>(k)]);
    const Cycle& c = cycles[static_cast<std::size_t>(k)];
    k = (k + 1) % kCycles;
    if (!warm) solver.reset_warm_start();
    const WrenchResult& sol = solver.solve(s.contacts, c.wrench, c.point);
    benchmark::DoNotOptimize(sol.resultant.data());
    iterations += sol.iterations;
    not_converged += sol.status == WrenchStatus::kConverged ? 0 : 1;
  }
  state.counters["columns"] = s.contacts.num_generators();
  state.counters["nnls_iters"] =
      benchmark::Counter(static_cast<double>(iterations), benchmark::Counter::kAvgIterations);
  state.counters["not_converged"] = static_cast<double>(not_converged);
}

void BM_Projection_A_cold(benchmark::State& s) { run(s, 'A', false, false); }
void BM_Projection_A_warm(benchmark::State& s) { run(s, 'A', false, true); }
void BM_Distribution_A_cold(benchmark::State& s) { run(s, 'A', true, false); }
void BM_Distribution_A_warm(benchmark::State& s) { run(s, 'A', true, true); }
void BM_Projection_B_cold(benchmark::State& s) { run(s, 'B', false, false); }
void BM_Projection_B_warm(benchmark::State& s) { run(s, 'B', false, true); }
void BM_Distribution_B_cold(benchmark::State& s) { run(s, 'B', true, false); }
void BM_Distribution_B_warm(benchmark::State& s) { run(s, 'B', true, true); }
void BM_Projection_C_cold(benchmark::State& s) { run(s, 'C', false, false); }
void BM_Projection_C_warm(benchmark::State& s) { run(s, 'C', false, true); }
void BM_Distribution_C_cold(benchmark::State& s) { run(s, 'C', true, false); }
void BM_Distribution_C_warm(benchmark::State& s) { run(s, 'C', true, true); }

BENCHMARK(BM_Projection_A_cold);
BENCHMARK(BM_Projection_A_warm);
BENCHMARK(BM_Distribution_A_cold);
BENCHMARK(BM_Distribution_A_warm);
BENCHMARK(BM_Projection_B_cold);
BENCHMARK(BM_Projection_B_warm);
BENCHMARK(BM_Distribution_B_cold);
BENCHMARK(BM_Distribution_B_warm);
BENCHMARK(BM_Projection_C_cold);
BENCHMARK(BM_Projection_C_warm);
BENCHMARK(BM_Distribution_C_cold);
BENCHMARK(BM_Distribution_C_warm);

// The raw NNLS on a 6 x 64 regularized contact problem (the size QLD takes ~107 us for here).
void BM_Nnls_6x64_regularized_cold(benchmark::State& state) {
  scenes::PaperScene s = scenes::scene_b();
  ContactWrenchSolver builder;
  builder.solve(s.contacts, scenes::support_wrench(Vector3d::Zero(), Vector3d::Zero()), s.com);
  const Eigen::MatrixXd a = builder.last_matrix();
  const Eigen::VectorXd b = builder.last_rhs();
  NnlsSolver nnls(NnlsParams{6, static_cast<int>(a.cols()), 0});
  for (auto _ : state) {
    nnls.solve(a, b, 1e-6, false);
    benchmark::DoNotOptimize(nnls.x().data());
  }
  state.counters["columns"] = static_cast<double>(a.cols());
}
BENCHMARK(BM_Nnls_6x64_regularized_cold);

// The (C) ladder contact set with other solver settings, stabilized wrench; cold and warm over
// the same 1024 cycles.
void ladder_variant(benchmark::State& state, const ContactWrenchSolverParams& p, bool warm) {
  scenes::PaperScene s = scenes::scene_c();
  ContactWrenchSolver solver(p);
  constexpr int kCycles = 1024;
  std::vector<Cycle> cycles;
  for (int k = 0; k < kCycles; ++k)
    cycles.push_back(cycle(s, true, k));
  int k = 0;
  for (auto _ : state) {
    const Cycle& c = cycles[static_cast<std::size_t>(k)];
    k = (k + 1) % kCycles;
    if (!warm) solver.reset_warm_start();
    benchmark::DoNotOptimize(solver.solve(s.contacts, c.wrench, c.point).resultant.data());
  }
}

// For reference: the unregularized problem (the paper's eq. 9 / 13 as written), Lawson-Hanson.
ContactWrenchSolverParams unregularized() {
  ContactWrenchSolverParams p;
  p.regularization = 0.0;
  return p;
}
// For reference: the footnote-1 penalty on the local moments (3 extra rows per contact).
ContactWrenchSolverParams with_penalty() {
  ContactWrenchSolverParams p;
  p.local_penalty << 0.0, 0.0, 0.0, 1e-3, 1e-3, 1e-3;
  return p;
}
void BM_Nnls_LawsonHanson_ladder_cold(benchmark::State& s) {
  ladder_variant(s, unregularized(), false);
}
void BM_Nnls_LawsonHanson_ladder_warm(benchmark::State& s) {
  ladder_variant(s, unregularized(), true);
}
void BM_FootnotePenalty_ladder_cold(benchmark::State& s) {
  ladder_variant(s, with_penalty(), false);
}
void BM_FootnotePenalty_ladder_warm(benchmark::State& s) {
  ladder_variant(s, with_penalty(), true);
}
BENCHMARK(BM_Nnls_LawsonHanson_ladder_cold);
BENCHMARK(BM_Nnls_LawsonHanson_ladder_warm);
BENCHMARK(BM_FootnotePenalty_ladder_cold);
BENCHMARK(BM_FootnotePenalty_ladder_warm);

}  // namespace
