// The MuJoCo model generated from a URDF and a robot description (mcpc/mujoco/robot_mjcf.hpp)
// against mcpc's kinematics of the same URDF: masses, CoM, composite inertia, joint axes and
// anchors, every description frame (sites), the payload below each F/T sensor, the servos; the
// backend maps it; Atlas v3 stands on it; and what the generator refuses.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <random>
#include <sstream>
#include <string>

#include "common/keep_max.hpp"
#include "mcpc/motion/motion_file.hpp"
#include "mcpc/mujoco/mujoco_robot.hpp"
#include "mcpc/mujoco/robot_mjcf.hpp"
#include "mcpc/mujoco/scene.hpp"
#include "mcpc/robot/kinematics.hpp"
#include "mcpc/robot/robot_description.hpp"
#include "mjcf_text.hpp"

namespace {

using namespace mcpc;
using namespace mcpc::robot;

const std::string kRobots = std::string(MCPC_SOURCE_DIR) + "/examples/robots";

// The mcpc humanoid's URDF with a generated model: frames given as poses in other links, a lock,
// every servo class, no meshes (its URDF has none).
const std::string kHumanoid =
    "name: generated_humanoid\n"
    "urdf: ../models/mcpc_humanoid.urdf\n"
    "limbs:\n"
    "  left_foot:\n"
    "    end: {link: l_ankle_r_link, position: [0.02, 0, -0.1], name: lsole}\n"
    "    contact: {size: [0.24, 0.14]}\n"
    "    ft: {link: l_ankle_ft, payload: subtree}\n"
    "  right_foot:\n"
    "    end: {link: r_sole}\n"
    "    contact: {polygon: [[-0.12, -0.07], [0.12, -0.07], [0.12, 0.07], [-0.12, 0.07]]}\n"
    "    ft: {link: r_ankle_ft, position: [0.01, 0.02, -0.01], rpy_deg: [5, -10, 20], "
    "payload: subtree}\n"
    "  left_hand:\n"
    "    end: {link: l_palm}\n"
    "    contact: {size: [0.09, 0.14]}\n"
    "    ft: {link: l_hand, payload: subtree}\n"
    "    grasp: {link: l_grasp}\n"
    "  right_hand:\n"
    "    end: {link: r_palm}\n"
    "    contact: {size: [0.09, 0.14]}\n"
    "imu: {link: chest, position: [0.01, 0, 0.2], rpy_deg: [0, 10, 0], name: imu2}\n"
    "lock: {l_wrist_y: 0.4}\n"
    "servos:\n"
    "  - {joints: ['*_hip_*', '*_knee_p', '*_ankle_*'], like: leg}\n"
    "  - {joints: ['waist_*'], like: waist, kp: 7000}\n"
    "  - {joints: ['*_shoulder_*', '*_elbow_p'], like: arm}\n"
    "  - {joints: ['*_wrist_*'], kp: 400, kd: 8, armature: 0.05, damping: 0.5}\n";

std::string atlas_file() { return kRobots + "/atlas_v3.yaml"; }
// Atlas v3's URDF comes with Debian's dart-doc (scripts/deps.sh installs it).
bool have_atlas() {
  return static_cast<bool>(
      std::ifstream("/usr/share/doc/dart/data/sdf/atlas/atlas_v3_no_head.urdf"));
}
#define REQUIRE_ATLAS() \
  if (!have_atlas()) GTEST_SKIP() << "Atlas v3 needs Debian's dart-doc (scripts/deps.sh)"

using Loaded = mcpc::testing::LoadedMjcf;

Vector3d v3(const mjtNum* p) { return Vector3d(p[0], p[1], p[2]); }
Matrix3d m3(const mjtNum* p) {
  Matrix3d r;
  r << p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8];
  return r;
}

// The checks of the header: 50 random configurations, 1e-9.
void expect_model_matches(const DescribedRobot& r) {
  const sim::RobotMjcf g = sim::make_robot_mjcf(r);
  Loaded l(g.xml);
  ASSERT_NE(l.m, nullptr);
  const mjModel* m = l.m;
  mjData* d = l.d;
  const RobotModel& model = r.model();
  const RobotDescription& desc = r.description();
  const int root = mj_name2id(m, mjOBJ_BODY, model.frame(0).name.c_str());
  ASSERT_GE(root, 1);
  double mass = 0.0;
  for (int b = 1; b < m->nbody; ++b)
    mass += m->body_mass[b];
  EXPECT_NEAR(mass, model.total_mass(), 1e-9 * model.total_mass());

  // Per body: MuJoCo's inertia (the principal moments and axes its compiler computes from the
  // written fullinertia) against the URDF link's; the sum of these errors bounds what the
  // composite inertia may differ by (MuJoCo 2.2's 3x3 eigensolver stops near 1e-8 relative:
  // Atlas's utorso comes back 5e-8 kg m^2 off).
  double eig_error = 0.0;
  for (int b = 1; b < m->nbody; ++b) {
    const int f = model.find_frame(mj_id2name(m, mjOBJ_BODY, b));
    ASSERT_GE(f, 0) << mj_id2name(m, mjOBJ_BODY, b);
    const Frame& fr = model.frame(f);
    EXPECT_EQ(m->body_mass[b], fr.has_inertial ? fr.mass : 0.0) << fr.name;
    if (!(m->body_mass[b] > 0.0)) continue;
    EXPECT_LT((v3(m->body_ipos + 3 * b) - fr.com).norm(), 1e-15) << fr.name;
    const Matrix3d rb = Eigen::Quaterniond(m->body_iquat[4 * b], m->body_iquat[4 * b + 1],
                                           m->body_iquat[4 * b + 2], m->body_iquat[4 * b + 3])
                            .toRotationMatrix();
    const double e =
        (rb * v3(m->body_inertia + 3 * b).asDiagonal() * rb.transpose() - fr.inertia).norm();
    EXPECT_LT(e, 1e-7 * fr.inertia.norm()) << fr.name;
    eig_error += e;
  }

  std::vector<int> qadr, jid;
  for (int j = 0; j < model.num_joints(); ++j) {
    const std::string& name = model.joint(j).name;
    const int id = mj_name2id(m, mjOBJ_JOINT, name.c_str());
    ASSERT_GE(id, 0) << name;
    jid.push_back(id);
    qadr.push_back(m->jnt_qposadr[id]);
    // Its servo: a general actuator of the same name with the servo group's gains.
    const int a = mj_name2id(m, mjOBJ_ACTUATOR, name.c_str());
    ASSERT_GE(a, 0) << name;
    const DescribedRobot::Servo s = r.servo(j);
    EXPECT_EQ(m->actuator_gainprm[a * mjNGAIN], s.kp) << name;
    EXPECT_EQ(m->actuator_biasprm[a * mjNBIAS + 1], -s.kp) << name;
    EXPECT_EQ(m->actuator_biasprm[a * mjNBIAS + 2], -s.kd) << name;
    EXPECT_EQ(m->dof_armature[m->jnt_dofadr[id]], s.armature) << name;
    EXPECT_EQ(m->dof_damping[m->jnt_dofadr[id]], s.damping) << name;
    EXPECT_EQ(m->jnt_range[2 * id], model.joint(j).lower) << name;
    EXPECT_EQ(m->jnt_range[2 * id + 1], model.joint(j).upper) << name;
  }
  EXPECT_EQ(m->nu, model.num_joints());  // locked joints have neither a joint nor a servo
  for (const LockedJoint& lk : desc.locked)
    EXPECT_LT(mj_name2id(m, mjOBJ_JOINT, lk.name.c_str()), 0);

  // Every frame of the description is a site.
  std::vector<std::pair<std::string, int>> frames = {{desc.imu.name, -1}};
  for (int k = 0; k < kNumStandardLimbs; ++k) {
    const LimbDescription& ld = desc.limbs[static_cast<std::size_t>(k)];
    for (const FrameSpec* f : {&ld.end, &ld.ft, &ld.grasp}) {
      if (f->present) frames.emplace_back(f->name, f == &ld.ft ? k : -1);
    }
  }
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Kinematics kin(model);
  Configuration q(model.num_joints());
  for (int trial = 0; trial < 50; ++trial) {
    q.base_position = Vector3d(u(rng), u(rng), 1.0 + u(rng));
    q.base_rotation = so3::exp(Vector3d(u(rng), u(rng), u(rng)));
    for (int j = 0; j < model.num_joints(); ++j) {
      const Joint& jt = model.joint(j);
      const double lo = std::isfinite(jt.lower) ? jt.lower : -3.0;
      const double hi = std::isfinite(jt.upper) ? jt.upper : 3.0;
      q.joints(j) = lo + 0.5 * (u(rng) + 1.0) * (hi - lo);
    }
    mj_resetData(m, d);
    for (int k = 0; k < 3; ++k)
      d->qpos[k] = q.base_position(k);
    const Eigen::Quaterniond quat(q.base_rotation);
    d->qpos[3] = quat.w();
    d->qpos[4] = quat.x();
    d->qpos[5] = quat.y();
    d->qpos[6] = quat.z();
    for (int j = 0; j < model.num_joints(); ++j)
      d->qpos[qadr[static_cast<std::size_t>(j)]] = q.joints(j);
    mj_forward(m, d);
    kin.update(q);
    // CoM and composite inertia about it.
    const Vector3d c = v3(d->subtree_com + 3 * root);
    EXPECT_LT((c - kin.com()).norm(), 1e-9);
    Matrix3d inertia = Matrix3d::Zero();
    for (int b = 1; b < m->nbody; ++b) {
      const Matrix3d rb = m3(d->ximat + 9 * b);
      const Vector3d dc = v3(d->xipos + 3 * b) - c;
      inertia += rb * v3(m->body_inertia + 3 * b).asDiagonal() * rb.transpose() +
                 m->body_mass[b] * (dc.squaredNorm() * Matrix3d::Identity() - dc * dc.transpose());
    }
    EXPECT_LT((inertia - kin.composite_inertia_com()).norm(), eig_error + 1e-9 * inertia.norm());
    // Joint axes and anchors.
    for (int j = 0; j < model.num_joints(); ++j) {
      const int id = jid[static_cast<std::size_t>(j)];
      const Pose& body = kin.body_pose(model.joint(j).body);
      EXPECT_LT((v3(d->xaxis + 3 * id) - body.rotation * model.joint(j).axis).norm(), 1e-9)
          << model.joint(j).name;
      EXPECT_LT((v3(d->xanchor + 3 * id) - body.position).norm(), 1e-9) << model.joint(j).name;
    }
    // Sites of the description's frames.
    for (const auto& [name, ft_limb] : frames) {
      const int s = mj_name2id(m, mjOBJ_SITE, name.c_str());
      ASSERT_GE(s, 0) << name;
      const Pose p = kin.frame_pose(model.frame_index(name));
      EXPECT_LT((v3(d->site_xpos + 3 * s) - p.position).norm(), 1e-9) << name;
      EXPECT_LT((m3(d->site_xmat + 9 * s) - p.rotation).norm(), 1e-9) << name;
    }
  }
  // The F/T sites: in the body of the sensor's link, with a force and a torque sensor; MuJoCo's
  // subtree mass of that body is the payload the controller compensates.
  for (int k = 0; k < kNumStandardLimbs; ++k) {
    const LimbDescription& ld = desc.limbs[static_cast<std::size_t>(k)];
    if (!ld.ft.present) continue;
    const int s = mj_name2id(m, mjOBJ_SITE, ld.ft.name.c_str());
    const int b = m->site_bodyid[s];
    EXPECT_EQ(std::string(mj_id2name(m, mjOBJ_BODY, b)), ld.ft.link);
    EXPECT_NEAR(m->body_subtreemass[b], r.payload_mass(k), 1e-12);
    int force = 0, torque = 0;
    for (int n = 0; n < m->nsensor; ++n) {
      if (m->sensor_objid[n] != s || m->sensor_objtype[n] != mjOBJ_SITE) continue;
      force += m->sensor_type[n] == mjSENS_FORCE;
      torque += m->sensor_type[n] == mjSENS_TORQUE;
    }
    EXPECT_EQ(force, 1);
    EXPECT_EQ(torque, 1);
  }
  // Contact boxes: the bottom face lies on the end frame's plane, under its polygon.
  for (int k = 0; k < kNumStandardLimbs; ++k) {
    const LimbDescription& ld = desc.limbs[static_cast<std::size_t>(k)];
    if (!ld.present || ld.contact.empty()) continue;
    const int gid = mj_name2id(m, mjOBJ_GEOM, (std::string(limb_name(k)) + "_contact").c_str());
    ASSERT_GE(gid, 0);
    EXPECT_EQ(m->geom_contype[gid], 1);
    const Pose e = kin.frame_pose(model.frame_index(ld.end.name));
    const Vector3d centre_local = e.inverse().act(v3(d->geom_xpos + 3 * gid));
    EXPECT_NEAR(centre_local.z(), m->geom_size[3 * gid + 2], 1e-9);
    EXPECT_LT((e.rotation.transpose() * m3(d->geom_xmat + 9 * gid) - Matrix3d::Identity()).norm(),
              1e-9);
  }
  // Only the contact boxes collide.
  for (int k = 0; k < m->ngeom; ++k) {
    const char* name = mj_id2name(m, mjOBJ_GEOM, k);
    const bool box = name != nullptr && std::strstr(name, "_contact") != nullptr;
    EXPECT_EQ(m->geom_contype[k] != 0 || m->geom_conaffinity[k] != 0, box) << k;
  }
}

TEST(RobotMjcf, TheGeneratedHumanoidMatchesItsKinematics) {
  const DescribedRobot r(load_robot_description_string(kHumanoid, "generated.yaml", kRobots));
  expect_model_matches(r);
}

TEST(RobotMjcf, TheGeneratedAtlasMatchesItsKinematics) {
  REQUIRE_ATLAS();
  const DescribedRobot r = DescribedRobot::from_file(atlas_file());
  EXPECT_EQ(r.model().num_joints(), 27);
  EXPECT_NEAR(r.model().total_mass(), 146.554, 1e-9);  // the URDF's masses summed
  expect_model_matches(r);
  const sim::RobotMjcf g = sim::make_robot_mjcf(r);
  EXPECT_TRUE(g.notes.empty()) << g.notes.front();  // every mesh has an STL beside its .dae
}

// An attachment root (a massless "world" above the pelvis, joined by a floating or a fixed
// joint: robot_model.hpp) is no MuJoCo body: the free joint is the pelvis's, and a description
// frame on the root (here the IMU) is a site of the pelvis at the root's pose. "world" as a body
// name was refused by MuJoCo (its world body), and the free joint on the massless root made the
// simulated base a metre from the controller's.
TEST(RobotMjcf, AnAttachmentRootIsAFrameOfTheFreeBase) {
  std::ifstream in(std::string(MCPC_SOURCE_DIR) + "/examples/models/mcpc_humanoid.urdf");
  std::stringstream text;
  text << in.rdbuf();
  for (const std::string type : {"floating", "fixed"}) {
    std::string urdf = text.str();
    const std::string robot = "<robot name=\"mcpc_humanoid\">";
    ASSERT_NE(urdf.find(robot), std::string::npos);
    urdf.insert(urdf.find(robot) + robot.size(),
                "\n  <link name=\"world\"/>\n  <joint name=\"attach\" type=\"" + type +
                    "\">\n    <parent link=\"world\"/>\n    <child link=\"pelvis\"/>\n"
                    "    <origin xyz=\"0.3 -0.1 1.0\" rpy=\"0 0.2 0.4\"/>\n  </joint>");
    const std::string path = ::testing::TempDir() + "mcpc_attached_" + type + ".urdf";
    std::ofstream(path) << urdf;
    std::string yaml = kHumanoid;
    yaml.replace(yaml.find("../models/mcpc_humanoid.urdf"),
                 std::string("../models/mcpc_humanoid.urdf").size(), path);
    const std::string imu = "imu: {link: chest,";
    ASSERT_NE(yaml.find(imu), std::string::npos);
    yaml.replace(yaml.find(imu), imu.size(), "imu: {link: world,");
    const DescribedRobot r(load_robot_description_string(yaml, "attached.yaml", kRobots));
    EXPECT_EQ(r.model().body_name(0), "pelvis") << type;
    expect_model_matches(r);
    const sim::RobotMjcf g = sim::make_robot_mjcf(r);
    Loaded l(g.xml);
    ASSERT_NE(l.m, nullptr) << type;
    EXPECT_EQ(mj_name2id(l.m, mjOBJ_BODY, "world"), 0) << type;  // MuJoCo's own world body
    const int pelvis = mj_name2id(l.m, mjOBJ_BODY, "pelvis");
    ASSERT_GE(pelvis, 1) << type;
    EXPECT_EQ(l.m->body_parentid[pelvis], 0) << type;
    EXPECT_EQ(l.m->jnt_type[l.m->body_jntadr[pelvis]], mjJNT_FREE) << type;
    const int site = mj_name2id(l.m, mjOBJ_SITE, "imu2");
    ASSERT_GE(site, 0) << type;
    EXPECT_EQ(l.m->site_bodyid[site], pelvis) << type;
  }
}

// A mesh named package://NAME/... is found without ROS: the package.xml naming NAME in the URDF's
// folder or one of its parents (the package's urdf/), or a folder NAME in ROS_PACKAGE_PATH.
TEST(RobotMjcf, PackageMeshesAreFoundWithoutRos) {
  const std::string ws = ::testing::TempDir() + "mcpc_package_test";
  const std::string pkg = ws + "/src/feet_pkg";
  ASSERT_EQ(std::system(("rm -rf '" + ws + "' && mkdir -p '" + pkg + "/urdf' '" + pkg +
                         "/meshes' '" + ws + "/elsewhere'")
                            .c_str()),
            0);
  std::ofstream(pkg + "/package.xml")
      << "<?xml version=\"1.0\"?>\n<package>\n  <name>\n    feet_pkg "
         "</name>\n</package>\n";
  std::ofstream(pkg + "/meshes/sole.stl")
      << "solid t\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 0.1 0 0\n"
         "   vertex 0 0.1 0\n  endloop\n endfacet\nendsolid t\n";
  std::ifstream in(std::string(MCPC_SOURCE_DIR) + "/examples/models/mcpc_humanoid.urdf");
  std::stringstream text;
  text << in.rdbuf();
  std::string urdf = text.str();
  const std::string link = "<link name=\"l_sole\">";
  const std::size_t at = urdf.find(link);
  ASSERT_NE(at, std::string::npos);
  urdf.insert(at + link.size(),
              "<visual><geometry><mesh filename=\"package://feet_pkg/meshes/sole.stl\"/>"
              "</geometry></visual><visual><geometry><mesh "
              "filename=\"package://no_such_pkg/meshes/sole.stl\"/></geometry></visual>");
  auto generate = [&](const std::string& urdf_path) {
    std::ofstream(urdf_path) << urdf;
    std::string yaml = kHumanoid;
    yaml.replace(yaml.find("../models/mcpc_humanoid.urdf"),
                 std::string("../models/mcpc_humanoid.urdf").size(), urdf_path);
    const DescribedRobot r(load_robot_description_string(yaml, "generated.yaml", kRobots));
    return sim::make_robot_mjcf(r);
  };
  // In the package: found through its parents' package.xml.
  sim::RobotMjcf g = generate(pkg + "/urdf/robot.urdf");
  EXPECT_NE(g.xml.find(pkg + "/meshes/sole.stl"), std::string::npos);
  ASSERT_EQ(g.notes.size(), 1u);  // the unknown package only, named
  EXPECT_NE(g.notes[0].find("no package.xml naming 'no_such_pkg'"), std::string::npos)
      << g.notes[0];
  // Outside it: not found, until ROS_PACKAGE_PATH names the workspace's src/.
  g = generate(ws + "/elsewhere/robot.urdf");
  EXPECT_EQ(g.xml.find("sole.stl"), std::string::npos);
  EXPECT_EQ(g.notes.size(), 2u);
  ASSERT_EQ(::setenv("ROS_PACKAGE_PATH", (ws + "/nothing:" + ws + "/src").c_str(), 1), 0);
  g = generate(ws + "/elsewhere/robot.urdf");
  ::unsetenv("ROS_PACKAGE_PATH");
  EXPECT_NE(g.xml.find(pkg + "/meshes/sole.stl"), std::string::npos);
  EXPECT_EQ(g.notes.size(), 1u);
  std::system(("rm -rf '" + ws + "'").c_str());
}

// MujocoRobot maps a generated model as it is (joints, servos, sites, sensors, geoms).
TEST(RobotMjcf, TheBackendMapsTheGeneratedModel) {
  const DescribedRobot r(load_robot_description_string(kHumanoid, "generated.yaml", kRobots));
  const sim::RobotMjcf g = sim::make_robot_mjcf(r);
  sim::MujocoRobotParams p;
  p.scene_xml = g.xml;
  for (int j = 0; j < r.model().num_joints(); ++j)
    p.joint_names.push_back(r.model().joint(j).name);
  p.ft_sites = g.ft_sites;
  p.imu_site = g.imu_site;
  p.limb_geoms = g.limb_geoms;
  EXPECT_EQ(g.ft_sites[3], "");  // the right hand has no sensor: its reading stays zero
  sim::MujocoRobot robot(p);
  SensorReadings s(robot.layout());
  robot.read(s);
  EXPECT_EQ(s.ft[3].force, Vector3d::Zero());
  EXPECT_GT(s.ft[2].force.norm(), 0.0);  // the left hand's weight
}

// Atlas v3 standing in the crouch of its description on a floor: the servos hold it for 3 s with
// both sole boxes flat on the ground (their four corners on the floor and on the support under
// each foot: 8 contacts each), the pelvis within 1 mm, and the ankle sensors carry the weight less
// the feet's.
TEST(RobotMjcf, AtlasStandsInItsPosture) {
  REQUIRE_ATLAS();
  const DescribedRobot r = DescribedRobot::from_file(atlas_file());
  const RobotModel& model = r.model();
  const sim::RobotMjcf g = sim::make_robot_mjcf(r);
  const motion::Motion stand = motion::load_motion_string(
      "name: stand\n"
      "contacts:\n  l: {position: [0, 0.089, 0]}\n  r: {position: [0, -0.089, 0]}\n"
      "limbs:\n  left_foot: [{start: 0, end: 3, contact: l}]\n"
      "  right_foot: [{start: 0, end: 3, contact: r}]\n",
      "stand.yaml");
  sim::SceneOptions so;
  so.robot_mjcf_text = g.xml;
  so.contact_class = g.contact_class;
  sim::MujocoRobotParams p;
  p.scene_xml = sim::make_scene(stand, so).xml;
  for (int j = 0; j < model.num_joints(); ++j)
    p.joint_names.push_back(model.joint(j).name);
  p.ft_sites = g.ft_sites;
  p.imu_site = g.imu_site;
  p.limb_geoms = g.limb_geoms;
  sim::MujocoRobot robot(p);
  // The posture with the soles on z = 0 (the crouch keeps them parallel to the pelvis).
  Kinematics kin(model);
  Configuration q(model.num_joints());
  q.joints = r.posture();
  kin.update(q);
  const Vector3d ls = kin.frame_pose(model.frame_index("l_sole")).position;
  EXPECT_LT((kin.frame_pose(model.frame_index("l_sole")).rotation - Matrix3d::Identity()).norm(),
            1e-12);
  q.base_position = Vector3d(0.0, -ls.y() + 0.089, -ls.z());
  robot.reset(q);
  JointCommands hold(robot.layout());
  for (int j = 0; j < model.num_joints(); ++j)
    hold.positions[static_cast<std::size_t>(j)] = q.joints(j);
  // Settling: the soles sink into the floor by the contacts' penetration (solref 5 ms), then rest.
  for (int k = 0; k < 250; ++k) {
    robot.write(hold);
    robot.advance();
  }
  const Vector3d p0 = robot.ground_truth().base_position;
  double drift = 0.0;
  for (int k = 0; k < 1500; ++k) {
    robot.write(hold);
    robot.advance();
    mcpc::test::keep_max(drift, (robot.ground_truth().base_position - p0).norm());
  }
  const sim::GroundTruth& gt = robot.ground_truth();
  EXPECT_EQ(gt.physics_warnings, 0);
  EXPECT_EQ(gt.foreign_contacts, 0);
  EXPECT_EQ(gt.limb_contacts[0], 8);
  EXPECT_EQ(gt.limb_contacts[1], 8);
  EXPECT_LT(drift, 1e-3);
  // The pelvis leans by the servos' deflection under the static torques (the knees carry about
  // 100 N m each, at kp = 30000 x 146.554 / 105 N m/rad: 2.4 mrad), not more than 5 mrad.
  EXPECT_LT(std::acos(std::min(1.0, gt.base_rotation(2, 2))), 5e-3);
  // At rest the ankle sensors read the floor's reaction less the feet's weight: sum f_z =
  // -(m - 2 m_foot) g in world axes (sensor frames: the feet, flat). Tolerance: the residual
  // accelerations of 3 s of holding, 0.2 % of the weight.
  SensorReadings s(robot.layout());
  robot.read(s);
  const double feet = r.payload_mass(0) + r.payload_mass(1);
  EXPECT_NEAR(r.payload_mass(0), 2.05, 1e-12);
  const double fz = s.ft[0].force.z() + s.ft[1].force.z();
  EXPECT_NEAR(fz, (model.total_mass() - feet) * 9.80665, 2e-3 * model.total_mass() * 9.80665);
}

TEST(RobotMjcf, RefusesWhatTheModelCannotHonour) {
  auto expect_error = [](const std::string& yaml, const std::string& key, const std::string& what) {
    try {
      const DescribedRobot r(load_robot_description_string(yaml, "generated.yaml", kRobots));
      sim::make_robot_mjcf(r);
      FAIL() << "accepted:\n" << yaml;
    } catch (const RobotDescriptionError& e) {
      EXPECT_NE(e.key().find(key), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).rfind("generated.yaml:", 0), 0u) << e.what();
    }
  };
  auto replace = [](std::string s, const std::string& from, const std::string& to) {
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  // A payload the simulated sensor would not carry.
  expect_error(replace(kHumanoid, "{link: l_hand, payload: subtree}",
                       "{link: l_wrist_r_link, payload: [l_hand]}"),
               "limbs.left_hand.ft.payload", "carries its subtree");
  // A sensor on the root link.
  expect_error(
      replace(kHumanoid, "{link: l_hand, payload: subtree}", "{link: pelvis, payload: subtree}"),
      "limbs.left_hand.ft.link", "is the root");
  // A grasp frame on a link that moves against the palm.
  expect_error(replace(kHumanoid, "grasp: {link: l_grasp}", "grasp: {link: l_wrist_p_link}"),
               "limbs.left_hand.grasp.link", "moves against");
  // No servos.
  expect_error(kHumanoid.substr(0, kHumanoid.find("servos:")), "servos", "needs the servo groups");
}

}  // namespace
