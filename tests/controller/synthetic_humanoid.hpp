// Test helper: readings of the mcpc humanoid synthesized from a known configuration and known
// limb wrenches (perfect static sensors), for the whole-body controller's tests and benchmark.
#pragma once

#include <array>

#include "mcpc/contact/contact.hpp"
#include "mcpc/hal/types.hpp"
#include "mcpc/robot/kinematics.hpp"
#include "robot/humanoid.hpp"

namespace mcpc::test {

inline const char* const kEnd[4] = {"l_sole", "r_sole", "l_palm", "r_palm"};
inline const char* const kFt[4] = {"l_ankle_ft", "r_ankle_ft", "l_wrist_ft", "r_wrist_ft"};
inline const char* const kPayload[4] = {"l_sole", "r_sole", "l_hand", "r_hand"};

inline HalLayout humanoid_layout() {
  HalLayout l;
  l.num_joints = humanoid().num_joints();
  l.num_limbs = 4;
  return l;
}

inline contact::Contact sole_contact(int limb, const robot::Pose& pose) {
  contact::SurfaceContactParams p;
  p.limb = limb;
  p.vertices = {{-0.12, -0.07, 0}, {0.12, -0.07, 0}, {0.12, 0.07, 0}, {-0.12, 0.07, 0}};
  contact::Contact c = contact::Contact::surface(p);
  c.set_pose(pose.rotation, pose.position);
  return c;
}

// Readings of a robot at configuration q whose limb ends receive the environment wrenches
// `env` (world axes, moment about the limb-end origin): what a perfect F/T sensor between the
// payload and the rest of the limb, a perfect IMU and perfect encoders report, static.
inline SensorReadings synthesize(const robot::RobotModel& m, const robot::Configuration& q,
                                 const std::array<Vector6d, 4>& env, double stamp) {
  robot::Kinematics kin(m);
  kin.update(q);
  SensorReadings s(humanoid_layout());
  s.stamp = stamp;
  for (int j = 0; j < m.num_joints(); ++j)
    s.joint_positions[static_cast<std::size_t>(j)] = q.joints(j);
  const Vector3d g(0.0, 0.0, -kGravity);
  for (int l = 0; l < 4; ++l) {
    const robot::Pose sensor = kin.frame_pose(m.frame_index(kFt[l]));
    const robot::Pose end = kin.frame_pose(m.frame_index(kEnd[l]));
    const int pf = m.frame_index(kPayload[l]);
    const double mb = m.frame(pf).mass;
    const Vector3d cb = kin.frame_pose(pf).act(m.frame(pf).com);
    // Balance of the payload: f_env + m_b g - f_s = 0, and the same for moments about p_s.
    const Vector3d f_env = env[l].head<3>();
    const Vector3d n_env = env[l].tail<3>();  // about the limb-end origin
    const Vector3d f_s = f_env + mb * g;
    const Vector3d n_s = n_env + (end.position - sensor.position).cross(f_env) +
                         (cb - sensor.position).cross(mb * g);
    s.ft[static_cast<std::size_t>(l)].force = sensor.rotation.transpose() * f_s;
    s.ft[static_cast<std::size_t>(l)].moment = sensor.rotation.transpose() * n_s;
  }
  const robot::Pose imu = kin.frame_pose(m.frame_index("imu"));
  s.imu.orientation = Eigen::Quaterniond(imu.rotation);
  return s;
}

}  // namespace mcpc::test
