// BM_WholeBodyControllerUpdate: one WholeBodyController::update() (validation, F/T compensation,
// state estimation, the centroidal pipeline, whole-body IK) on the mcpc humanoid standing on two
// feet while its CoM reference sways +-3 cm at 0.5 Hz. The robot is a perfect kinematic follower:
// each cycle's readings are synthesized (outside the timing) from the previous command with the
// desired limb wrenches as the measured ones, so every stage works as in a closed loop.
#include <benchmark/benchmark.h>

#include <cmath>

#include "controller/synthetic_humanoid.hpp"
#include "mcpc/control/whole_body_controller.hpp"

namespace {

using namespace mcpc;

class Sway final : public CentroidalReferenceSource {
 public:
  explicit Sway(const Vector3d& c) : c_(c) {}
  CentroidalReference reference(double t) const noexcept override {
    CentroidalReference r;
    r.com = c_ + Vector3d(0.0, 0.03 * std::sin(M_PI * t), 0.0);
    return r;
  }

 private:
  Vector3d c_;
};

void BM_WholeBodyControllerUpdate(benchmark::State& state) {
  const robot::RobotModel& m = test::humanoid();
  robot::Configuration q = test::crouch(m);
  robot::Kinematics kin(m);
  kin.update(q);
  contact::ContactSet set(8);
  WholeBodyInput in;
  in.contacts = &set;
  for (int l = 0; l < 2; ++l) {
    const robot::Pose p = kin.frame_pose(m.frame_index(test::kEnd[l]));
    set.add(test::sole_contact(l, p));
    in.limbs[static_cast<std::size_t>(l)] = {true, p.position, p.rotation};
  }
  std::array<Vector6d, 4> env;
  env.fill(Vector6d::Zero());
  env[0](2) = env[1](2) = 0.5 * m.total_mass() * kGravity;
  WholeBodyController wbc(m, test::humanoid_layout());
  double t = 0.0;
  if (!wbc.reset(test::synthesize(m, q, env, t), in, t)) {
    state.SkipWithError(wbc.output().message);
    return;
  }
  const Sway sway(wbc.output().actual.com);
  SensorReadings s = test::synthesize(m, q, env, t);
  int not_ok = 0;
  for (auto _ : state) {
    const WholeBodyOutput& o = wbc.update(s, in, sway);
    benchmark::DoNotOptimize(o.command.positions.data());
    state.PauseTiming();
    not_ok += o.status == WholeBodyStatus::kOk ? 0 : 1;
    q = wbc.commanded_configuration();
    for (int l = 0; l < 4; ++l) {
      env[static_cast<std::size_t>(l)] = wbc.controller_output().limbs[l].desired_wrench_world;
    }
    t += 0.002;
    s = test::synthesize(m, q, env, t);
    state.ResumeTiming();
  }
  state.counters["not_ok"] = not_ok;
}
BENCHMARK(BM_WholeBodyControllerUpdate);

}  // namespace
