// A downstream program using the installed MuJoCo backend (mcpc::mujoco): the humanoid stands in
// its crouch for 0.5 s; with the renderer, a tiny PNG is written.
// Usage: consumer_mujoco <mcpc_humanoid.xml> <mcpc_humanoid.urdf> <out.png>
#include <cmath>
#include <cstdio>
#include <mcpc/mujoco/mujoco_robot.hpp>
#include <mcpc/robot/robot_model.hpp>
#ifdef MCPC_MUJOCO_RENDERER
#include <mcpc/mujoco/renderer.hpp>
#endif

int main(int argc, char** argv) {
  if (argc < 4) return 2;
  const auto model = mcpc::robot::RobotModel::from_urdf_file(argv[2]);
  mcpc::sim::MujocoRobotParams params;
  params.scene_path = argv[1];
  for (int j = 0; j < model.num_joints(); ++j)
    params.joint_names.push_back(model.joint(j).name);
  mcpc::sim::MujocoRobot robot(params);
  robot.reset(robot.keyframe_configuration("crouch"));
  const mcpc::JointCommands cmd = robot.keyframe_command("crouch");
  for (int k = 0; k < 250; ++k) {
    robot.write(cmd);
    robot.advance();
  }
  const double z = robot.ground_truth().com.z();
  bool ok = std::abs(z - 0.9487) < 0.02;
#ifdef MCPC_MUJOCO_RENDERER
  const unsigned char rgb[12] = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255};
  mcpc::sim::write_png(argv[3], rgb, 2, 2);
#endif
  std::printf("consumer_mujoco: CoM height %.4f m after 0.5 s: %s\n", z, ok ? "ok" : "FAILED");
  return ok ? 0 : 1;
}
