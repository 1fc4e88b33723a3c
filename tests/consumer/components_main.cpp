// A downstream program linking the components it uses, mcpc::io and mcpc::sim: loads a motion
// file and the humanoid's URDF, and drops the centroidal plant with no contact wrench.
// Usage: consumer_components <walk_flat.yaml> <mcpc_humanoid.urdf>
#include <cmath>
#include <cstdio>
#include <mcpc/motion/motion_file.hpp>
#include <mcpc/robot/robot_model.hpp>
#include <mcpc/sim/centroidal_plant.hpp>

int main(int argc, char** argv) {
  if (argc < 3) return 2;
  const mcpc::motion::Motion motion = mcpc::motion::load_motion_file(argv[1]);
  const auto model = mcpc::robot::RobotModel::from_urdf_file(argv[2]);
  mcpc::CentroidalPlant plant;
  const mcpc::Vector3d zero = mcpc::Vector3d::Zero();
  plant.reset(mcpc::CentroidalState::from_euler({0.0, 0.0, 1.0}, zero, zero, zero));
  for (int k = 0; k < 500; ++k)
    plant.step(0.001);
  // Free fall for 0.5 s: z drops by g t^2 / 2, up to a first-order integrator's error
  // g t dt / 2 (2.5 mm with dt = 1 ms).
  const double drop = 1.0 - plant.true_state().com.z();
  const double expected = 0.5 * mcpc::kGravity * 0.25;
  const bool ok = motion.name == "walk_flat" && model.num_joints() > 0 &&
                  std::abs(drop - expected) < 0.5 * mcpc::kGravity * 0.5 * 0.001 + 1e-6;
  std::printf("consumer_components: %s, %d joints, plant drop %.6f m (g t^2/2 %.6f): %s\n",
              motion.name.c_str(), model.num_joints(), drop, expected, ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
