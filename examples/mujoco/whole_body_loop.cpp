// Example: the integrator's real-time loop with mcpc::WholeBodyController, the one object a
// joint-position-controlled humanoid needs per cycle: sensor readings in, joint commands out.
// The robot is the mcpc humanoid in MuJoCo behind mcpc::RobotInterface (your driver takes its
// place); the motion is walk_flat (Fig. 3). The controller sees only encoders, F/T and the IMU.
//
//   build/examples/whole_body_loop [MOTION.yaml]
#include <cstdio>
#include <mcpc/control/motion_input.hpp>
#include <mcpc/mcpc.hpp>
#include <mcpc/mujoco/mujoco_robot.hpp>
#include <mcpc/mujoco/scene.hpp>
#include <string>

int main(int argc, char** argv) {
  const std::string root = MCPC_SOURCE_DIR;
  const std::string motion_file = argc > 1 ? argv[1] : root + "/examples/motions/walk_flat.yaml";
  const mcpc::motion::Motion motion = mcpc::motion::load_motion_file(motion_file);
  mcpc::robot::LoadOptions load;
  load.force_torque_frames = {"l_ankle_ft", "r_ankle_ft", "l_wrist_ft", "r_wrist_ft"};
  load.imu_frames = {"imu"};
  const mcpc::robot::RobotModel model =
      mcpc::robot::RobotModel::from_urdf_file(root + "/examples/models/mcpc_humanoid.urdf", load);

  // The simulated robot: the humanoid in the scene generated from the motion, standing in its
  // nominal crouch on the motion's first footholds (walk_flat's are those of the crouch).
  mcpc::sim::SceneOptions scene;
  scene.robot_mjcf = root + "/examples/models/mcpc_humanoid_robot.xml";
  mcpc::sim::MujocoRobotParams sim;
  sim.scene_xml = mcpc::sim::make_scene_xml(motion, scene);
  for (int j = 0; j < model.num_joints(); ++j)
    sim.joint_names.push_back(model.joint(j).name);
  mcpc::sim::MujocoRobot robot(sim);
  mcpc::robot::Configuration start = robot.keyframe_configuration("crouch");
  {  // move the crouch so that its left sole sits on the motion's first left-foot contact
    mcpc::robot::Kinematics kin(model);
    kin.update(start);
    const mcpc::Vector3d sole = kin.frame_pose(model.frame_index("l_sole")).position;
    const double t0 = motion.sequence.start_time();
    start.base_position += motion.sequence.limb_target(0, t0).sample.pose.position - sole;
  }
  robot.reset(start);
  const mcpc::JointCommands crouch = robot.keyframe_command("crouch");
  Eigen::VectorXd crouch_joints(model.num_joints());
  for (int j = 0; j < model.num_joints(); ++j)
    crouch_joints(j) = crouch.positions[j];

  // --- begin README excerpt ---
  mcpc::WholeBodyControllerParams params;  // Tables I-III; frames of the mcpc humanoid
  params.posture = crouch_joints;          // nominal posture of the IK
  mcpc::WholeBodyController controller(model, robot.layout(), params);  // throws on bad config
  mcpc::sim::MotionInput motion_input(motion);  // C^d(t), p^d/R^d, references of your motion
  mcpc::SensorReadings sensors(robot.layout());
  const double dt = params.controller.planner.control_dt;  // 2 ms
  double t = motion_input.start_time();
  robot.read(sensors);
  if (!controller.reset(sensors, motion_input.update(t), t, motion_input.references(),
                        crouch_joints)) {
    std::fprintf(stderr, "reset: %s\n", controller.output().message);
    return 1;
  }
  int not_ok = 0;
  for (; t < motion_input.end_time() + 1.0; t += dt) {  // your real-time loop
    robot.read(sensors);                                // encoders, F/T, IMU
    const mcpc::WholeBodyOutput& out =
        controller.update(sensors, motion_input.update(t), motion_input.references());
    if (out.status != mcpc::WholeBodyStatus::kOk) ++not_ok;  // out.message says why
    robot.write(out.command);  // joint position targets (the last good ones when holding)
    robot.advance();           // (simulation only: the physics of one period)
  }
  // --- end README excerpt ---

  const mcpc::WholeBodyOutput& out = controller.output();
  const mcpc::sim::GroundTruth& truth = robot.ground_truth();  // evaluation only
  const mcpc::Vector3d ref = motion_input.timeline().sample(t).com;
  std::printf(
      "whole_body_loop: %s, %d cycles not ok, CoM (%.3f, %.3f, %.3f) m, %.1f mm from the "
      "reference, base tilt %.2f deg\n",
      motion.name.c_str(), not_ok, truth.com.x(), truth.com.y(), truth.com.z(),
      1e3 * (truth.com - ref).norm(),
      std::acos(std::min(1.0, truth.base_rotation(2, 2))) * 180.0 / M_PI);
  std::printf(
      "last update [us]: total %.1f = validation %.1f + estimation %.1f + controller %.1f "
      "+ IK %.1f\n",
      out.times.total, out.times.validation, out.times.estimation, out.times.controller,
      out.times.ik);
  return truth.foreign_contacts == 0 && (truth.com - ref).norm() < 0.05 ? 0 : 1;
}
