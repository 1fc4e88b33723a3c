// Robot description files (mcpc/robot/robot_description.hpp): the mcpc humanoid's, the loader's
// errors (file, line, key) for every key and for unknown names, locked joints and added frames
// against the kinematics of the plain URDF, the solved crouch, and the motion fit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "common/keep_max.hpp"
#include "common/transformed_motion.hpp"
#include "mcpc/control/described_robot.hpp"
#include "mcpc/motion/motion_file.hpp"
#include "mcpc/motion/motion_fit.hpp"
#include "mcpc/motion/to_contact.hpp"
#include "mcpc/robot/kinematics.hpp"
#include "mcpc/robot/robot_description.hpp"
#include "mcpc/sim/robot_motion_fit.hpp"

namespace {

using namespace mcpc;
using namespace mcpc::robot;

const std::string kRobots = std::string(MCPC_SOURCE_DIR) + "/examples/robots";
const std::string kUrdf = std::string(MCPC_SOURCE_DIR) + "/examples/models/mcpc_humanoid.urdf";

// A valid description of the humanoid with extra frames (line numbers in the comments).
const std::string kBase =
    "name: test\n"                                                                   // 1
    "urdf: ../models/mcpc_humanoid.urdf\n"                                           // 2
    "limbs:\n"                                                                       // 3
    "  left_foot:\n"                                                                 // 4
    "    end: {link: l_ankle_r_link, position: [0.02, 0, -0.1], name: lsole}\n"      // 5
    "    contact: {size: [0.24, 0.14]}\n"                                            // 6
    "    ft: {link: l_ankle_ft, payload: subtree}\n"                                 // 7
    "  right_foot:\n"                                                                // 8
    "    end: {link: r_sole}\n"                                                      // 9
    "    ft: {link: r_ankle_ft, payload: [r_sole]}\n"                                // 10
    "  left_hand:\n"                                                                 // 11
    "    end: {link: l_palm}\n"                                                      // 12
    "    grasp: {link: l_hand, position: [0, -0.04, -0.1], rpy_deg: [0, 90, 90]}\n"  // 13
    "imu: {link: chest, position: [0, 0, 0.2], name: body_imu}\n"                    // 14
    "posture:\n"                                                                     // 15
    "  joints: {l_elbow_p: -0.6, r_elbow_p: -0.6}\n"                                 // 16
    "  crouch:\n"                                                                    // 17
    "    com_height: 0.9\n"                                                          // 18
    "    direction: {l_hip_p: -0.5, l_knee_p: 1, l_ankle_p: -0.5, r_hip_p: -0.5, "
    "r_knee_p: 1, r_ankle_p: -0.5}\n";  // 19

RobotDescription parse(const std::string& yaml) {
  return load_robot_description_string(yaml, "test.yaml", kRobots);
}

// Loading (and resolving against the URDF) must fail at this line with a key containing `key`
// and a message containing `what`.
void expect_error(const std::string& yaml, int line, const std::string& key,
                  const std::string& what = "") {
  try {
    DescribedRobot r(parse(yaml));
    FAIL() << "accepted:\n" << yaml;
  } catch (const RobotDescriptionError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(e.key().find(key), std::string::npos) << e.what();
    const std::string prefix = "test.yaml:" + std::to_string(line) + ": ";
    EXPECT_EQ(std::string(e.what()).rfind(prefix, 0), 0u) << e.what();
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) s.replace(at, from.size(), to);
  return s;
}

TEST(RobotDescription, TheHumanoidsFileGivesItsFramesPostureAndPayloads) {
  const DescribedRobot r = DescribedRobot::from_file(kRobots + "/mcpc_humanoid.yaml");
  const RobotModel& m = r.model();
  EXPECT_EQ(m.num_joints(), 29);
  // Every frame is a URDF link: nothing added, the names of WholeBodyControllerParams' defaults.
  EXPECT_EQ(r.end_frame(0), "l_sole");
  EXPECT_EQ(r.ft_frame(1), "r_ankle_ft");
  EXPECT_EQ(r.grasp_frame(2), "l_grasp");
  EXPECT_EQ(r.imu_frame(), "imu");
  EXPECT_EQ(r.payload(0), std::vector<std::string>{"l_sole"});
  EXPECT_EQ(r.payload(3), std::vector<std::string>{"r_hand"});
  // URDF masses: sole plate 0.6 kg, hand 0.9 kg (scripts/gen_humanoid_model.py).
  EXPECT_EQ(r.payload_mass(0), 0.6);
  EXPECT_EQ(r.payload_mass(2), 0.9);
  // The crouch of docs/robot.md: CoM 0.9487 m above the soles (4 digits there).
  EXPECT_NEAR(r.com_height(), 0.9487, 5e-5);
  EXPECT_EQ(r.posture()(m.find_joint("l_knee_p")), 0.84);
  EXPECT_EQ(r.posture()(m.find_joint("r_shoulder_r")), -0.2);
  EXPECT_EQ(r.posture()(m.find_joint("waist_y")), 0.0);
  // Composite inertia of docs/robot.md: [[20.52, 0, 1.41], [0, 18.48, 0], [1.41, 0, 3.28]].
  const Matrix3d i = r.composite_inertia();
  EXPECT_NEAR(i(0, 0), 20.52, 0.005);
  EXPECT_NEAR(i(1, 1), 18.48, 0.005);
  EXPECT_NEAR(i(2, 2), 3.28, 0.005);
  EXPECT_NEAR(i(0, 2), 1.41, 0.005);
  // The planner keeps the README's inertia; the gain rule's factor is exactly 1 (105.000 kg).
  EXPECT_EQ(r.planner_inertia(), Vector3d(15.0, 13.0, 3.5));
  EXPECT_EQ(r.gain_scale(), 1.0);
  EXPECT_TRUE(sim::robot_motion_fit(r).identity());
}

TEST(RobotDescription, FramesWithPosesAreAddedAtTheirPoses) {
  const DescribedRobot r(parse(kBase));
  const RobotModel& m = r.model();
  ASSERT_EQ(r.end_frame(0), "lsole");
  EXPECT_EQ(r.grasp_frame(2), "left_hand_grasp");
  EXPECT_EQ(r.imu_frame(), "body_imu");
  // The added sole frame coincides with the URDF's l_sole (0.02 ahead of, 0.1 below the ankle
  // axes, scripts/gen_humanoid_model.py), and the added grasp and IMU frames with l_grasp and
  // imu, at random configurations.
  Kinematics kin(m);
  Configuration q(m.num_joints());
  for (int k = 0; k < 20; ++k) {
    q.joints = Eigen::VectorXd::Random(m.num_joints());
    q.base_rotation = so3::exp(Vector3d::Random());
    q.base_position = Vector3d::Random();
    kin.update(q);
    for (const auto& [added, link] : {std::pair<const char*, const char*>{"lsole", "l_sole"},
                                      {"left_hand_grasp", "l_grasp"},
                                      {"body_imu", "imu"}}) {
      const Pose a = kin.frame_pose(m.frame_index(added)), b = kin.frame_pose(m.frame_index(link));
      EXPECT_LT((a.position - b.position).norm(), 1e-12) << added;
      EXPECT_LT((a.rotation - b.rotation).norm(), 1e-12) << added;
    }
  }
  // subtree of l_ankle_ft: the sole plate.
  EXPECT_EQ(r.payload(0), std::vector<std::string>{"l_sole"});
  EXPECT_EQ(r.payload_mass(0), 0.6);
  EXPECT_TRUE(r.description().limbs[0].payload_subtree);
}

TEST(RobotDescription, TheCrouchReachesItsCoMHeight) {
  const DescribedRobot r(parse(kBase));
  EXPECT_NEAR(r.com_height(), 0.9, 1e-9);
  const RobotModel& m = r.model();
  const Eigen::VectorXd& q = r.posture();
  // Along the direction: knee = -2 hip = -2 ankle, both legs alike.
  EXPECT_GT(q(m.find_joint("l_knee_p")), 0.84);  // deeper than the humanoid's crouch (0.9487 m)
  EXPECT_NEAR(q(m.find_joint("l_hip_p")), -0.5 * q(m.find_joint("l_knee_p")), 1e-15);
  EXPECT_EQ(q(m.find_joint("r_knee_p")), q(m.find_joint("l_knee_p")));
  EXPECT_EQ(q(m.find_joint("l_elbow_p")), -0.6);
  // Independently: FK of the posture.
  Kinematics kin(m);
  Configuration c(m.num_joints());
  c.joints = q;
  kin.update(c);
  const double feet = 0.5 * (kin.frame_pose(m.frame_index("l_sole")).position.z() +
                             kin.frame_pose(m.frame_index("r_sole")).position.z());
  EXPECT_NEAR(kin.com().z() - feet, 0.9, 1e-9);
}

TEST(RobotDescription, LockedJointsAreRigidAtTheirValue) {
  const std::string yaml = kBase + "lock: {waist_y: 0.3, l_wrist_y: -0.5}\n";
  const DescribedRobot r(parse(yaml));
  const RobotModel& m = r.model();
  const RobotModel plain = RobotModel::from_urdf_file(kUrdf);
  ASSERT_EQ(m.num_joints(), plain.num_joints() - 2);
  EXPECT_LT(m.find_joint("waist_y"), 0);
  EXPECT_LT(m.find_joint("l_wrist_y"), 0);
  EXPECT_NEAR(m.total_mass(), plain.total_mass(), 1e-12);
  Kinematics kl(m), kp(plain);
  Configuration ql(m.num_joints()), qp(plain.num_joints());
  for (int k = 0; k < 20; ++k) {
    qp.joints = Eigen::VectorXd::Random(plain.num_joints());
    qp.joints(plain.find_joint("waist_y")) = 0.3;
    qp.joints(plain.find_joint("l_wrist_y")) = -0.5;
    for (int j = 0; j < m.num_joints(); ++j)
      ql.joints(j) = qp.joints(plain.find_joint(m.joint(j).name));
    kl.update(ql);
    kp.update(qp);
    for (const char* f : {"l_palm", "l_grasp", "chest", "r_sole", "imu"}) {
      EXPECT_LT(
          (kl.frame_pose(m.frame_index(f)).position - kp.frame_pose(plain.frame_index(f)).position)
              .norm(),
          1e-12)
          << f;
      EXPECT_LT(
          (kl.frame_pose(m.frame_index(f)).rotation - kp.frame_pose(plain.frame_index(f)).rotation)
              .norm(),
          1e-12)
          << f;
    }
    EXPECT_LT((kl.com() - kp.com()).norm(), 1e-12);
    EXPECT_LT((kl.composite_inertia_com() - kp.composite_inertia_com()).norm(), 1e-10);
  }
}

TEST(RobotDescription, AHandTakesFreeRotationsOnlyWhenItsFileSaysSo) {
  const DescribedRobot plain(parse(kBase));
  const DescribedRobot takes(parse(replace(kBase, "    end: {link: l_palm}\n",
                                           "    end: {link: l_palm}\n    free_rotation: true\n")));
  WholeBodyControllerParams a, b;
  apply_robot_description(plain, a);
  apply_robot_description(takes, b);
  EXPECT_FALSE(a.limbs[2].free_rotation);
  EXPECT_TRUE(b.limbs[2].free_rotation);
  EXPECT_FALSE(b.limbs[3].free_rotation);
}

TEST(RobotDescription, MalformedFilesReportFileLineAndKey) {
  // Top level and types.
  expect_error(kBase + "colour: red\n", 20, "colour", "unknown key");
  expect_error(kBase + "name: again\n", 20, "name", "duplicate");
  expect_error(replace(kBase, "name: test\n", ""), 1, "name", "missing");
  expect_error(replace(kBase, "urdf: ../models/mcpc_humanoid.urdf", "urdf: nowhere.urdf"), 2,
               "urdf", "cannot open");
  expect_error(replace(kBase, "imu: {link: chest, position: [0, 0, 0.2], name: body_imu}\n", ""), 1,
               "imu", "missing");
  expect_error("name: x\nurdf: a.urdf\nlimbs: [1, 2]\n", 3, "limbs", "map");
  expect_error("- 1\n", 1, "(top level)", "map");
  expect_error("name: [unclosed\n", 2, "(syntax)");
  // Limbs.
  expect_error(replace(kBase, "  left_foot:", "  left_fot:"), 4, "limbs.left_fot", "unknown key");
  expect_error(replace(kBase, "    end: {link: r_sole}\n", ""), 8, "limbs.right_foot.end",
               "missing");
  expect_error(replace(kBase, "{link: r_sole}", "{link: r_sol}"), 9, "limbs.right_foot.end.link",
               "not a link");
  expect_error(replace(kBase, "{link: r_sole}", "{link: r_sole, colour: 1}"), 9,
               "limbs.right_foot.end.colour", "unknown key");
  expect_error(replace(kBase, "position: [0.02, 0, -0.1]", "position: [0.02, 0]"), 5,
               "limbs.left_foot.end.position", "3 numbers");
  expect_error(replace(kBase, "position: [0.02, 0, -0.1]", "position: [0.02, x, 0]"), 5,
               "limbs.left_foot.end.position", "number");
  expect_error(replace(kBase, "rpy_deg: [0, 90, 90]", "rpy_deg: [0, 90, 90], rpy: [0, 0, 0]"), 13,
               "limbs.left_hand.grasp.rpy", "not both");
  expect_error(replace(kBase, "{size: [0.24, 0.14]}", "{size: [0.24, -0.14]}"), 6,
               "limbs.left_foot.contact.size", "> 0");
  expect_error(replace(kBase, "{size: [0.24, 0.14]}", "{polygon: [[0, 0], [0, 1], [1, 0]]}"), 6,
               "limbs.left_foot.contact.polygon", "counter-clockwise");
  expect_error(replace(kBase, "{size: [0.24, 0.14]}", "{size: [1, 1], polygon: [[0, 0]]}"), 6,
               "limbs.left_foot.contact", "not both");
  expect_error(replace(kBase, "ft: {link: l_ankle_ft, payload: subtree}", "ft: {link: l_ankle_ft}"),
               7, "limbs.left_foot.ft.payload", "missing");
  expect_error(replace(kBase, "ft: {link: l_ankle_ft, payload: subtree}",
                       "ft: {link: l_ankel_ft, payload: subtree}"),
               7, "limbs.left_foot.ft.link", "not a link");
  expect_error(replace(kBase, "payload: [r_sole]", "payload: [r_sol]"), 10,
               "limbs.right_foot.ft.payload", "not a link");
  // A payload link without mass is an error, not nothing to compensate.
  expect_error(replace(kBase, "payload: [r_sole]", "payload: [r_ankle_ft]"), 10,
               "limbs.right_foot.ft.payload", "has no mass");
  expect_error(replace(kBase, "payload: [r_sole]", "payload: [r_knee_p_link]"), 10,
               "limbs.right_foot.ft.payload", "not below the sensor");
  expect_error(replace(kBase, "payload: [r_sole]", "payload: [r_sole, r_sole]"), 10,
               "limbs.right_foot.ft.payload", "twice");
  expect_error(replace(kBase, "rpy_deg: [0, 90, 90]}", "rpy_deg: [0, 90, 90], width: 0}"), 13,
               "limbs.left_hand.grasp.width", "> 0");
  expect_error(
      replace(kBase, "    end: {link: l_palm}\n", "    end: {link: l_palm}\n    grip: 1\n"), 13,
      "limbs.left_hand.grip", "unknown key");
  expect_error(replace(kBase, "    end: {link: l_palm}\n",
                       "    end: {link: l_palm}\n    free_rotation: maybe\n"),
               13, "limbs.left_hand.free_rotation", "true or false");
  expect_error(replace(kBase, "    end: {link: r_sole}\n",
                       "    end: {link: r_sole}\n    free_rotation: true\n"),
               10, "limbs.right_foot.free_rotation", "unknown key");
  // Frame names.
  expect_error(replace(kBase, "name: lsole", "name: l_knee_p_link"), 5, "limbs.left_foot.end.link",
               "a link of the URDF already");
  expect_error(replace(kBase, "name: lsole", "name: body_imu"), 5, "limbs.left_foot.end.link",
               "also used by imu.link");
  expect_error(replace(kBase, ", name: body_imu}", "}"), 14, "imu.link", "a link of the URDF");
  // IMU.
  expect_error(replace(kBase, "imu: {link: chest,", "imu: {link: chestt,"), 14, "imu.link",
               "not a link");
  // Posture.
  expect_error(replace(kBase, "l_elbow_p: -0.6,", "l_elbow: -0.6,"), 16, "posture.joints.l_elbow",
               "not a movable joint");
  expect_error(replace(kBase, "l_elbow_p: -0.6,", "l_elbow_p: 0.6,"), 16,
               "posture.joints.l_elbow_p", "outside the joint's limits");
  expect_error(replace(kBase, "l_elbow_p: -0.6,", "l_elbow_p: .nan,"), 16,
               "posture.joints.l_elbow_p", "finite");
  expect_error(replace(kBase, "com_height: 0.9", "com_height: 0.2"), 18,
               "posture.crouch.com_height", "not reached");
  expect_error(replace(kBase, "com_height: 0.9", "com_height: -1"), 18, "posture.crouch.com_height",
               "> 0");
  expect_error(replace(kBase, "l_hip_p: -0.5,", "l_hip_pp: -0.5,"), 19,
               "posture.crouch.direction.l_hip_pp", "not a movable joint");
  expect_error(replace(kBase, "    com_height: 0.9\n", ""), 17, "posture.crouch.com_height",
               "missing");
  // Locks.
  expect_error(kBase + "lock: {waist: 0}\n", 20, "lock.waist", "not a movable joint");
  expect_error(kBase + "lock: {l_elbow_p: 0}\n", 16, "posture.joints.l_elbow_p", "is locked");
  expect_error(kBase + "lock: {waist_y: 3}\n", 20, "lock.waist_y", "outside its limits");
  // Servos.
  const std::string servos = "servos:\n  - {joints: ['*'], like: leg}\n";  // lines 20-21
  EXPECT_NO_THROW(DescribedRobot(parse(kBase + servos)));
  expect_error(kBase + "servos:\n  - {joints: ['*_leg'], like: leg}\n", 21, "servos[0]",
               "matches no");
  expect_error(kBase + "servos:\n  - {joints: ['l_*'], like: leg}\n", 20, "servos",
               "in no servo group");
  expect_error(
      kBase + "servos:\n  - {joints: ['*'], like: leg}\n  - {joints: [waist_y], like: arm}\n", 22,
      "servos[1]", "also in");
  expect_error(kBase + "servos:\n  - {joints: ['*'], like: tail}\n", 21, "servos[0].like",
               "leg, waist");
  expect_error(kBase + "servos:\n  - {joints: ['*'], kp: 100}\n", 21, "servos[0].kd", "missing");
  expect_error(kBase + "servos:\n  - {joints: ['*'], kp: -100, kd: 1}\n", 21, "servos[0].kp",
               "> 0");
  expect_error(kBase + "servos: []\n", 20, "servos", "non-empty");
  // Contact, MuJoCo, motion fit, planner.
  expect_error(kBase + "contact: {condim: 5}\n", 20, "contact.condim", "1, 3, 4 or 6");
  expect_error(kBase + "contact: {solref: [0.005]}\n", 20, "contact.solref", "2 numbers");
  expect_error(kBase + "contact: {friction: [0, 0, 0]}\n", 20, "contact.friction", "> 0");
  expect_error(kBase + "mujoco: {limb_geoms: {left_foot: [a]}}\n", 20, "mujoco.limb_geoms",
               "only with mujoco.model");
  expect_error(kBase + "mujoco: {meshes: all}\n", 20, "mujoco.meshes", "visual, collision");
  expect_error(kBase + "mujoco: {model: a.xml, limb_geoms: {left_fot: [a]}}\n", 20,
               "mujoco.limb_geoms.left_fot", "unknown key");
  expect_error(kBase + "motion_fit: {com_height: 0}\n", 20, "motion_fit.com_height", "> 0");
  expect_error(kBase + "motion_fit: {spacing: 0.2}\n", 20, "motion_fit.spacing", "unknown key");
  expect_error(kBase + "planner: {inertia: [1, 2]}\n", 20, "planner.inertia", "3 numbers");
  expect_error(kBase + "planner: {inertia: [1, 2, 0]}\n", 20, "planner.inertia", "> 0");
  expect_error(kBase + "damping: {foot_contact_kd: [1, 2, 3]}\n", 20, "damping.foot_contact_kd",
               "6 numbers");
  expect_error(kBase + "damping: {foot_contact_kd: [1, 1, 1, 1, 1, 0]}\n", 20,
               "damping.foot_contact_kd", "> 0");
  expect_error(kBase + "damping: {hand_contact_kd: 1}\n", 20, "damping.hand_contact_kd",
               "unknown key");
  expect_error(kBase + "damping: 5\n", 20, "damping", "map");
}

// A dummy link between two joints without mass (l_ankle_p_link, between the ankle's pitch and
// roll): refused, with the two ways out in the message; one of them, the description making one
// of its two joints rigid (lock), loads: the link joins a body with mass. The URDF's names are
// checked before its masses, so the lock is seen at all.
TEST(RobotDescription, AMasslessDummyLinkLoadsWithOneOfItsJointsLocked) {
  std::ifstream in(kUrdf);
  std::stringstream text;
  text << in.rdbuf();
  std::string urdf = text.str();
  const std::size_t link = urdf.find("<link name=\"l_ankle_p_link\">");
  ASSERT_NE(link, std::string::npos);
  const std::size_t a = urdf.find("<inertial>", link), b = urdf.find("</inertial>", link);
  ASSERT_LT(a, b);
  urdf.erase(a, b + std::string("</inertial>").size() - a);
  const std::string path = ::testing::TempDir() + "dummy_ankle.urdf";
  std::ofstream(path) << urdf;
  const std::string yaml = replace(kBase, "urdf: ../models/mcpc_humanoid.urdf", "urdf: " + path);
  expect_error(yaml, 2, "urdf", "'l_ankle_p_link' (line");
  try {
    DescribedRobot r(parse(yaml));
  } catch (const RobotDescriptionError& e) {
    EXPECT_NE(std::string(e.what()).find("the description's lock"), std::string::npos) << e.what();
  }
  const DescribedRobot plain(parse(kBase));
  const DescribedRobot locked(parse(yaml + "lock: {l_ankle_r: 0}\n"));
  EXPECT_EQ(locked.model().num_joints(), plain.model().num_joints() - 1);
  // The same robot but for the 0.8 kg the URDF lost.
  EXPECT_NEAR(locked.model().total_mass(), plain.model().total_mass() - 0.8, 1e-12);
  std::remove(path.c_str());
}

TEST(RobotDescription, ServoClassesScaleWithTheMass) {
  const DescribedRobot r(parse(kBase + "servos:\n  - {joints: ['*'], like: leg, kd: 7}\n"));
  const double s = std::round(r.model().total_mass() * 1000.0) / 1000.0 / kReferenceMass;
  EXPECT_EQ(r.gain_scale(), s);
  const DescribedRobot::Servo v = r.servo(0);
  EXPECT_EQ(v.kp, s * 30000.0);
  EXPECT_EQ(v.kd, 7.0);  // an explicit value overrides the class
  EXPECT_EQ(v.armature, s * 1.2);
  EXPECT_EQ(v.damping, s * 20.0);
}

TEST(RobotDescription, TheControllerTakesFramesInertiaAndTheGainRule) {
  const DescribedRobot r(parse(kBase));
  WholeBodyControllerParams p;
  apply_robot_description(r, p);
  EXPECT_EQ(p.limbs[0].end, "lsole");
  EXPECT_EQ(p.limbs[0].ft, "l_ankle_ft");
  EXPECT_EQ(p.limbs[0].payload, std::vector<std::string>{"l_sole"});
  EXPECT_EQ(p.limbs[2].grasp, "left_hand_grasp");
  EXPECT_EQ(p.limbs[2].ft, "");   // no sensor in the description
  EXPECT_EQ(p.limbs[3].end, "");  // no right hand
  EXPECT_EQ(p.estimator.imu_frame, "body_imu");
  EXPECT_EQ(p.controller.planner.mass, r.model().total_mass());
  // No planner.inertia in the file: the composite inertia in the posture.
  EXPECT_EQ(p.controller.planner.inertia, r.composite_inertia().diagonal());
  // The humanoid's URDF: 105.000 kg, s = 1, the paper's gains as they are.
  const WholeBodyControllerParams paper;
  EXPECT_EQ(p.controller.feedback.kp, paper.controller.feedback.kp);
  EXPECT_EQ(p.validator.max_force, paper.validator.max_force);
  // Another mass: everything sized by force scales with it.
  WholeBodyControllerParams q = WholeBodyControllerParams{};
  q.controller.feedback = CentroidalFeedbackParams::ladder();
  scale_gains(q, 1.4);
  EXPECT_EQ(q.controller.feedback.kp, 1.4 * CentroidalFeedbackParams::ladder().kp);
  EXPECT_EQ(q.controller.feedback.kd, 1.4 * CentroidalFeedbackParams::ladder().kd);
  EXPECT_EQ(q.controller.damping.limbs[2].contact.kd, 1.4 * DampingGains::contact_phase().kd);
  EXPECT_EQ(q.controller.damping.limbs[0].non_contact.ks,
            1.4 * DampingGains::non_contact_phase().ks);
  EXPECT_EQ(q.controller.damping.limbs[0].contact.kf, DampingGains::contact_phase().kf);
  EXPECT_EQ(q.validator.max_force, 1.4 * paper.validator.max_force);
  EXPECT_EQ(q.validator.max_moment, 1.4 * paper.validator.max_moment);
  // damping.foot_contact_kd replaces both feet's contact-phase K_d as given (not scaled); the
  // hands keep Table II's times the rule.
  const DescribedRobot rd(parse(kBase + "damping: {foot_contact_kd: [1, 2, 3, 4, 5, 6]}\n"));
  WholeBodyControllerParams pd;
  apply_robot_description(rd, pd);
  const Vector6d kd = (Vector6d() << 1, 2, 3, 4, 5, 6).finished();
  EXPECT_EQ(pd.controller.damping.limbs[0].contact.kd, kd);
  EXPECT_EQ(pd.controller.damping.limbs[1].contact.kd, kd);
  EXPECT_EQ(pd.controller.damping.limbs[2].contact.kd,
            rd.gain_scale() * DampingGains::contact_phase().kd);
  EXPECT_EQ(pd.controller.damping.limbs[0].non_contact.kd,
            rd.gain_scale() * DampingGains::non_contact_phase().kd);
  // The humanoid's own file gives a controller that resolves every frame.
  const DescribedRobot h = DescribedRobot::from_file(kRobots + "/mcpc_humanoid.yaml");
  WholeBodyControllerParams ph;
  apply_robot_description(h, ph);
  HalLayout layout;
  layout.num_joints = h.model().num_joints();
  EXPECT_NO_THROW(WholeBodyController(h.model(), layout, ph));
}

TEST(RobotDescription, GlobMatches) {
  EXPECT_TRUE(glob_match("l_leg_*", "l_leg_kny"));
  EXPECT_TRUE(glob_match("*_wr*", "l_arm_wrx"));
  EXPECT_TRUE(glob_match("*", ""));
  EXPECT_TRUE(glob_match("a*b*c", "aXbYbZc"));
  EXPECT_FALSE(glob_match("l_leg_*", "r_leg_kny"));
  EXPECT_FALSE(glob_match("a*b", "aXbY"));
  EXPECT_FALSE(glob_match("", "a"));
}

// The motion fit: what moves with the robot and what stays with the environment.
TEST(MotionFit, MovesTheRobotsPartsAndKeepsTheEnvironment) {
  const motion::Motion ladder =
      motion::load_motion_file(std::string(MCPC_SOURCE_DIR) + "/examples/motions/ladder.yaml");
  motion::MotionFit fit;
  fit.com_offset = 0.07;
  fit.foot_y_scale = 0.89;
  fit.hand_z_offset = 0.3;  // surfaces only: the ladder's hands grasp
  fit.hand_y_offset = 0.3;
  fit.hand_x_offset = 0.3;
  fit.grasp_z_offset = 0.05;
  fit.grasp_y_offset = 0.02;
  fit.sole = {{-0.1315, -0.065}, {0.1315, -0.065}, {0.1315, 0.065}, {-0.1315, 0.065}};
  ASSERT_FALSE(fit.identity());
  const motion::Motion f = motion::fit_motion(ladder, fit);
  EXPECT_EQ(f.reference.vertical_offset, ladder.reference.vertical_offset + 0.07);
  for (int l = 0; l < kNumStandardLimbs; ++l) {
    const auto& a = ladder.sequence.phases(l);
    const auto& b = f.sequence.phases(l);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t p = 0; p < a.size(); ++p) {
      EXPECT_EQ(a[p].start, b[p].start);
      EXPECT_EQ(a[p].end, b[p].end);
      if (a[p].kind != motion::PhaseKind::kContact) continue;
      const motion::ContactSpec& c0 = a[p].contact;
      const motion::ContactSpec& c1 = b[p].contact;
      if (is_hand(l)) {
        EXPECT_NEAR(c1.pose.position.z(), c0.pose.position.z() + 0.05, 1e-15);
        EXPECT_NEAR(std::abs(c1.pose.position.y()), std::abs(c0.pose.position.y()) + 0.02, 1e-15);
        EXPECT_EQ(c1.pose.position.x(), c0.pose.position.x());
        continue;
      }
      // Feet: y scaled; a full sole becomes the robot's; the 75 mm toe strips on the rungs stay
      // where they are in the world along x (the rung), 75 mm deep, against the sole's front edge.
      EXPECT_NEAR(c1.pose.position.y(), 0.89 * c0.pose.position.y(), 1e-15);
      double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9, w0 = 1e9, w1 = -1e9;
      for (int k = 0; k < c1.num_vertices; ++k) {
        const Vector3d v = c1.vertex_frames[static_cast<std::size_t>(k)].position;
        x0 = std::min(x0, v.x());
        mcpc::test::keep_max(x1, v.x());
        y0 = std::min(y0, v.y());
        mcpc::test::keep_max(y1, v.y());
      }
      for (int k = 0; k < c0.num_vertices; ++k) {
        const Vector3d v = c0.pose.act(c0.vertex_frames[static_cast<std::size_t>(k)].position);
        w0 = std::min(w0, v.x());
        mcpc::test::keep_max(w1, v.x());
      }
      EXPECT_NEAR(y0, -0.065, 1e-15);
      EXPECT_NEAR(y1, 0.065, 1e-15);
      EXPECT_NEAR(x1, 0.1315, 1e-15);
      if (c0.pose.position.z() == 0.0) {  // on the ground: the whole sole
        EXPECT_NEAR(x0, -0.1315, 1e-15);
        EXPECT_EQ(c1.pose.position.x(), c0.pose.position.x());
      } else {  // a rung
        EXPECT_NEAR(x1 - x0, 0.075, 1e-12);
        EXPECT_NEAR(c1.pose.position.x() + x0, w0, 1e-12);
        EXPECT_NEAR(c1.pose.position.x() + x1, w1, 1e-12);
      }
    }
  }
}

TEST(MotionFit, WallsTakeTheHandShiftsAndBarsTheGraspShifts) {
  // scaffold_wall's palms are surfaces: they move by hand_*, not grasp_*. A description's grasp
  // shifts default to its hand shifts, and are their own when given.
  const motion::Motion wall = motion::load_motion_file(std::string(MCPC_SOURCE_DIR) +
                                                       "/examples/motions/scaffold_wall.yaml");
  motion::MotionFit fit;
  fit.hand_x_offset = -0.15;
  fit.hand_y_offset = 0.1;
  fit.grasp_x_offset = 0.4;
  fit.grasp_y_offset = 0.4;
  fit.grasp_z_offset = 0.4;
  const motion::Motion f = motion::fit_motion(wall, fit);
  const auto& a = wall.sequence.phases(2);
  const auto& b = f.sequence.phases(2);
  ASSERT_EQ(a[0].kind, motion::PhaseKind::kContact);
  const Vector3d d = b[0].contact.pose.position - a[0].contact.pose.position;
  EXPECT_NEAR(d.x(), -0.15, 1e-15);
  EXPECT_NEAR(d.y(), 0.1, 1e-15);  // the left wall, away from the middle
  EXPECT_NEAR(d.z(), 0.0, 1e-15);
  const std::string fitted = kBase +
                             "motion_fit: {hand_forward_offset: -0.15, hand_lateral_offset: 0.1, "
                             "hand_height_offset: 0.02}\n";
  const DescribedRobot r1(parse(fitted));
  EXPECT_EQ(r1.fit_grasp_forward_offset(), -0.15);
  EXPECT_EQ(r1.fit_grasp_lateral_offset(), 0.1);
  EXPECT_EQ(r1.fit_grasp_height_offset(), 0.02);
  const DescribedRobot r2(
      parse(replace(fitted, "hand_height_offset: 0.02}",
                    "hand_height_offset: 0.02, grasp_forward_offset: 0, grasp_lateral_offset: "
                    "0.01, grasp_height_offset: -0.03}")));
  EXPECT_EQ(r2.fit_grasp_forward_offset(), 0.0);
  EXPECT_EQ(r2.fit_grasp_lateral_offset(), 0.01);
  EXPECT_EQ(r2.fit_grasp_height_offset(), -0.03);
  EXPECT_EQ(sim::robot_motion_fit(r2).grasp_y_offset, 0.01);
}

// A negative lateral offset moves the hands toward the middle plane, by as much as a positive one
// moves them away (copysign took only its size: -0.1 and +0.1 moved the walls out alike).
TEST(MotionFit, ANegativeLateralOffsetMovesTheHandsIn) {
  const motion::Motion wall = motion::load_motion_file(std::string(MCPC_SOURCE_DIR) +
                                                       "/examples/motions/scaffold_wall.yaml");
  for (const double out : {0.1, -0.1, -0.05}) {
    motion::MotionFit fit;
    fit.hand_y_offset = out;
    const motion::Motion f = motion::fit_motion(wall, fit);
    for (int l = 2; l < 4; ++l) {
      for (std::size_t p = 0; p < wall.sequence.phases(l).size(); ++p) {
        const motion::LimbPhase& a = wall.sequence.phases(l)[p];
        if (a.kind != motion::PhaseKind::kContact) continue;
        const double y = a.contact.pose.position.y();
        const double fy = f.sequence.phases(l)[p].contact.pose.position.y();
        EXPECT_NEAR(std::abs(fy) - std::abs(y), out, 1e-15) << out << " limb " << l << " " << p;
        EXPECT_EQ(fy > 0.0, y > 0.0);  // the same side
      }
    }
  }
}

// A grasp held the other way round along its bar (MotionFit::reverse_grasps): its frame turned
// half a turn about z, its position and every other contact kept, and its wrench cone the same
// set of generators in the world (3 or 4 points around the bar, 4 ridges each), so the centroidal
// problem cannot tell the two apart.
TEST(MotionFit, AReversedGraspIsTheSameBarTheOtherWayRound) {
  for (const char* name : {"handrail_stairs", "ladder"}) {
    const motion::Motion m = motion::load_motion_file(std::string(MCPC_SOURCE_DIR) +
                                                      "/examples/motions/" + name + ".yaml");
    motion::MotionFit fit;
    fit.reverse_grasps[2] = true;
    EXPECT_FALSE(fit.identity());
    const motion::Motion f = motion::fit_motion(m, fit);
    int grasps = 0;
    for (int l = 0; l < kNumStandardLimbs; ++l) {
      const auto& a = m.sequence.phases(l);
      const auto& b = f.sequence.phases(l);
      ASSERT_EQ(a.size(), b.size()) << name << " " << l;
      for (std::size_t k = 0; k < a.size(); ++k) {
        if (a[k].kind != motion::PhaseKind::kContact) continue;
        const motion::ContactSpec& ca = a[k].contact;
        const motion::ContactSpec& cb = b[k].contact;
        EXPECT_LT((ca.pose.position - cb.pose.position).norm(),
                  1e-12);  // the stance frame's rounding
        const bool turned = l == 2 && ca.kind == motion::ContactKind::kGrasp;
        const Matrix3d expect =
            turned ? Matrix3d(ca.pose.rotation * Vector3d(-1.0, -1.0, 1.0).asDiagonal())
                   : ca.pose.rotation;
        EXPECT_LT((cb.pose.rotation - expect).norm(), 1e-15) << name << " " << l << " " << k;
        if (!turned) continue;
        ++grasps;
        const contact::Contact ga = sim::to_contact(ca, l), gb = sim::to_contact(cb, l);
        ASSERT_EQ(ga.num_generators(), gb.num_generators());
        const int n = ga.num_generators();
        Eigen::MatrixXd wa(6, n), wb(6, n);
        ga.world_generators(Vector3d::Zero(), wa);
        gb.world_generators(Vector3d::Zero(), wb);
        // Every generator of one is a generator of the other (rounding of the two rotations).
        for (int i = 0; i < n; ++i) {
          double nearest = 1e9;
          for (int j = 0; j < n; ++j)
            nearest = std::min(nearest, (wa.col(i) - wb.col(j)).norm());
          EXPECT_LT(nearest, 1e-14 * (1.0 + wa.col(i).norm())) << name << " " << k << " " << i;
        }
      }
    }
    EXPECT_GT(grasps, 0) << name;
  }
}

TEST(MotionFit, TheIdentityFitChangesNothing) {
  const motion::Motion walk =
      motion::load_motion_file(std::string(MCPC_SOURCE_DIR) + "/examples/motions/walk_flat.yaml");
  const DescribedRobot r = DescribedRobot::from_file(kRobots + "/mcpc_humanoid.yaml");
  const motion::Motion f = motion::fit_motion(walk, sim::robot_motion_fit(r));
  EXPECT_EQ(f.reference.vertical_offset, walk.reference.vertical_offset);
  for (int l = 0; l < 2; ++l) {
    const auto& a = walk.sequence.phases(l);
    const auto& b = f.sequence.phases(l);
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t p = 0; p < a.size(); ++p) {
      EXPECT_EQ(a[p].contact.pose.position, b[p].contact.pose.position);
      for (int k = 0; k < a[p].contact.num_vertices; ++k) {
        EXPECT_EQ(a[p].contact.vertex_frames[static_cast<std::size_t>(k)].position,
                  b[p].contact.vertex_frames[static_cast<std::size_t>(k)].position);
      }
    }
  }
}

// A motion turned about the vertical and moved (scripts/transform_motion.py) fits as the motion
// fitted then turned and moved: the fit works in the motion's stance frame, not the world's.
motion::Motion turned(const motion::Motion& m, double yaw, const Vector3d& move) {
  return test::transformed(m, yaw, move);
}

TEST(MotionFit, TurnedAndMovedMotionsFitTheSame) {
  motion::MotionFit fit;
  fit.com_offset = 0.11;
  fit.foot_y_scale = 0.89;
  fit.hand_z_offset = fit.grasp_z_offset = 0.05;
  fit.hand_y_offset = fit.grasp_y_offset = 0.1;
  fit.hand_x_offset = fit.grasp_x_offset = -0.15;
  fit.sole = {{-0.0835, -0.065}, {0.1795, -0.065}, {0.1795, 0.065}, {-0.0835, 0.065}};
  // Positions 100 m from the origin carry ~1.4e-14 m of rounding per operation; a few dozen
  // operations stay far below 1e-11 m. A world-frame fit errs by centimetres (foot_y_scale
  // about the wrong line, hand offsets along the wrong axes).
  constexpr double kTol = 1e-11;
  const Vector3d move(100.0, -100.0, 0.0);
  for (const char* name : {"walk_flat", "walk_stairs", "ladder", "handrail_stairs", "scaffold_wall",
                           "hands_support_swing", "moving_floors"}) {
    const motion::Motion m = motion::load_motion_file(std::string(MCPC_SOURCE_DIR) +
                                                      "/examples/motions/" + name + ".yaml");
    for (const double deg : {30.0, 137.0}) {
      SCOPED_TRACE(std::string(name) + " turned " + std::to_string(deg) + " deg");
      const double yaw = deg * M_PI / 180.0;
      const motion::Motion a = motion::fit_motion(turned(m, yaw, move), fit);
      const motion::Motion b = turned(motion::fit_motion(m, fit), yaw, move);
      const motion::Motion f = motion::fit_motion(m, fit);
      EXPECT_EQ(a.reference.vertical_offset, b.reference.vertical_offset);
      int hands_moved = 0;
      for (int l = 0; l < kNumStandardLimbs; ++l) {
        const auto& pa = a.sequence.phases(l);
        const auto& pb = b.sequence.phases(l);
        ASSERT_EQ(pa.size(), pb.size());
        for (std::size_t p = 0; p < pa.size(); ++p) {
          if (pa[p].kind != motion::PhaseKind::kContact) continue;
          const motion::ContactSpec& ca = pa[p].contact;
          const motion::ContactSpec& cb = pb[p].contact;
          EXPECT_LT((ca.pose.position - cb.pose.position).norm(), kTol) << limb_name(l) << " " << p;
          EXPECT_LT((ca.pose.rotation - cb.pose.rotation).norm(), 1e-13);
          ASSERT_EQ(ca.num_vertices, cb.num_vertices);
          for (int k = 0; k < ca.num_vertices; ++k) {
            const auto ki = static_cast<std::size_t>(k);
            EXPECT_LT((ca.vertex_frames[ki].position - cb.vertex_frames[ki].position).norm(), kTol);
          }
          // The fit did something to check: a hand moved by the offsets.
          const motion::ContactSpec& c0 = m.sequence.phases(l)[p].contact;
          const motion::ContactSpec& c1 = f.sequence.phases(l)[p].contact;
          if (is_hand(l) && (c1.pose.position - c0.pose.position).norm() > 0.1) ++hands_moved;
        }
      }
      const bool has_hands = !m.sequence.phases(2).empty() || !m.sequence.phases(3).empty();
      if (has_hands) {
        EXPECT_GT(hands_moved, 0);
      }
    }
  }
}

}  // namespace
