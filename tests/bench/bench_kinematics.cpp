// Kinematics and whole-body IK of the mcpc humanoid (35 velocity DoF: 6 base + 29 joints).
//   BM_Kinematics_FkAndTaskJacobians: FK of all bodies + CoM + CoM Jacobian + 6-D Jacobians of
//     the four limb ends (soles, palms); the base-orientation Jacobian is constant. Target <= 5 us.
//   BM_WholeBodyIk_Solve: one IK solve (CoM, base orientation, four 6-D limb tasks, posture) for
//     a control-cycle-sized change of the targets from the nominal crouch. Target <= 25 us.
#include <benchmark/benchmark.h>

#include "../robot/humanoid.hpp"

#include <string>

#include "mcpc/robot/kinematics.hpp"
#include "mcpc/robot/whole_body_ik.hpp"

namespace {

using namespace mcpc;
using namespace mcpc::robot;

const RobotModel& model() { return mcpc::test::humanoid(); }

Configuration crouch() { return mcpc::test::crouch(model()); }

const char* kLimbs[] = {"l_sole", "r_sole", "l_palm", "r_palm"};

void BM_Kinematics_FkAndTaskJacobians(benchmark::State& state) {
  const RobotModel& m = model();
  Kinematics kin(m);
  Configuration q = crouch();
  Matrix6Xd j6(6, m.num_velocities());
  Matrix3Xd j3(3, m.num_velocities());
  int frames[4];
  for (int i = 0; i < 4; ++i)
    frames[i] = m.frame_index(kLimbs[i]);
  for (auto _ : state) {
    q.joints(0) += 1e-9;  // a new configuration each time
    kin.update(q);
    kin.com_jacobian(j3);
    benchmark::DoNotOptimize(j3.data());
    for (int f : frames) {
      kin.frame_jacobian(f, j6);
      benchmark::DoNotOptimize(j6.data());
    }
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Kinematics_FkAndTaskJacobians);

void BM_Kinematics_CentroidalMomentumMatrix(benchmark::State& state) {
  const RobotModel& m = model();
  Kinematics kin(m);
  kin.update(crouch());
  Matrix6Xd cmm(6, m.num_velocities());
  for (auto _ : state) {
    kin.centroidal_momentum_matrix(cmm);
    benchmark::DoNotOptimize(cmm.data());
    benchmark::ClobberMemory();
  }
}
BENCHMARK(BM_Kinematics_CentroidalMomentumMatrix);

void BM_WholeBodyIk_Solve(benchmark::State& state) {
  const RobotModel& m = model();
  WholeBodyIk ik(m);
  const Configuration q0 = crouch();
  Kinematics kin(m);
  kin.update(q0);
  const int com = ik.add_com_task(Vector3d(10.0, 10.0, 10.0));
  const int base = ik.add_base_orientation_task(Vector3d(10.0, 10.0, 10.0));
  int limbs[4];
  Pose targets[4];
  for (int i = 0; i < 4; ++i) {
    const Vector6d w = (Vector6d() << 100, 100, 100, 100, 100, 100).finished();
    limbs[i] = ik.add_frame_task(m.frame_index(kLimbs[i]), w);
    targets[i] = kin.frame_pose(m.frame_index(kLimbs[i]));
  }
  // Nominal posture 0.1 rad away on the arms and waist, so the posture step is exercised.
  Eigen::VectorXd nominal = q0.joints;
  for (const char* j : {"waist_y", "l_shoulder_y", "r_shoulder_y", "l_elbow_p", "r_elbow_p"}) {
    nominal(m.joint_index(j)) += 0.1;
  }
  ik.set_posture(nominal);
  ik.set_target_rotation(base, so3::exp(Vector3d(0.0, 0.002, 0.0)) * q0.base_rotation);
  for (int i = 0; i < 4; ++i)
    ik.set_target(limbs[i], targets[i]);
  // A control cycle's worth of change: CoM 2 mm, hands 3 mm.
  ik.set_target_position(com, kin.com() + Vector3d(0.002, 0.001, -0.001));
  Pose lh = targets[2], rh = targets[3];
  lh.position += Vector3d(0.003, 0.0, 0.002);
  rh.position += Vector3d(0.003, 0.0, -0.002);
  ik.set_target(limbs[2], lh);
  ik.set_target(limbs[3], rh);
  Configuration q = q0;
  int iterations = 0;
  std::int64_t solves = 0;
  for (auto _ : state) {
    q = q0;  // same problem every time (the copy is a few hundred bytes)
    const IkResult r = ik.solve(q);
    iterations += r.iterations;
    ++solves;
    benchmark::DoNotOptimize(q.joints.data());
    if (r.status != IkStatus::kConverged) state.SkipWithError("IK did not converge");
  }
  state.counters["iterations"] = static_cast<double>(iterations) / static_cast<double>(solves);
}
BENCHMARK(BM_WholeBodyIk_Solve);

}  // namespace
