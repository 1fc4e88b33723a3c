// The MuJoCo model of a described robot, generated from its URDF and its description
// (docs/robots.md, "The generated MuJoCo model"):
// - one body per URDF link (fixed joints give jointless bodies, which MuJoCo welds to their
//   parent; locked joints are fixed at their value), the root link on a free joint;
// - per movable joint a hinge (slide) of the same name with its limits, the servo group's armature
//   and damping, and a `general` position servo of the same name (gain kp, affine bias
//   0 -kp -kd, ctrl range = joint range, force range = URDF effort);
// - the URDF's inertials as they are (mass, CoM, rotated inertia);
// - per limb with a contact polygon a collision box under the polygon (depth contact.thickness
//   behind the contact plane) in the class "mcpc_contact" (the description's friction, solref,
//   solimp, condim): the only robot geoms that collide;
// - the URDF's meshes (and boxes, cylinders, spheres) as visual geoms that collide with nothing;
// - a site per description frame (end, F/T, grasp, IMU), a force and a torque sensor per F/T
//   site (in the body of the sensor's link: MuJoCo measures what that body's subtree exerts, the
//   payload), framequat, gyro and accelerometer on the IMU site.
// What MujocoRobot::map_model requires is so satisfied by construction; what the description
// asks that this model could not honour is an error naming the key (a payload that is not the
// subtree below the sensor, a sensor on the root link, a mesh MuJoCo cannot read without a
// readable alternative, ...).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "mcpc/hal/limb.hpp"
#include "mcpc/robot/robot_description.hpp"

namespace mcpc::sim {

struct RobotMjcf {
  std::string xml;  ///< robot-only MJCF (no floor, no light): make_scene's robot_mjcf_text
  /// The names MujocoRobotParams, SceneOptions and GraspOptions need.
  std::array<std::vector<std::string>, kNumStandardLimbs> limb_geoms;
  std::array<std::string, kNumStandardLimbs> ft_sites, grasp_sites, grasp_bodies;
  std::string imu_site;
  std::string contact_class = "mcpc_contact";
  /// What was left out or replaced, one line each (meshes MuJoCo cannot read, ...).
  std::vector<std::string> notes;
};

/// Generates the model. Throws robot::RobotDescriptionError naming the description's key.
RobotMjcf make_robot_mjcf(const robot::DescribedRobot& robot);

}  // namespace mcpc::sim
