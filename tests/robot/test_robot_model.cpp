// URDF loader: the flat tree of a small fixture (lumping of fixed links, frames, lookups), the
// humanoid's structure, and rejection of malformed URDFs with clear messages.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "humanoid.hpp"

namespace mcpc::robot {
namespace {

std::string read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string fixture() { return read(test::robot_fixture("two_link.urdf")); }

std::string replaced(std::string s, const std::string& from, const std::string& to) {
  const auto pos = s.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos != std::string::npos) s.replace(pos, from.size(), to);
  return s;
}

/// Expects the loader to throw std::invalid_argument whose message contains `message` (or
/// `alternative`, for defects that urdfdom itself already refuses to parse).
void expect_rejected(const std::string& xml, const std::string& message,
                     const LoadOptions& options = {}, const std::string& alternative = "") {
  try {
    (void)RobotModel::from_urdf_string(xml, options);
    ADD_FAILURE() << "accepted, expected an error containing '" << message << "'";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    const bool found = what.find(message) != std::string::npos ||
                       (!alternative.empty() && what.find(alternative) != std::string::npos);
    EXPECT_TRUE(found) << "expected '" << message << "', got: " << what;
  }
}

TEST(RobotModel, FlatTreeOfTheFixture) {
  const RobotModel m = RobotModel::from_urdf_file(test::robot_fixture("two_link.urdf"));
  EXPECT_EQ(m.name(), "two_link");
  ASSERT_EQ(m.num_bodies(), 2);
  ASSERT_EQ(m.num_joints(), 1);
  EXPECT_EQ(m.num_velocities(), 7);
  EXPECT_EQ(m.num_frames(), 4);
  EXPECT_EQ(m.body(1).parent, 0);
  EXPECT_EQ(m.joint(0).name, "shoulder");
  EXPECT_EQ(m.joint(0).body, 1);
  EXPECT_EQ(m.joint(0).lower, -1.5);
  EXPECT_EQ(m.joint(0).upper, 2.0);
  EXPECT_EQ(m.joint(0).velocity, 3.0);
  EXPECT_EQ(m.joint(0).effort, 100.0);
  EXPECT_TRUE(m.body(1).axis.isApprox(Vector3d::UnitY()));
  EXPECT_TRUE(m.body(1).placement.position.isApprox(Vector3d(0, 0.2, 0)));
  // The fixed tool (1 kg, CoM (0.1, 0, 0) in a frame turned 90 deg about z and 0.3 m down) is
  // lumped into the arm: CoM of the arm body = (2 (0, 0, -0.1) + 1 (0, 0.1, -0.3)) / 3.
  EXPECT_NEAR(m.body(1).mass, 3.0, 1e-15);
  EXPECT_TRUE(m.body(1).com.isApprox(Vector3d(0.0, 0.1 / 3.0, -0.5 / 3.0), 1e-14));
  // Inertia about the lumped CoM (parallel-axis theorem worked by hand): tool inertia rotated
  // to diag(0.002, 0.001, 0.003); offsets d_arm = (0, -1/30, 1/15), d_tool = (0, 1/15, -2/15).
  const double ixx = 0.02 + 2.0 * (1.0 / 900 + 1.0 / 225) + 0.002 + (1.0 / 225 + 4.0 / 225);
  const double iyy = 0.02 + 2.0 * (1.0 / 225) + 0.001 + (4.0 / 225);
  const double izz = 0.01 + 2.0 * (1.0 / 900) + 0.003 + (1.0 / 225);
  const double iyz = -(2.0 * (-1.0 / 30) * (1.0 / 15) + 1.0 * (1.0 / 15) * (-2.0 / 15));
  EXPECT_NEAR(m.body(1).inertia(0, 0), ixx, 1e-14);
  EXPECT_NEAR(m.body(1).inertia(1, 1), iyy, 1e-14);
  EXPECT_NEAR(m.body(1).inertia(2, 2), izz, 1e-14);
  EXPECT_NEAR(m.body(1).inertia(1, 2), iyz, 1e-14);
  EXPECT_NEAR(m.body(1).inertia(0, 1), 0.0, 1e-14);
  EXPECT_NEAR(m.total_mass(), 6.0, 1e-14);
  // Frames: the tip sits 0.2 m along the tool's x, which is the arm's y.
  const int tip = m.frame_index("tip");
  EXPECT_EQ(m.frame(tip).body, 1);
  EXPECT_FALSE(m.frame(tip).has_inertial);
  EXPECT_TRUE(m.frame(tip).placement.position.isApprox(Vector3d(0, 0.2, -0.3), 1e-14));
  EXPECT_EQ(m.find_frame("nope"), -1);
  EXPECT_EQ(m.find_joint("shoulder"), 0);
  EXPECT_EQ(m.find_body("arm"), 1);
  EXPECT_THROW((void)m.frame_index("nope"), std::invalid_argument);
  EXPECT_THROW((void)m.joint_index("nope"), std::invalid_argument);
}

TEST(RobotModel, HumanoidStructure) {
  const RobotModel& m = test::humanoid();
  EXPECT_EQ(m.num_joints(), 29);  // 2 x 6 legs, 2 x 7 arms, 3 waist
  EXPECT_EQ(m.num_velocities(), 35);
  EXPECT_EQ(m.num_bodies(), 30);
  EXPECT_NEAR(m.total_mass(), 105.0, 1e-9);
  for (const char* f : {"l_sole", "r_sole", "l_palm", "r_palm", "l_grasp", "r_grasp", "imu"}) {
    EXPECT_GE(m.find_frame(f), 0) << f;
  }
  ASSERT_EQ(m.sensors().size(), 5u);
  EXPECT_EQ(m.sensors()[0].type, SensorType::kForceTorque);
  EXPECT_EQ(m.sensors()[4].type, SensorType::kImu);
  EXPECT_EQ(m.find_sensor("imu"), 4);
  // Bodies are ordered parents first.
  for (int b = 1; b < m.num_bodies(); ++b)
    EXPECT_LT(m.body(b).parent, b);
}

// Frame::parent is the URDF link tree, also inside a body (the F/T link and the sole below it are
// lumped into the ankle's body): what frame_on_chain() and the whole-body controller's limb checks
// (issue 30, item 8) use to tell what is distal to a sensor.
TEST(RobotModel, FramesKeepTheLinkTree) {
  const RobotModel& m = test::humanoid();
  EXPECT_EQ(m.frame(0).parent, -1);  // the root link
  for (int f = 1; f < m.num_frames(); ++f) {
    ASSERT_GE(m.frame(f).parent, 0) << m.frame(f).name;
    EXPECT_LT(m.frame(f).parent, f) << m.frame(f).name;  // parents first
  }
  const int ft = m.frame_index("l_ankle_ft"), sole = m.frame_index("l_sole");
  EXPECT_EQ(m.frame(sole).parent, ft);
  EXPECT_EQ(m.frame(ft).parent, m.frame_index("l_ankle_r_link"));
  EXPECT_EQ(m.frame(ft).body, m.frame(sole).body);  // one body, ordered by the tree
  EXPECT_TRUE(m.frame_on_chain(ft, sole));
  EXPECT_FALSE(m.frame_on_chain(sole, ft));
  EXPECT_TRUE(m.frame_on_chain(sole, sole));
  EXPECT_TRUE(m.frame_on_chain(0, m.frame_index("r_palm")));
  EXPECT_TRUE(m.frame_on_chain(m.frame_index("chest"), m.frame_index("l_grasp")));
  EXPECT_FALSE(m.frame_on_chain(m.frame_index("chest"), sole));
  EXPECT_FALSE(m.frame_on_chain(m.frame_index("r_ankle_ft"), sole));
  EXPECT_FALSE(m.frame_on_chain(m.frame_index("l_palm"), m.frame_index("l_grasp")));  // siblings
  EXPECT_FALSE(m.frame_on_chain(-1, sole));
  EXPECT_FALSE(m.frame_on_chain(ft, m.num_frames()));
}

TEST(RobotModel, RejectsMalformedUrdfs) {
  const std::string ok = fixture();
  EXPECT_NO_THROW((void)RobotModel::from_urdf_string(ok));
  expect_rejected("<robot name='x'><link name='a'>", "cannot parse");
  expect_rejected(ok.substr(0, ok.size() / 2), "cannot parse");
  EXPECT_THROW((void)RobotModel::from_urdf_file("/nonexistent.urdf"), std::invalid_argument);
  // Missing and zero masses.
  // A zero-mass link is fine when fixed children give its body mass; a massless body is not.
  EXPECT_NO_THROW((void)RobotModel::from_urdf_string(
      replaced(ok, R"(<mass value="2.0"/>)", R"(<mass value="0.0"/>)")));
  expect_rejected(replaced(replaced(ok, R"(<mass value="2.0"/>)", R"(<mass value="0.0"/>)"),
                           R"(<mass value="1.0"/>)", R"(<mass value="0.0"/>)"),
                  "link 'arm' (line 12): missing or zero mass");
  {
    std::string s = ok;
    const auto a = s.find("<link name=\"arm\">");
    const auto b = s.find("</link>", a);
    s.replace(a, b + 7 - a, "<link name=\"arm\"/>");
    // The lumped tool still gives the arm body mass: accepted. Without the tool it fails.
    EXPECT_NO_THROW((void)RobotModel::from_urdf_string(s));
    expect_rejected(replaced(s, R"(<mass value="1.0"/>)", R"(<mass value="0"/>)"),
                    "link 'arm' (line 12): missing or zero mass");
  }
  expect_rejected(replaced(ok, R"(<mass value="3.0"/>)", R"(<mass value="-3.0"/>)"),
                  "negative mass");
  // Non-positive-definite and non-physical inertias.
  expect_rejected(replaced(ok, R"(ixx="0.02" ixy="0")", R"(ixx="-0.02" ixy="0")"),
                  "link 'arm' (line 12): inertia is not positive definite");
  expect_rejected(replaced(ok, R"(ixx="0.03" ixy="0")", R"(ixx="0.03" ixy="0.1")"),
                  "link 'base' (line 5): inertia is not positive definite");
  expect_rejected(replaced(ok, R"(izz="0.05")", R"(izz="0.5")"), "not physical");
  // NaN or infinity anywhere (urdfdom would drop some, e.g. a NaN mass loses the <inertial>).
  expect_rejected(replaced(ok, R"(<origin xyz="0 0.2 0" rpy="0 0 0"/>)",
                           R"(<origin xyz="0 nan 0" rpy="0 0 0"/>)"),
                  "NaN");
  expect_rejected(replaced(ok, R"(<mass value="1.0"/>)", R"(<mass value="nan"/>)"), "NaN", {},
                  "cannot parse");
  expect_rejected(replaced(ok, R"(iyy="0.002")", R"(iyy="nan")"), "NaN");
  expect_rejected(replaced(ok, R"(lower="-1.5")", R"(lower="nan")"), "NaN");
  expect_rejected(replaced(ok, R"(effort="100")", R"(effort="inf")"), "NaN or infinite");
  expect_rejected(replaced(ok, R"(<axis xyz="0 1 0"/>)", R"(<axis xyz="0 nan 0"/>)"), "NaN", {},
                  "cannot parse");
  // Joints: revolute without <limit>, inverted limits, zero axis, unsupported type.
  expect_rejected(
      replaced(ok, R"(<limit lower="-1.5" upper="2.0" effort="100" velocity="3"/>)", ""),
      "cannot parse");
  expect_rejected(replaced(ok, R"(lower="-1.5" upper="2.0")", R"(lower="2.5" upper="2.0")"),
                  "joint 'shoulder' (line 27): invalid limits");
  expect_rejected(replaced(ok, R"(<axis xyz="0 1 0"/>)", R"(<axis xyz="0 0 0"/>)"),
                  "joint 'shoulder' (line 27): zero axis");
  expect_rejected(
      replaced(ok, R"(name="shoulder" type="revolute")", R"(name="shoulder" type="floating")"),
      "joint 'shoulder' (line 27): unsupported type");
  // Total mass and sensor frames.
  LoadOptions o;
  o.expected_total_mass = 10.0;
  expect_rejected(ok, "total mass 6 kg is far from the expected 10 kg", o);
  o.expected_total_mass = 6.1;  // within the default 5 %
  EXPECT_NO_THROW((void)RobotModel::from_urdf_string(ok, o));
  o = {};
  o.force_torque_frames = {"tip", "wrist"};
  expect_rejected(ok, "unknown sensor frame 'wrist'", o);
  o = {};
  o.imu_frames = {"imu"};
  expect_rejected(ok, "unknown sensor frame 'imu'", o);
  o = {};
  o.total_mass_tolerance = 0.0;
  expect_rejected(ok, "LoadOptions.total_mass_tolerance = 0: must be finite and > 0", o);
  o = {};
  o.min_body_mass = -1.0;
  expect_rejected(ok, "LoadOptions.min_body_mass = -1: must be finite and >= 0 [kg]", o);
}

// Some exporters put a massless "world" or "base_link" above the pelvis, joined by a floating
// or a fixed joint. Such an attachment root is no body: its child is the floating base, with the
// same bodies, joints, masses and frames as the URDF without it, and the root stays a frame of
// the base at the inverse of its joint's origin. A floating joint elsewhere, or below a root
// with mass, is refused.
TEST(RobotModel, AMasslessAttachmentRootIsAFrameOfTheBase) {
  const std::string ok = fixture();
  const RobotModel plain = RobotModel::from_urdf_string(ok);
  const std::string attach =
      R"(<link name="world"/>
  <joint name="attach" type="TYPE">
    <parent link="world"/>
    <child link="base"/>
    <origin xyz="0.1 -0.2 1.0" rpy="0 0 0.5"/>
  </joint>
  <link name="base">)";
  for (const std::string type : {"floating", "fixed"}) {
    std::string a = attach;
    a.replace(a.find("TYPE"), 4, type);
    const RobotModel m = RobotModel::from_urdf_string(replaced(ok, R"(<link name="base">)", a));
    ASSERT_EQ(m.num_bodies(), plain.num_bodies()) << type;
    EXPECT_EQ(m.body_name(0), "base") << type;
    EXPECT_EQ(m.num_joints(), plain.num_joints()) << type;
    EXPECT_EQ(m.total_mass(), plain.total_mass()) << type;
    EXPECT_TRUE(m.body(0).com.isApprox(plain.body(0).com, 1e-15)) << type;
    ASSERT_EQ(m.num_frames(), plain.num_frames() + 1) << type;
    for (int f = 0; f < plain.num_frames(); ++f) {
      EXPECT_EQ(m.frame(f).name, plain.frame(f).name) << type;
      EXPECT_TRUE(m.frame(f).placement.position.isApprox(plain.frame(f).placement.position))
          << type;
    }
    const int w = m.find_frame("world");
    ASSERT_GE(w, 0) << type;
    EXPECT_EQ(m.frame(w).body, 0) << type;
    // The base at (0.1, -0.2, 1) turned 0.5 rad about z in the root: the root at the inverse.
    const Eigen::Matrix3d r = Eigen::AngleAxisd(0.5, Vector3d::UnitZ()).toRotationMatrix();
    EXPECT_TRUE(m.frame(w).placement.rotation.isApprox(r.transpose(), 1e-15)) << type;
    EXPECT_TRUE(
        m.frame(w).placement.position.isApprox(-(r.transpose() * Vector3d(0.1, -0.2, 1.0)), 1e-15))
        << type;
  }
  // A root with mass keeps its floating joint refused; so does a floating joint further down.
  std::string heavy = attach;
  heavy.replace(heavy.find("TYPE"), 4, "floating");
  heavy.replace(heavy.find(R"(<link name="world"/>)"), 20,
                R"(<link name="world"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" )"
                R"(ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>)");
  expect_rejected(replaced(ok, R"(<link name="base">)", heavy), "joint 'attach'");
  expect_rejected(
      replaced(ok, R"(name="shoulder" type="revolute")", R"(name="shoulder" type="floating")"),
      "the child of a massless root link by a floating or fixed joint");
}

// urdfdom drops an <inertial> whose numbers it cannot read with only a console message, so the
// model loaded lighter (10 kg instead of 40.5). The numeric attributes are checked before urdfdom
// whatever whitespace precedes them, and must be complete numbers; masses whose sum overflows are
// refused too.
TEST(RobotModel, NumbersUrdfdomWouldDropAreRejected) {
  const std::string ok = fixture();
  const std::string tool_mass = R"(<mass value="1.0"/>)";
  expect_rejected(replaced(ok, tool_mass, "<mass\tvalue=\"nan\"/>"), "NaN");
  expect_rejected(replaced(ok, tool_mass, "<mass\n      value=\"nan\"/>"), "NaN");
  expect_rejected(replaced(ok, tool_mass, R"(<mass value = "nan"/>)"), "NaN");
  expect_rejected(replaced(ok, tool_mass, R"(<mass value="30,5"/>)"),
                  "attribute value=\"30,5\" of <mass> at line 22 is not a number");
  expect_rejected(replaced(ok, tool_mass, R"(<mass value="1.0kg"/>)"), "is not a number");
  expect_rejected(replaced(ok, R"(<origin xyz="0.2 0 0" rpy="0 0 0"/>)",
                           "<origin\txyz=\"0.2 0\" rpy=\"0 0 0\"/>"),
                  "has 2 numbers, 3 expected");
  expect_rejected(replaced(ok, R"(iyy="0.002")", "iyy=\"0.002 0.001\""), "has 2 numbers");
  // urdfdom splits lists at spaces only; a tab inside a list is a token it cannot read.
  expect_rejected(replaced(ok, R"(<origin xyz="0.1 0 0" rpy="0 0 0"/>)",
                           "<origin xyz=\"0.1\t0 0\" rpy=\"0 0 0\"/>"),
                  "is not a number");
  // Numbers in any form urdfdom reads are still accepted.
  const RobotModel m = RobotModel::from_urdf_string(
      replaced(replaced(ok, tool_mass, "<mass\tvalue=\"+1e0\"/>"), R"(<axis xyz="0 1 0"/>)",
               R"(<axis xyz="  0  1 0 "/>)"));
  EXPECT_DOUBLE_EQ(m.total_mass(), 6.0);
  // 1e308 kg twice: each is finite, their sum is not.
  expect_rejected(replaced(replaced(ok, tool_mass, R"(<mass value="1e308"/>)"),
                           R"(<mass value="2.0"/>)", R"(<mass value="1e308"/>)"),
                  "overflow");
}

// TinyXML (urdfdom's parser) recurses once per nested element: 50 000 nested elements (a
// 350 KB file) overflowed the stack with SIGSEGV. The depth is bounded before parsing, the
// way TinyXML counts it (comments and CDATA do not nest; an unknown element does).
TEST(RobotModel, RejectsDeepNestingBeforeParsing) {
  const std::string ok = fixture();
  const std::string body = ok.substr(ok.find("<link name=\"base\">"));  // links .. </robot>
  auto nested = [&](int levels, const std::string& open, const std::string& close) {
    std::string x = "<?xml version=\"1.0\"?>\n<robot name=\"deep\">";
    for (int i = 0; i < levels; ++i)
      x += open;
    for (int i = 0; i < levels; ++i)
      x += close;
    return x + body;
  };
  // <robot> is level 1: 63 more levels are the most a URDF may have.
  EXPECT_NO_THROW(
      (void)RobotModel::from_urdf_string(nested(kMaxUrdfDepth - 1, "<extension>", "</extension>")));
  expect_rejected(nested(kMaxUrdfDepth, "<extension>", "</extension>"), "nested deeper than 64");
  expect_rejected(nested(50000, "<a>", "</a>"), "nested deeper than 64");
  expect_rejected(nested(50000, "<a x='>'>", "</a>"), "nested deeper than 64");
  // Markup that does not nest in TinyXML does not count.
  EXPECT_NO_THROW((void)RobotModel::from_urdf_string(nested(1000, "<!-- <a> -->", "")));
  EXPECT_NO_THROW((void)RobotModel::from_urdf_string(nested(1000, "<a/>", "")));
  // A tag the scan cannot read is rejected instead of being guessed at (TinyXML would accept
  // the unquoted value and nest on).
  expect_rejected(nested(50000, "<a x=1>", "</a>"), "malformed tag");
}

// Joints that do not form a tree are refused before urdfdom builds them: urdfdom owns children
// through shared pointers, so a loop leaked its links (fuzz_urdf, reproducer in
// tests/fuzz/corpus/urdf/regression_kinematic_loop: "tool" mounted on "tip" and "tip" on "tool"),
// a loop below a root made the loader walk forever, and a link with two parent joints was loaded
// twice (three 1 kg links loaded as four frames and 4 kg). The message names the joints and lines.
TEST(RobotModel, JointsThatDoNotFormATreeAreRejected) {
  const std::string ok = fixture();
  // The fuzz finding: tool_mount reversed (tip -> tool), so tool and tip are each other's parent.
  const std::string loop = replaced(ok, R"(<parent link="arm"/>
    <child link="tool"/>)",
                                    R"(<parent link="tip"/>
    <child link="tool"/>)");
  expect_rejected(loop, "joint 'tip_mount' (line 39) closes a kinematic loop: link 'tip'");
  // A loop with no root at all (urdfdom itself fails, after building the loop).
  const std::string link = R"(<inertial><mass value="1"/>
      <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial>)";
  expect_rejected("<robot name='r'>\n<link name='a'>" + link + "</link>\n<link name='b'>" + link +
                      "</link>\n<joint name='ab' type='fixed'><parent link='a'/>"
                      "<child link='b'/></joint>\n<joint name='ba' type='fixed'>"
                      "<parent link='b'/><child link='a'/></joint>\n</robot>",
                  "joint 'ba' (line 7) closes a kinematic loop: link 'a'");
  // A link that is its own parent.
  expect_rejected(replaced(ok, R"(<parent link="tool"/>)", R"(<parent link="tip"/>)"),
                  "joint 'tip_mount' (line 39) closes a kinematic loop: link 'tip'");
  // Two parent joints: tool on the arm and on the base (urdfdom accepts it).
  expect_rejected(replaced(ok, "</robot>", R"(<joint name="extra" type="fixed"><parent link="base"/>
    <child link="tool"/></joint>
</robot>)"),
                  "link 'tool' is the child of joint 'tool_mount' (line 34) and of joint "
                  "'extra' (line 44)");
  // Names are compared as urdfdom reads them: entities decoded ("t&#105;p" is "tip").
  expect_rejected(replaced(loop, R"(<child link="tip"/>)", R"(<child link="t&#105;p"/>)"),
                  "closes a kinematic loop");
  // <joint> elements that are not children of <robot> (transmissions, extensions) are not part
  // of the tree: a "loop" among them is not one.
  const std::string transmission = R"(<transmission name="t"><joint name="x">
      <parent link="tip"/><child link="base"/></joint></transmission>
</robot>)";
  const RobotModel m = RobotModel::from_urdf_string(replaced(ok, "</robot>", transmission));
  EXPECT_DOUBLE_EQ(m.total_mass(), 6.0);
  EXPECT_EQ(m.num_frames(), 4);
}

// Issue 11 item 5: an error about a robot file names the file, the line and the element or
// attribute ("urdf: /tmp/x.urdf: link 'arm' (line 12): negative mass -2"). Each row breaks the
// fixture in one place and loads it from a file. Defects that only urdfdom detects (a revolute
// joint without <limit>, a joint naming a link that does not exist) have no line in mcpc's
// message: urdfdom prints its own diagnosis to the console and returns nothing mcpc can point at.
TEST(RobotModel, FileErrorsNameTheFileLineAndElement) {
  const std::string ok = fixture();
  struct Row {
    const char* from;
    const char* to;
    const char* says;  // with the line and the element or attribute
  };
  const Row rows[] = {
      {R"(<mass value="3.0"/>)", R"(<mass value="-3.0"/>)", "link 'base' (line 5): negative mass"},
      {R"(<mass value="1.0"/>)", R"(<mass value="nan"/>)",
       "attribute value=\"nan\" of <mass> at line 22 contains NaN"},
      {R"(ixx="0.02" ixy="0")", R"(ixx="-0.02" ixy="0")",
       "link 'arm' (line 12): inertia is not positive definite"},
      {R"(lower="-1.5" upper="2.0")", R"(lower="2.5" upper="2.0")",
       "joint 'shoulder' (line 27): invalid limits"},
      {R"(<axis xyz="0 1 0"/>)", R"(<axis xyz="0 0 0"/>)", "joint 'shoulder' (line 27): zero axis"},
      {R"(<axis xyz="0 1 0"/>)", R"(<axis xyz="0 1"/>)",
       "attribute xyz=\"0 1\" of <axis> at line 31 has 2 numbers"},
      {R"(effort="100")", R"(effort="-100")",
       "joint 'shoulder' (line 27): invalid velocity 3 or effort -100"},
      {R"(name="shoulder" type="revolute")", R"(name="shoulder" type="floating")",
       "joint 'shoulder' (line 27): unsupported type"},
      {R"(<origin xyz="0 0 -0.3")", R"(<origin xyz="0 0 -0.3e")",
       "attribute xyz=\"0 0 -0.3e\" of <origin> at line 37 is not a number"},
      {R"(<parent link="tool"/>)", R"(<parent link="tip"/>)",
       "joint 'tip_mount' (line 39) closes a kinematic loop"},
      {R"(<link name="tip"/>)", R"(<link name="tip" x=1/>)", "malformed tag at line 26"},
      {R"(<limit lower="-1.5" upper="2.0" effort="100" velocity="3"/>)", "",
       "cannot parse (malformed URDF"},  // urdfdom: no line
  };
  const std::string path = ::testing::TempDir() + "broken.urdf";
  for (const Row& row : rows) {
    SCOPED_TRACE(row.to);
    {
      std::ofstream out(path);
      out << replaced(ok, row.from, row.to);
    }
    try {
      (void)RobotModel::from_urdf_file(path);
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.rfind("urdf: " + path + ": ", 0), 0u) << what;
      EXPECT_NE(what.find(row.says), std::string::npos) << what;
    }
  }
  // Both masses of the arm body gone: the body is named at its link's line.
  {
    std::ofstream out(path);
    out << replaced(replaced(ok, R"(<mass value="2.0"/>)", R"(<mass value="0.0"/>)"),
                    R"(<mass value="1.0"/>)", R"(<mass value="0.0"/>)");
  }
  try {
    (void)RobotModel::from_urdf_file(path);
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("urdf: " + path + ": link 'arm' (line 12): missing", 0),
              0u)
        << e.what();
  }
  try {
    (void)RobotModel::from_urdf_file("/nonexistent/robot.urdf");
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "urdf: /nonexistent/robot.urdf: cannot open");
  }
  // Options are the caller's, not the file's: named as such, whatever the file.
  LoadOptions o;
  o.total_mass_tolerance = -1.0;
  try {
    (void)RobotModel::from_urdf_file("/nonexistent/robot.urdf", o);
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("LoadOptions.total_mass_tolerance = ", 0), 0u)
        << e.what();
  }
}

// A URDF is read only up to kMaxUrdfBytes: /dev/zero used to be read until memory ran out.
TEST(RobotModel, RejectsAnOversizedFileWithoutReadingItAll) {
  expect_rejected(std::string(kMaxUrdfBytes + 1, ' '), "bytes");
  try {
    (void)RobotModel::from_urdf_file("/dev/zero");
    ADD_FAILURE() << "/dev/zero accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("larger than"), std::string::npos) << e.what();
  }
}

TEST(RobotModel, NeutralJointsRespectLimits) {
  std::string s = replaced(fixture(), R"(lower="-1.5" upper="2.0")", R"(lower="0.5" upper="2.0")");
  const RobotModel m = RobotModel::from_urdf_string(s);
  EXPECT_EQ(m.neutral_joints()(0), 0.5);
  EXPECT_EQ(m.neutral_configuration().joints(0), 0.5);
}

}  // namespace
}  // namespace mcpc::robot
