// Timing of the stabilizer stages (eq. 11-12 and eq. 15-16), the HAL validator and the plant.
#include <benchmark/benchmark.h>

#include "mcpc/hal/validator.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/sim/centroidal_plant.hpp"
#include "mcpc/stabilizer/centroidal_feedback.hpp"
#include "mcpc/stabilizer/damping_control.hpp"

namespace {

void BM_CentroidalFeedback(benchmark::State& state) {
  mcpc::CentroidalFeedback fb(mcpc::CentroidalFeedbackParams::ladder());
  mcpc::CentroidalState d = mcpc::CentroidalState::from_euler(
      mcpc::Vector3d(0.0, 0.0, 0.9), mcpc::Vector3d(0.1, 0.0, 0.0), mcpc::Vector3d(0.01, 0.02, 0.3),
      mcpc::Vector3d(0.0, 0.1, 0.0));
  const mcpc::CentroidalState a = mcpc::CentroidalState::from_euler(
      mcpc::Vector3d(0.01, 0.0, 0.88), mcpc::Vector3d(0.05, 0.01, 0.0),
      mcpc::Vector3d(0.0, 0.03, 0.29), mcpc::Vector3d(0.01, 0.0, 0.0));
  mcpc::CentroidalFeedbackInput in{d, a, mcpc::Vector6d::Zero()};
  for (auto _ : state) {
    benchmark::DoNotOptimize(in);
    const mcpc::CentroidalFeedbackOutput& r = fb.update(in);
    benchmark::DoNotOptimize(r);
  }
}
BENCHMARK(BM_CentroidalFeedback);

// Four limbs: both feet and both hands in contact (ladder-like), full update.
void BM_DampingControl(benchmark::State& state) {
  mcpc::DampingControl dc(mcpc::DampingControlParams::ladder());
  mcpc::DampingInput in;
  in.dt = 0.002;
  for (int i = 0; i < 4; ++i) {
    auto& l = in.limbs[static_cast<std::size_t>(i)];
    l.in_contact = true;
    l.desired_position = mcpc::Vector3d(0.1 * i, 0.2, 0.3);
    l.desired_rotation = mcpc::so3::exp(mcpc::Vector3d(0.1, -0.2, 0.05 * i));
    l.measured_wrench << 5.0, -3.0, 300.0, 2.0, -1.0, 0.5;
    l.desired_wrench << 0.0, 0.0, 280.0, 0.0, 0.0, 0.0;
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(in);
    const mcpc::DampingOutput& out = dc.update(in);
    benchmark::DoNotOptimize(out);
  }
}
BENCHMARK(BM_DampingControl);

void BM_SensorValidator(benchmark::State& state) {
  mcpc::HalLayout layout;
  layout.num_joints = 37;
  layout.num_limbs = 4;
  mcpc::SensorValidator v(layout);
  mcpc::SensorReadings r(layout);
  r.imu.linear_acceleration = mcpc::Vector3d(0.0, 0.0, 9.81);
  for (auto _ : state) {
    r.stamp += 0.002;
    const auto c = v.check(r);
    benchmark::DoNotOptimize(c);
  }
}
BENCHMARK(BM_SensorValidator);

// One 2 ms control period of the plant (20 RK4 substeps of 0.1 ms) with four active limbs and all
// realistic errors on.
void BM_CentroidalPlantStep(benchmark::State& state) {
  mcpc::CentroidalPlant plant(mcpc::CentroidalPlantParams::realistic());
  mcpc::LimbWrenchCommand c;
  c.active = true;
  c.wrench << 0.0, 0.0, 260.0, 0.0, 0.0, 0.0;
  for (int i = 0; i < 4; ++i)
    plant.set_limb_command(i, c);
  for (auto _ : state) {
    plant.step(0.002);
    benchmark::DoNotOptimize(plant.measured_state());
  }
}
BENCHMARK(BM_CentroidalPlantStep);

}  // namespace
