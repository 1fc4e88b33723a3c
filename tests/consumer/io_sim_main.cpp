// A downstream program using the compiled components through find_package: mcpc::io (a YAML
// motion file and the humanoid's URDF) and mcpc::sim (the walk of Fig. 3 on the centroidal plant).
// Usage: consumer_io_sim <walk_flat.yaml> <mcpc_humanoid.urdf>
#include <cmath>
#include <cstdio>
#include <mcpc/motion/motion_file.hpp>
#include <mcpc/robot/robot_model.hpp>
#include <mcpc/sim/scenario_simulation.hpp>

int main(int argc, char** argv) {
  if (argc < 3) return 2;
  const mcpc::motion::Motion motion = mcpc::motion::load_motion_file(argv[1]);
  const auto model = mcpc::robot::RobotModel::from_urdf_file(argv[2]);
  const mcpc::sim::ScenarioResult r =
      mcpc::sim::run_scenario(motion, mcpc::sim::paper_scenario_options(motion));
  // The bounds of tests/scenarios (RunsToTheEndInsideTheCones): every cycle kOk, and 1 s after
  // the motion's end the CoM is on its reference to 1 cm.
  const bool ok = model.num_joints() > 0 && model.find_frame("l_sole") >= 0 && r.steps > 1000 &&
                  r.not_ok == 0 && r.final_reference_error < 0.01;
  std::printf("consumer_io_sim: %s, %d joints, %d cycles, final CoM error %.2f mm: %s\n",
              motion.name.c_str(), model.num_joints(), r.steps, 1e3 * r.final_reference_error,
              ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
