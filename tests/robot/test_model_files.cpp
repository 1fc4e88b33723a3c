// The humanoid's URDF (read by mcpc) and MJCF (read by MuJoCo) come from one description
// (scripts/gen_humanoid_model.py); check that they agree link by link and joint by joint, that
// the model has the mass properties the issue asks for, and that the MJCF simulates sensibly:
// commanded the nominal crouch it stands, and its F/T sensors carry the robot's weight.
#include <gtest/gtest.h>

#include <cmath>

#include "humanoid.hpp"
#include "mcpc/robot/kinematics.hpp"
#include "mujoco_model.hpp"

namespace mcpc::robot {
namespace {

using test::humanoid;

Matrix3d quat_matrix(const mjtNum* q) {
  return Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
}
Vector3d vec3(const mjtNum* v) { return Vector3d(v[0], v[1], v[2]); }

class ModelFiles : public ::testing::Test {
 protected:
  ModelFiles() : mj_(test::humanoid_mjcf_path(), humanoid()) {}
  const mjModel* m() const { return mj_.m(); }
  test::MujocoModel mj_;
};

TEST_F(ModelFiles, LinksAgree) {
  const RobotModel& model = humanoid();
  int massive = 0;
  for (int f = 0; f < model.num_frames(); ++f) {
    const Frame& fr = model.frame(f);
    const int b = mj_name2id(m(), mjOBJ_BODY, fr.name.c_str());
    if (!fr.has_inertial) {  // massless frames are sites
      EXPECT_LT(b, 0) << fr.name;
      EXPECT_GE(mj_name2id(m(), mjOBJ_SITE, fr.name.c_str()), 0) << fr.name;
      continue;
    }
    ASSERT_GE(b, 0) << fr.name;
    ++massive;
    EXPECT_NEAR(m()->body_mass[b], fr.mass, 1e-12) << fr.name;
    EXPECT_LT((vec3(m()->body_ipos + 3 * b) - fr.com).norm(), 1e-12) << fr.name;
    const Matrix3d r = quat_matrix(m()->body_iquat + 4 * b);
    const Matrix3d inertia = r * vec3(m()->body_inertia + 3 * b).asDiagonal() * r.transpose();
    // MuJoCo stores principal moments and axes (from its own eigen-decomposition).
    EXPECT_LT((inertia - fr.inertia).norm(), 1e-9 * fr.inertia.norm()) << fr.name;
  }
  EXPECT_EQ(massive, m()->nbody - 1);  // every MuJoCo body but the world is a URDF link
}

TEST_F(ModelFiles, JointsAndActuatorsAgree) {
  const RobotModel& model = humanoid();
  EXPECT_EQ(m()->njnt, model.num_joints() + 1);  // + the free joint
  EXPECT_EQ(m()->nu, model.num_joints());
  for (int j = 0; j < model.num_joints(); ++j) {
    const Joint& jt = model.joint(j);
    const int id = mj_name2id(m(), mjOBJ_JOINT, jt.name.c_str());
    ASSERT_GE(id, 0) << jt.name;
    EXPECT_EQ(m()->jnt_type[id], mjJNT_HINGE);
    EXPECT_LT((vec3(m()->jnt_axis + 3 * id) - jt.axis).norm(), 1e-12) << jt.name;
    EXPECT_EQ(m()->jnt_limited[id], 1);
    EXPECT_EQ(m()->jnt_range[2 * id], jt.lower) << jt.name;
    EXPECT_EQ(m()->jnt_range[2 * id + 1], jt.upper) << jt.name;
    EXPECT_EQ(m()->dof_damping[m()->jnt_dofadr[id]], jt.damping) << jt.name;
    EXPECT_GT(m()->dof_armature[m()->jnt_dofadr[id]], 0.0) << jt.name;
    // The joint's body sits where the URDF joint origin puts it, under the same parent.
    const int body = m()->jnt_bodyid[id];
    EXPECT_EQ(model.body_name(jt.body), mj_id2name(m(), mjOBJ_BODY, body));
    const Body& bd = model.body(jt.body);
    EXPECT_EQ(model.body_name(bd.parent), mj_id2name(m(), mjOBJ_BODY, m()->body_parentid[body]));
    EXPECT_LT((vec3(m()->body_pos + 3 * body) - bd.placement.position).norm(), 1e-12);
    EXPECT_LT((quat_matrix(m()->body_quat + 4 * body) - bd.placement.rotation).norm(), 1e-12);
    // Position servo on the joint: ctrl range = joint range, force range = URDF effort.
    const int act = mj_name2id(m(), mjOBJ_ACTUATOR, jt.name.c_str());
    ASSERT_GE(act, 0) << jt.name;
    EXPECT_EQ(m()->actuator_trnid[2 * act], id);
    EXPECT_EQ(m()->actuator_ctrlrange[2 * act], jt.lower);
    EXPECT_EQ(m()->actuator_ctrlrange[2 * act + 1], jt.upper);
    EXPECT_EQ(m()->actuator_forcerange[2 * act], -jt.effort);
    EXPECT_EQ(m()->actuator_forcerange[2 * act + 1], jt.effort);
    EXPECT_GT(m()->actuator_gainprm[mjNGAIN * act], 0.0);
    EXPECT_EQ(m()->actuator_biasprm[mjNBIAS * act + 1], -m()->actuator_gainprm[mjNGAIN * act]);
    EXPECT_LT(m()->actuator_biasprm[mjNBIAS * act + 2], 0.0);  // derivative gain
  }
}

TEST_F(ModelFiles, SensorsExist) {
  for (const char* s : {"l_ankle_ft", "r_ankle_ft", "l_wrist_ft", "r_wrist_ft"}) {
    const std::string n(s);
    EXPECT_GE(mj_name2id(m(), mjOBJ_SENSOR, (n + "_force").c_str()), 0) << s;
    EXPECT_GE(mj_name2id(m(), mjOBJ_SENSOR, (n + "_torque").c_str()), 0) << s;
  }
  for (const char* s : {"imu_quat", "imu_gyro", "imu_acc"}) {
    EXPECT_GE(mj_name2id(m(), mjOBJ_SENSOR, s), 0) << s;
  }
  EXPECT_EQ(humanoid().sensors().size(), 5u);
}

TEST_F(ModelFiles, MassPropertiesOfTheIssue) {
  const RobotModel& model = humanoid();
  EXPECT_NEAR(model.total_mass(), 105.0, 1e-9);
  // Nominal crouch from the MJCF keyframe: soles on the floor, CoM about 0.95 m high.
  mj_resetDataKeyframe(m(), mj_.d(), 0);
  mj_forward(m(), mj_.d());
  const int lsole = mj_name2id(m(), mjOBJ_BODY, "l_sole");
  EXPECT_NEAR(mj_.d()->xpos[3 * lsole + 2], 0.0, 1e-9);
  EXPECT_NEAR(mj_.d()->subtree_com[3 + 2], 0.95, 0.01);
  // Sole 0.24 x 0.14 m.
  const int g = mj_name2id(m(), mjOBJ_GEOM, "l_sole_geom");
  EXPECT_NEAR(2.0 * m()->geom_size[3 * g], 0.24, 1e-12);
  EXPECT_NEAR(2.0 * m()->geom_size[3 * g + 1], 0.14, 1e-12);
  // Height about 1.8 m: head top 0.62 m above the waist joints.
  Kinematics kin(model);
  kin.update(model.neutral_configuration());
  const double top = kin.frame_pose(model.frame_index("chest")).position.z() + 0.62 -
                     kin.frame_pose(model.frame_index("l_sole")).position.z();
  EXPECT_NEAR(top, 1.8, 0.05);
}

/// Distance [m] from point p to an axis-aligned box (centre c, half sizes h); 0 inside.
double box_distance(const Vector3d& p, const Vector3d& c, const Vector3d& h) {
  return ((p - c).cwiseAbs() - h).cwiseMax(0.0).norm();
}

TEST_F(ModelFiles, HandsPressFlatAndHoldABarInFrontOfThePalm) {
  for (const char* side : {"l", "r"}) {
    const std::string s(side);
    const int hand = mj_name2id(m(), mjOBJ_BODY, (s + "_hand").c_str());
    const int palm = mj_name2id(m(), mjOBJ_GEOM, (s + "_palm_geom").c_str());
    const int finger = mj_name2id(m(), mjOBJ_GEOM, (s + "_finger_geom").c_str());
    const int grasp = mj_name2id(m(), mjOBJ_SITE, (s + "_grasp").c_str());
    const int palm_site = mj_name2id(m(), mjOBJ_SITE, (s + "_palm").c_str());
    ASSERT_TRUE(hand >= 0 && palm >= 0 && finger >= 0 && grasp >= 0 && palm_site >= 0);
    ASSERT_EQ(m()->geom_bodyid[palm], hand);
    ASSERT_EQ(m()->geom_bodyid[finger], hand);
    // Boxes are axis-aligned in the hand frame (identity quaternions in the generator).
    const Vector3d pc = vec3(m()->geom_pos + 3 * palm), ph = vec3(m()->geom_size + 3 * palm);
    const Vector3d fc = vec3(m()->geom_pos + 3 * finger), fh = vec3(m()->geom_size + 3 * finger);
    // Fingers straight, flush with the palm: no hand geom reaches past the palm face plane, so
    // the palm lies flat on a wall or a table.
    const Vector3d ps = vec3(m()->site_pos + 3 * palm_site);
    const Vector3d zp = quat_matrix(m()->site_quat + 4 * palm_site).col(2);  // into the hand
    for (const auto& [c, h] : {std::pair{pc, ph}, std::pair{fc, fh}}) {
      const double reach = -(c - ps).dot(zp) + h.cwiseProduct(zp.cwiseAbs()).sum();
      EXPECT_NEAR(reach, 0.0, 1e-12) << side;  // the farthest face point lies on the palm plane
    }
    // Grasp frame (ContactSpec convention): a held bar of 0.02 m radius on its y axis lies in
    // front of the palm (z from the bar into the palm, like a palm contact's normal), clear of
    // every hand geom by 5 mm and within 1 cm of the palm face; x points from the wrist towards
    // the finger tips.
    const Vector3d g = vec3(m()->site_pos + 3 * grasp);
    const Matrix3d rg = quat_matrix(m()->site_quat + 4 * grasp);
    EXPECT_NEAR(rg.col(2).dot(zp), 1.0, 1e-12) << side;
    EXPECT_NEAR(rg.col(0).z(), -1.0, 1e-12) << side;  // hand z points to the wrist
    const double radius = 0.02;
    for (int k = -4; k <= 4; ++k) {  // points on the bar surface facing the hand, along the bar
      const Vector3d axis_point = g + rg.col(1) * (0.02 * k);
      const Vector3d nearest = axis_point + radius * rg.col(2);
      EXPECT_GE(box_distance(nearest, pc, ph), 0.005) << side;
      EXPECT_GE(box_distance(nearest, fc, fh), 0.005) << side;
    }
    EXPECT_LT(box_distance(g + radius * rg.col(2), pc, ph), 0.01 + 1e-12) << side;
    // The palm frame sits on the palm face, its z axis pointing into the hand.
    EXPECT_NEAR(box_distance(ps, pc, ph), 0.0, 1e-12) << side;
    const Vector3d z = zp;
    EXPECT_GT(z.dot(pc - ps), 0.0) << side;            // toward the palm plate's centre
    EXPECT_NEAR(std::abs(z.y()), 1.0, 1e-12) << side;  // normal of the palm face
    // Palm area for pressing flat: 0.09 x 0.14 m.
    EXPECT_NEAR(2.0 * ph.x(), 0.09, 1e-12);
    EXPECT_NEAR(2.0 * ph.z(), 0.14, 1e-12);
  }
}

TEST_F(ModelFiles, StandsInTheNominalCrouch) {
  mjData* d = mj_.d();
  mj_resetDataKeyframe(m(), d, 0);
  mj_forward(m(), d);
  const Vector3d p0 = vec3(d->qpos);
  const Vector3d c0 = vec3(d->subtree_com + 3);
  for (int step = 0; step < 1500; ++step)
    mj_step(m(), d);  // 3 s
  const Vector3d p1 = vec3(d->qpos);
  const Matrix3d r = quat_matrix(d->qpos + 3);
  EXPECT_LT((p1 - p0).norm(), 0.01) << p1.transpose();  // settles under the servo gains
  EXPECT_LT(std::acos(std::min(1.0, r(2, 2))), 0.03);   // trunk stays upright
  EXPECT_LT((vec3(d->subtree_com + 3) - c0).head<2>().norm(), 0.02);
  // At rest: the robot is still.
  Eigen::Map<const Eigen::VectorXd> qvel(d->qvel, m()->nv);
  EXPECT_LT(qvel.cwiseAbs().maxCoeff(), 0.01);
  // The ankle F/T sensors (force of the foot on the sole plate, site frame ~ world here) carry
  // the weight of everything above them: -(m - 2 m_sole) g in total along z.
  auto sensor = [&](const char* name) {
    const int id = mj_name2id(m(), mjOBJ_SENSOR, name);
    return vec3(d->sensordata + m()->sensor_adr[id]);
  };
  const int ls = mj_name2id(m(), mjOBJ_SITE, "l_ankle_ft");
  const int rs = mj_name2id(m(), mjOBJ_SITE, "r_ankle_ft");
  Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> rl(d->site_xmat + 9 * ls);
  Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> rr(d->site_xmat + 9 * rs);
  const Vector3d f = rl * sensor("l_ankle_ft_force") + rr * sensor("r_ankle_ft_force");
  const double m_sole = 0.6;
  const double expected = -(humanoid().total_mass() - 2.0 * m_sole) * kGravity;
  EXPECT_NEAR(f.z(), expected, 0.01 * std::abs(expected));
  EXPECT_LT(f.head<2>().norm(), 0.01 * std::abs(expected));
  // The IMU quaternion (w, x, y, z) is the chest's orientation.
  const Vector3d imu = sensor("imu_acc");
  EXPECT_NEAR(imu.norm(), kGravity, 0.05);  // at rest the accelerometer reads -gravity
}

}  // namespace
}  // namespace mcpc::robot
