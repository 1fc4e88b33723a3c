#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "common/keep_max.hpp"
#include "mcpc/control/motion_input.hpp"
#include "mcpc/motion/motion_file.hpp"
#include "mcpc/preview/centroidal_planner.hpp"

namespace {

using mcpc::Limb;
using mcpc::Vector3d;
using namespace mcpc::motion;

std::string motion_path(const std::string& name) {
  return std::string(MCPC_SOURCE_DIR) + "/examples/motions/" + name + ".yaml";
}

// Loading must fail with this line and a key containing `key`.
void expect_error(const std::string& yaml, int line, const std::string& key) {
  try {
    load_motion_string(yaml, "test.yaml");
    FAIL() << "accepted:\n" << yaml;
  } catch (const MotionFileError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_NE(e.key().find(key), std::string::npos) << e.what();
    const std::string prefix = "test.yaml:" + std::to_string(line) + ": ";
    EXPECT_EQ(std::string(e.what()).rfind(prefix, 0), 0u) << e.what();
  }
}

const char* kMinimal =
    "name: minimal\n"                                                     // 1
    "contacts:\n"                                                         // 2
    "  a: {position: [0, 0.1, 0]}\n"                                      // 3
    "  b: {position: [0, -0.1, 0]}\n"                                     // 4
    "limbs:\n"                                                            // 5
    "  left_foot:\n"                                                      // 6
    "    - {start: 0, end: 2, contact: a}\n"                              // 7
    "  right_foot:\n"                                                     // 8
    "    - {start: 0, end: 1, contact: b}\n"                              // 9
    "    - {start: 1, end: 1.5, swing: {height: 0.05}}\n"                 // 10
    "    - {start: 1.5, end: 2, contact: {position: [0.2, -0.1, 0]}}\n";  // 11

std::string with_line(int line, const std::string& replacement) {
  std::string s = kMinimal;
  size_t pos = 0;
  for (int i = 1; i < line; ++i)
    pos = s.find('\n', pos) + 1;
  const size_t end = s.find('\n', pos);
  return s.substr(0, pos) + replacement + s.substr(end);
}

TEST(MotionFile, MinimalLoads) {
  const Motion m = load_motion_string(kMinimal);
  EXPECT_EQ(m.name, "minimal");
  EXPECT_TRUE(m.sequence.finalized());
  EXPECT_EQ(m.sequence.phases(mcpc::to_index(Limb::kRightFoot)).size(), 3u);
  EXPECT_DOUBLE_EQ(m.sequence.phases(1)[1].swing.height, 0.05);
  EXPECT_DOUBLE_EQ(m.sequence.phases(1)[2].contact.friction, 0.6);  // documented default
}

TEST(MotionFile, AFreeRotationIsDeclaredPerContactAndReachesTheLimbTargets) {
  // free_rotation: false unless a contact says so; the limb's target carries it in the contact
  // and on the swing to that contact (MotionInput), and not where the target is another's.
  const Motion m = load_motion_string(with_line(
      11, "    - {start: 1.5, end: 2, contact: {position: [0.2, -0.1, 0], free_rotation: true}}"));
  EXPECT_FALSE(m.sequence.phases(1)[0].contact.free_rotation);
  EXPECT_TRUE(m.sequence.phases(1)[2].contact.free_rotation);
  mcpc::sim::MotionInput input(m);
  EXPECT_FALSE(input.update(0.5).limbs[1].free_rotation);
  EXPECT_TRUE(input.update(1.25).limbs[1].free_rotation);  // the swing to it
  EXPECT_TRUE(input.update(1.75).limbs[1].free_rotation);
  EXPECT_FALSE(input.update(1.75).limbs[0].free_rotation);
  expect_error(with_line(3, "  a: {position: [0, 0.1, 0], free_rotation: sometimes}"), 3,
               "contacts.a.free_rotation");
}

TEST(MotionFile, MalformedFilesReportLineAndKey) {
  expect_error(with_line(3, "  a: {position: [0, 0.1]}"), 3, "contacts.a.position");
  expect_error(with_line(3, "  a: {position: [0, 0.1, 0], mu: -0.6}"), 3, "contacts.a.mu");
  expect_error(with_line(3, "  a: {position: [0, 0.1, 0], mu: abc}"), 3, "contacts.a.mu");
  expect_error(with_line(3, "  a: {position: [0, 0.1, 0], mue: 0.6}"), 3, "contacts.a.mue");
  expect_error(with_line(3, "  a: {position: [0, 0.1, 0], kind: glue}"), 3, "contacts.a.kind");
  expect_error(with_line(3, "  a: {position: [0, 0.1, 0], margin: 0.2}"), 3, "contacts.a");
  expect_error(with_line(7, "    - {start: 0, contact: a}"), 7, "limbs.left_foot[0].end");
  expect_error(with_line(7, "    - {start: 0, end: 2, contact: zz}"), 7,
               "limbs.left_foot[0].contact");
  expect_error(with_line(6, "  left_knee:"), 6, "limbs.left_knee");
  // Sequence errors map back to the phase's line: overlap, backwards time, missing target.
  expect_error(with_line(10, "    - {start: 0.9, end: 1.5, swing: true}"), 10,
               "limbs.right_foot[1]");
  expect_error(with_line(10, "    - {start: 1, end: 0.5, swing: true}"), 10, "limbs.right_foot[1]");
  expect_error(with_line(11, "    - {start: 1.6, end: 2, contact: b}"), 10, "limbs.right_foot[1]");
  // No support: every limb in the air from 1 s to 1.5 s.
  expect_error(with_line(7,
                         "    - {start: 0, end: 1, contact: a}\n"
                         "    - {start: 1.5, end: 2, contact: a}"),
               5, "limbs");
  // YAML syntax error: line of the parser.
  expect_error(with_line(4, "  b: {position: [0, -0.1, 0]"), 5, "(syntax)");
  expect_error("name: x\n", 1, "limbs");
}

// Integers where integers are meant: points_around: 1e300 or -1e19 was cast to int (undefined;
// "points_around = -2147483648"), 3.99 was truncated to 3, and grasp_points: 1e10 in the
// defaults was blamed on the line of a contact using it (or not noticed at all).
TEST(MotionFile, IntegersMustBeIntegersInRange) {
  for (const char* v : {"1e300", "-1e19", "3.99", "5", "2"}) {
    expect_error(with_line(3, std::string("  a: {kind: grasp, position: [0, 0.1, 0], "
                                          "points_around: ") +
                                  v + "}"),
                 3, "contacts.a.points_around");
  }
  expect_error(with_line(1, "defaults: {grasp_points: 1e10}"), 1, "defaults.grasp_points");
  expect_error(with_line(1, "defaults: {grasp_points: 3.5}"), 1, "defaults.grasp_points");
  const Motion m = load_motion_string(
      with_line(3, "  a: {kind: grasp, position: [0, 0.1, 0], points_around: 3.0}"));
  EXPECT_EQ(m.sequence.phases(0)[0].contact.num_vertices, 6);  // 2 x 3 points
}

// yaml-cpp keeps both entries of a repeated key and the loader read the first: the second was
// ignored without a word, in a contact, in the named contacts and in the limbs.
TEST(MotionFile, DuplicateKeysAreErrors) {
  expect_error(with_line(3, "  a: {position: [0, 0.1, 0], position: [5, 5, 5]}"), 3,
               "contacts.a.position");
  expect_error(with_line(4, "  a: {position: [0, -0.1, 0]}"), 4, "contacts.a");
  expect_error(with_line(8, "  left_foot:"), 8, "limbs.left_foot");
  expect_error(with_line(10, "    - {start: 1, end: 1.5, end: 1.6, swing: true}"), 10,
               "limbs.right_foot[1].end");
}

// Environment motions of 1e308 loaded and gave non-finite poses (pose_at, velocity_at).
TEST(MotionFile, MovingContactsKeepFinitePoses) {
  expect_error(with_line(3,
                         "  a: {position: [0, 0.1, 0], moving: {translation: [1e308, 0, 0], "
                         "period: 2}}"),
               3, "contacts.a");
  expect_error(with_line(3,
                         "  a: {position: [0, 0.1, 0], moving: {rotation_deg: [1e308, 0, 0], "
                         "period: 2}}"),
               3, "contacts.a");
  expect_error(with_line(3,
                         "  a: {position: [0, 0.1, 0], moving: {rotation_deg: [181, 0, 0], "
                         "period: 2}}"),
               3, "contacts.a");
  expect_error(with_line(3,
                         "  a: {position: [0, 0.1, 0], moving: {translation: [0.02, 0, 0], "
                         "period: 1e-308}}"),
               3, "contacts.a");
  const Motion m = load_motion_string(
      with_line(3,
                "  a: {position: [0, 0.1, 0], moving: {translation: [0.02, 0, 0], "
                "rotation_deg: [180, 0, 0], period: 2}}"));
  const ContactSpec& c = m.sequence.phases(0)[0].contact;
  for (double t = 0.0; t < 2.0; t += 0.1) {
    EXPECT_TRUE(c.pose_at(t).position.allFinite() && c.pose_at(t).rotation.allFinite()) << t;
    EXPECT_TRUE(c.velocity_at(t).allFinite()) << t;
  }
}

// Issue 11 item 5: every key of the format (docs/motion.md), set to an invalid value in turn,
// fails with the file, the line of the offending value and the full key path of it, in the
// message ("keys.yaml:18: contacts.a.margin: ...") and in line() / key(). kEveryKey uses every
// key once; each row changes one substring of one line.
const char* kEveryKey =
    "name: keys\n"                                                                            // 1
    "description: every key of the format\n"                                                  // 2
    "centroidal_only: false\n"                                                                // 3
    "defaults: {mu: 0.6, margin: 0.0, size: [0.24, 0.14], swing_height: 0.1, grasp_radius: "  //
    "0.02, grasp_width: 0.08, grasp_points: 4}\n"                                             // 4
    "reference:\n"                                                                            // 5
    "  rule: support_centre\n"                                                                // 6
    "  vertical_offset: 0.0\n"                                                                // 7
    "  inward_offset: 0.0\n"                                                                  // 8
    "  ladder_centre: [0, 0]\n"                                                               // 9
    "  ladder_forward: [1, 0]\n"                                                              // 10
    "  ladder_behind: 0.0\n"                                                                  // 11
    "  ladder_forward_offset: 0.0\n"                                                          // 12
    "  ladder_offset_on_hand_swing_only: false\n"                                             // 13
    "  euler_keyframes:\n"                                                                    // 14
    "    - {t: 0, rpy_deg: [0, 0, 0]}\n"                                                      // 15
    "    - {t: 1, rpy: [0, 0, 0]}\n"                                                          // 16
    "contacts:\n"                                                                             // 17
    "  a: {position: [0, 0.1, 0], rpy: [0, 0, 0], mu: 0.6, margin: 0.01, size: [0.24, 0.14], "  //
    "centre: [0, 0]}\n"                                                                        // 18
    "  b: {kind: surface, position: [0, -0.1, 0], rpy_deg: [0, 0, 0], vertices: [[-0.1, "      //
    "-0.05], [0.1, -0.05], [0.1, 0.05], [-0.1, 0.05]]}\n"                                      // 19
    "  bar: {kind: grasp, position: [0.3, 0.3, 1], radius: 0.02, width: 0.08, "                //
    "points_around: 4, moving: {translation: [0, 0, 0.01], rotation_deg: [0, 0, 1], period: "  //
    "2, phase_deg: 0}}\n"                                                                      // 20
    "limbs:\n"                                                                                 // 21
    "  left_foot:\n"                                                                           // 22
    "    - {start: 0, end: 2, contact: a}\n"                                                   // 23
    "  right_foot:\n"                                                                          // 24
    "    - {start: 0, end: 1, contact: b}\n"                                                   // 25
    "    - {start: 1, end: 1.5, swing: {height: 0.05, mid_offset: [0, 0, 0]}}\n"               // 26
    "    - {start: 1.5, end: 2, contact: {position: [0.2, -0.1, 0]}}\n"                        // 27
    "  left_hand:\n"                                                                           // 28
    "    - {start: 0, end: 2, contact: bar}\n"                                                 // 29
    "controller: {preset: ladder, hand_contact_kd: 50000, feedback_kp: [1, 2, 3, 4, 5, 6], "   //
    "feedback_kd: [6, 5, 4, 3, 2, 1]}\n";                                                      // 30

TEST(MotionFile, EveryKeyErrorNamesFileLineAndKey) {
  ASSERT_NO_THROW(load_motion_string(kEveryKey, "keys.yaml"));
  struct Row {
    int line;          // line changed
    const char* from;  // substring of that line
    const char* to;    // its replacement
    int error_line;    // expected line() (the offending value's)
    const char* key;   // expected key()
  };
  const Row rows[] = {
      {1, "name: keys", "name: [k]", 1, "name"},
      {2, "description: every key of the format", "description: {a: 1}", 2, "description"},
      {3, "false", "maybe", 3, "centroidal_only"},
      {3, "centroidal_only", "centroidal_onli", 3, "centroidal_onli"},
      {4, "defaults: {", "defaults: 3 # {", 4, "defaults"},
      {4, "mu: 0.6", "mu: 0", 4, "defaults.mu"},
      {4, "margin: 0.0", "margin: -0.01", 4, "defaults.margin"},
      {4, "size: [0.24, 0.14]", "size: [0.24]", 4, "defaults.size"},
      {4, "size: [0.24, 0.14]", "size: [0, 0.14]", 4, "defaults.size"},
      {4, "swing_height: 0.1", "swing_height: -0.1", 4, "defaults.swing_height"},
      {4, "grasp_radius: 0.02", "grasp_radius: 0", 4, "defaults.grasp_radius"},
      {4, "grasp_width: 0.08", "grasp_width: -0.08", 4, "defaults.grasp_width"},
      {4, "grasp_points: 4", "grasp_points: 5", 4, "defaults.grasp_points"},
      {4, "mu: 0.6", "muu: 0.6", 4, "defaults.muu"},
      {6, "support_centre", "middle", 6, "reference.rule"},
      {6, "rule:", "rules:", 6, "reference.rules"},
      {7, "0.0", "high", 7, "reference.vertical_offset"},
      {8, "0.0", ".inf", 8, "reference.inward_offset"},
      {9, "[0, 0]", "[0]", 9, "reference.ladder_centre"},
      {10, "[1, 0]", "[0, 0]", 10, "reference.ladder_forward"},
      {11, "0.0", "x", 11, "reference.ladder_behind"},
      {12, "0.0", "x", 12, "reference.ladder_forward_offset"},
      {13, "false", "2", 13, "reference.ladder_offset_on_hand_swing_only"},
      {15, "{t: 0, ", "{", 15, "reference.euler_keyframes[0].t"},
      {15, "[0, 0, 0]", "[0, 0]", 15, "reference.euler_keyframes[0].rpy_deg"},
      {15, "t: 0", "tt: 0", 15, "reference.euler_keyframes[0].tt"},
      {16, "t: 1", "t: 0", 16, "reference.euler_keyframes[1].t"},
      {16, "[0, 0, 0]", "[0, 0, x]", 16, "reference.euler_keyframes[1].rpy"},
      {18, "position: [0, 0.1, 0]", "position: [0, 0.1]", 18, "contacts.a.position"},
      {18, "rpy: [0, 0, 0]", "rpy: [0, 0, .nan]", 18, "contacts.a.rpy"},
      {18, "mu: 0.6", "mu: -0.6", 18, "contacts.a.mu"},
      {18, "margin: 0.01", "margin: -0.01", 18, "contacts.a.margin"},
      {18, "margin: 0.01", "margin: 0.2", 18, "contacts.a.margin"},  // wider than the sole
      {18, "size: [0.24, 0.14]", "size: [0.24, 0]", 18, "contacts.a.size"},
      {18, "centre: [0, 0]", "centre: [0]", 18, "contacts.a.centre"},
      {18, "centre: [0, 0]", "kind: glue", 18, "contacts.a.kind"},
      {18, "centre: [0, 0]", "center: [0, 0]", 18, "contacts.a.center"},
      {19, "rpy_deg: [0, 0, 0]", "rpy_deg: [0, 0, 0], rpy: [0, 0, 0]", 19, "contacts.b.rpy"},
      {19, "rpy_deg: [0, 0, 0]", "rpy_deg: [0, 0]", 19, "contacts.b.rpy_deg"},
      {19, ", [0.1, 0.05], [-0.1, 0.05]]", "]", 19, "contacts.b.vertices"},  // 2 points
      {19, "[0.1, 0.05], [-0.1, 0.05]", "[-0.1, 0.05], [0.1, 0.05]", 19,
       "contacts.b.vertices"},  // not convex
      {19, "[[-0.1, -0.05]", "[[-0.1]", 19, "contacts.b.vertices"},
      {19, "rpy_deg: [0, 0, 0]", "size: [0.1, 0.1]", 19, "contacts.b.size"},
      {20, "radius: 0.02", "radius: 0", 20, "contacts.bar.radius"},
      {20, "width: 0.08", "width: -0.08", 20, "contacts.bar.width"},
      {20, "points_around: 4", "points_around: 3.5", 20, "contacts.bar.points_around"},
      {20, "translation: [0, 0, 0.01]", "translation: [0, 0]", 20,
       "contacts.bar.moving.translation"},
      {20, "translation: [0, 0, 0.01]", "translation: [0, 0, 1e308]", 20,
       "contacts.bar.moving.translation"},  // |p| + |A| overflows
      {20, "rotation_deg: [0, 0, 1]", "rotation_deg: [0, 0, 200]", 20,
       "contacts.bar.moving.rotation_deg"},
      {20, "period: 2", "period: 0", 20, "contacts.bar.moving.period"},
      {20, "phase_deg: 0", "phase_deg: x", 20, "contacts.bar.moving.phase_deg"},
      {20, "phase_deg: 0", "phase: 0", 20, "contacts.bar.moving.phase"},
      {20, "moving: {translation: [0, 0, 0.01], rotation_deg: [0, 0, 1], period: 2, phase_deg: 0}",
       "moving: 1", 20, "contacts.bar.moving"},
      {22, "left_foot", "left_knee", 22, "limbs.left_knee"},
      {23, "start: 0, ", "", 23, "limbs.left_foot[0].start"},
      {23, "end: 2", "end: soon", 23, "limbs.left_foot[0].end"},
      {23, "contact: a", "contact: zz", 23, "limbs.left_foot[0].contact"},
      {23, "contact: a", "contact: a, swing: true", 23, "limbs.left_foot[0]"},
      {23, "contact: a", "contact: a, until: 3", 23, "limbs.left_foot[0].until"},
      {24, "right_foot", "left_foot", 24, "limbs.left_foot"},  // a second left_foot
      {25, "{start: 0, end: 1, contact: b}", "3", 25, "limbs.right_foot[0]"},
      {26, "{height: 0.05, mid_offset: [0, 0, 0]}", "yes", 26, "limbs.right_foot[1].swing"},
      {26, "height: 0.05", "height: -0.05", 26, "limbs.right_foot[1].swing.height"},
      {26, "mid_offset: [0, 0, 0]", "mid_offset: [0, 0]", 26,
       "limbs.right_foot[1].swing.mid_offset"},
      {26, "height: 0.05", "apex: 0.05", 26, "limbs.right_foot[1].swing.apex"},
      {26, "start: 1, end: 1.5", "start: 0.9, end: 1.5", 26, "limbs.right_foot[1]"},  // overlap
      {27, "position: [0.2, -0.1, 0]", "position: [0.2, -0.1]", 27,
       "limbs.right_foot[2].contact.position"},
      {27, "position: [0.2, -0.1, 0]}", "position: [0.2, -0.1, 0], mu: 0}", 27,
       "limbs.right_foot[2].contact.mu"},
      {29, "contact: bar", "contact: {kind: grasp, position: [0, 0, 1], width: -1}", 29,
       "limbs.left_hand[0].contact.width"},
      {30, "preset: ladder", "preset: climbing", 30, "controller.preset"},
      {30, "preset: ladder", "presets: ladder", 30, "controller.presets"},
      {30, "hand_contact_kd: 50000", "hand_contact_kd: 0", 30, "controller.hand_contact_kd"},
      {30, "hand_contact_kd: 50000", "hand_contact_kd: .nan", 30, "controller.hand_contact_kd"},
      {30, "[1, 2, 3, 4, 5, 6]", "[1, 2, 3]", 30, "controller.feedback_kp"},
      {30, "[6, 5, 4, 3, 2, 1]", "[6, 5, 4, 3, 2, -1]", 30, "controller.feedback_kd"},
      {30, "{preset: ladder, ", "ladder # {", 30, "controller"},
  };
  for (const Row& row : rows) {
    std::string yaml = kEveryKey;
    std::size_t pos = 0;
    for (int i = 1; i < row.line; ++i)
      pos = yaml.find('\n', pos) + 1;
    const std::size_t at = yaml.find(row.from, pos);
    ASSERT_TRUE(at != std::string::npos && at < yaml.find('\n', pos)) << row.from;
    yaml.replace(at, std::strlen(row.from), row.to);
    SCOPED_TRACE(std::string("line ") + std::to_string(row.line) + ": " + row.to);
    try {
      load_motion_string(yaml, "keys.yaml");
      ADD_FAILURE() << "accepted";
    } catch (const MotionFileError& e) {
      EXPECT_EQ(e.line(), row.error_line) << e.what();
      EXPECT_EQ(e.key(), row.key) << e.what();
      const std::string prefix =
          "keys.yaml:" + std::to_string(row.error_line) + ": " + std::string(row.key) + ": ";
      EXPECT_EQ(std::string(e.what()).rfind(prefix, 0), 0u) << e.what();
    }
  }
  // The file a motion comes from is the first word of the message.
  const std::string path = ::testing::TempDir() + "keys.yaml";
  {
    std::ofstream out(path);
    out << std::string(kEveryKey).replace(std::string(kEveryKey).find("mu: 0.6"), 7, "mu: 0");
  }
  try {
    load_motion_file(path);
    ADD_FAILURE() << "accepted";
  } catch (const MotionFileError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ":4: defaults.mu: ", 0), 0u) << e.what();
  }
}

// The `controller` key: what a motion asks of its controller (the paper's exceptions, Sec. V),
// read from the file, never from the motion's name. apply_controller_settings applies the preset
// first, then every explicit gain.
TEST(MotionFile, ControllerSettingsComeFromTheFileNotTheName) {
  using mcpc::motion::ControllerSettings;
  const Motion every = load_motion_string(kEveryKey, "keys.yaml");
  EXPECT_EQ(every.controller.preset, ControllerSettings::Preset::kLadder);
  EXPECT_EQ(every.controller.hand_contact_kd, 50000.0);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(every.controller.feedback_kp[static_cast<std::size_t>(i)], i + 1.0);
    EXPECT_EQ(every.controller.feedback_kd[static_cast<std::size_t>(i)], 6.0 - i);
  }
  auto params_of = [](const Motion& m) {
    mcpc::ControllerParams p;
    mcpc::sim::apply_controller_settings(m.controller, p);
    return p;
  };
  const mcpc::ControllerParams table = params_of(load_motion_string(kMinimal));  // no key
  const mcpc::ControllerParams defaults;
  EXPECT_EQ(table.feedback.kp, defaults.feedback.kp);
  EXPECT_EQ(table.feedback.kd, defaults.feedback.kd);
  const int hand = mcpc::to_index(mcpc::Limb::kLeftHand);
  const int foot = mcpc::to_index(mcpc::Limb::kLeftFoot);
  auto hand_kd = [&](const mcpc::ControllerParams& p, int limb) {
    return p.damping.limbs[static_cast<std::size_t>(limb)].contact.kd(0);
  };
  EXPECT_EQ(hand_kd(table, hand), hand_kd(defaults, hand));
  // A preset alone: the paper's ladder set; named anything.
  auto named_as = [](const std::string& name, const std::string& extra) {
    std::string yaml = std::string(kMinimal) + extra;
    return yaml.replace(0, std::strlen("name: minimal"), "name: " + name);
  };
  for (const char* name : {"ladder", "climb", "scaffold_wall"}) {
    const mcpc::ControllerParams p =
        params_of(load_motion_string(named_as(name, "controller: {preset: ladder}\n")));
    EXPECT_EQ(p.feedback.kp, mcpc::CentroidalFeedbackParams::ladder().kp) << name;
    EXPECT_EQ(p.feedback.kd, mcpc::CentroidalFeedbackParams::ladder().kd) << name;
    EXPECT_EQ(hand_kd(p, hand), 50000.0) << name;
    EXPECT_EQ(hand_kd(p, foot), hand_kd(defaults, foot)) << name;  // the feet keep Table II
  }
  // A motion named "ladder" that declares nothing gets Tables I-III.
  const mcpc::ControllerParams named = params_of(load_motion_string(named_as("ladder", "")));
  EXPECT_EQ(named.feedback.kp, defaults.feedback.kp);
  EXPECT_EQ(hand_kd(named, hand), hand_kd(defaults, hand));
  const mcpc::ControllerParams wall =
      params_of(load_motion_string(std::string(kMinimal) + "controller: {preset: wall}\n"));
  EXPECT_EQ(hand_kd(wall, hand), 1000.0);
  EXPECT_EQ(wall.feedback.kp, defaults.feedback.kp);
  // Explicit gains win over the preset's.
  const mcpc::ControllerParams p = params_of(every);
  EXPECT_EQ(hand_kd(p, hand), 50000.0);
  EXPECT_EQ(p.feedback.kp(5), 6.0);
  EXPECT_EQ(p.feedback.kd(0), 6.0);
  p.validate();
}

// Files are bounded before parsing: a 40 MB file with a 20 M-element list under an unknown key
// took 9.3 GB and 62 s before "unknown key", and /dev/zero let std::bad_alloc escape.
TEST(MotionFile, OversizedTextIsRefusedBeforeParsing) {
  std::string big = std::string(kMinimal) + "junk: [";
  while (big.size() <= kMaxMotionFileBytes)
    big += "0, ";
  big += "0]\n";
  try {
    load_motion_string(big, "big.yaml");
    FAIL() << "accepted";
  } catch (const MotionFileError& e) {
    EXPECT_EQ(e.line(), 0);
    EXPECT_EQ(e.key(), "(file)");
    EXPECT_NE(std::string(e.what()).find("bytes"), std::string::npos) << e.what();
  }
}

TEST(MotionFile, EndlessFileIsReadOnlyUpToTheBound) {
  try {
    load_motion_file("/dev/zero");
    FAIL() << "/dev/zero accepted";
  } catch (const MotionFileError& e) {
    EXPECT_EQ(e.key(), "(file)") << e.what();
  }
}

TEST(MotionFile, UnreadableFile) {
  EXPECT_THROW(load_motion_file("/nonexistent/motion.yaml"), MotionFileError);
}

class Scenario : public ::testing::TestWithParam<const char*> {};

TEST_P(Scenario, LoadsValidatesAndIsReasonable) {
  const Motion m = load_motion_file(motion_path(GetParam()));
  EXPECT_EQ(m.name, GetParam());
  EXPECT_TRUE(m.sequence.finalized());
  // Short enough for a closed-loop centroidal run well under a second of CPU.
  EXPECT_GT(m.sequence.end_time() - m.sequence.start_time(), 3.0);
  EXPECT_LT(m.sequence.end_time() - m.sequence.start_time(), 14.0);
  const ReferenceTimeline tl = m.make_timeline();
  // Every reference is finite and the CoM stays 0.75-1.1 m over the lowest foot in contact;
  // Fig. 4D crouches to 0.6 m, 0.1 m over its 500 mm hand supports (docs/mujoco.md), so 0.55 m
  // there.
  const double low = std::string(GetParam()) == "hands_support_swing" ? 0.55 : 0.75;
  for (double t = m.sequence.start_time(); t <= m.sequence.end_time(); t += 0.01) {
    const mcpc::CentroidalReference r = tl.sample(t);
    ASSERT_TRUE(r.com.allFinite());
    const ContactSet set = m.sequence.contacts_at(t);
    ASSERT_GT(set.count, 0) << t;
    double lowest = 1e9;  // lowest foot in contact
    for (int i = 0; i < set.count; ++i) {
      const ActiveContact& a = set.contacts[static_cast<size_t>(i)];
      if (mcpc::is_foot(a.limb)) lowest = std::min(lowest, a.pose.position.z());
    }
    if (lowest > 1e8) continue;  // no foot in contact: the height is held (tested elsewhere)
    EXPECT_GT(r.com.z() - lowest, low) << GetParam() << " t = " << t;
    EXPECT_LT(r.com.z() - lowest, 1.1) << GetParam() << " t = " << t;
    for (int l = 0; l < mcpc::kMaxLimbs; ++l) {
      ASSERT_TRUE(m.sequence.limb_target(l, t).sample.pose.position.allFinite());
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Paper, Scenario,
                         ::testing::Values("walk_flat", "walk_stairs", "walk_ramp", "scaffold_wall",
                                           "handrail_stairs", "ladder", "hands_support_swing",
                                           "moving_floors", "cartwheel"));

TEST(MotionFile, WalkingFileEqualsTheSequenceBuiltInCpp) {
  const Motion m = load_motion_file(motion_path("walk_flat"));
  // The same motion written out by hand: stride 0.3 m, first and last half steps, DS 1 s at
  // both ends, 0.7 s swings with 0.4 s double support between them.
  ContactSequence s;
  auto foot = [](double x, double y) {
    Pose p;
    p.position = Vector3d(x, y, 0.0);
    return make_rectangle_contact(p, 0.24, 0.14, 0.6, 0.01);
  };
  SwingParams sw;
  sw.height = 0.08;
  double t = 1.0;
  double since[2] = {0.0, 0.0};
  ContactSpec current[2] = {foot(0, 0.1), foot(0, -0.1)};
  for (int k = 0; k < 8; ++k) {
    const int limb = k % 2 == 0 ? 1 : 0;
    const double x = 0.15 * std::min(k + 1, 7);
    s.add_contact_phase(limb, since[limb], t, current[limb]);
    s.add_swing_phase(limb, t, t + 0.7, sw);
    current[limb] = foot(x, limb == 0 ? 0.1 : -0.1);
    since[limb] = t + 0.7;
    t += 1.1;
  }
  const double t_end = t - 0.4 + 1.0;
  for (int limb = 0; limb < 2; ++limb)
    s.add_contact_phase(limb, since[limb], t_end, current[limb]);
  s.finalize();

  for (int limb = 0; limb < mcpc::kMaxLimbs; ++limb) {
    const auto& a = m.sequence.phases(limb);
    const auto& b = s.phases(limb);
    ASSERT_EQ(a.size(), b.size()) << limb;
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].kind, b[i].kind);
      EXPECT_NEAR(a[i].start, b[i].start, 1e-12);
      EXPECT_NEAR(a[i].end, b[i].end, 1e-12);
      if (a[i].kind == PhaseKind::kContact) {
        EXPECT_TRUE(a[i].contact.pose.position.isApprox(b[i].contact.pose.position));
        EXPECT_TRUE(a[i].contact.pose.rotation.isApprox(b[i].contact.pose.rotation));
        EXPECT_EQ(a[i].contact.friction, b[i].contact.friction);
        EXPECT_EQ(a[i].contact.inner_margin, b[i].contact.inner_margin);
        ASSERT_EQ(a[i].contact.num_vertices, b[i].contact.num_vertices);
        for (int v = 0; v < a[i].contact.num_vertices; ++v) {
          EXPECT_TRUE(a[i].contact.vertex_frames[static_cast<size_t>(v)].position.isApprox(
              b[i].contact.vertex_frames[static_cast<size_t>(v)].position));
        }
      } else {
        EXPECT_EQ(a[i].swing.height, b[i].swing.height);
      }
    }
  }
  EXPECT_EQ(m.reference.horizontal, HorizontalRule::kSupportCentre);
  EXPECT_DOUBLE_EQ(m.reference.vertical_offset, 0.95);
}

TEST(MotionFile, ScenarioSpecifics) {
  const Motion ladder = load_motion_file(motion_path("ladder"));
  EXPECT_EQ(ladder.reference.horizontal, HorizontalRule::kLadder);
  const ContactSpec* toe = ladder.sequence.next_contact(mcpc::to_index(Limb::kRightFoot), 0.0);
  ASSERT_NE(toe, nullptr);
  // 75 mm of the sole on the rung.
  EXPECT_NEAR(toe->vertex_frames[1].position.x() - toe->vertex_frames[0].position.x(), 0.075,
              1e-15);
  // The contact frame is the sole frame; the toe strip is centred on the rung (x = 0.3 m).
  EXPECT_NEAR(toe->nominal_centre().x(), 0.3, 1e-12);
  EXPECT_NEAR(toe->pose.position.x(), 0.3 - 0.0825, 1e-12);
  EXPECT_EQ(ladder.sequence.contacts_at(0.0).contacts[2].spec->kind, ContactKind::kGrasp);

  const Motion moving = load_motion_file(motion_path("moving_floors"));
  const ContactSet set = moving.sequence.contacts_at(0.5);  // quarter period of the left floor
  EXPECT_NEAR(set.contacts[0].pose.position.x() - set.contacts[0].spec->pose.position.x(), 0.02,
              1e-12);

  const Motion cart = load_motion_file(motion_path("cartwheel"));
  EXPECT_TRUE(cart.centroidal_only);
  EXPECT_NEAR(cart.make_timeline().sample(10.0).euler.x(), -2.0 * M_PI, 1e-12);
}

// The geometry the README's table "The paper's motions" quotes for each motion file (its "Paper"
// column; walk_flat's 8 steps and 300 mm stride are WalkingFileEqualsTheSequenceBuiltInCpp). The
// files write these values, so what is left is parsing and the degree-to-radian conversion:
// 1e-12. Where a file rounds a position on an incline to 0.1 mm (walk_ramp, scaffold_wall), the
// position is checked on the plane within half that rounding, 0.05 mm.
std::vector<ContactSpec> contacts_of(const Motion& m, int first, int last) {
  std::vector<ContactSpec> out;
  for (int l = first; l <= last; ++l) {
    for (const LimbPhase& ph : m.sequence.phases(l)) {
      if (ph.kind == PhaseKind::kContact) out.push_back(ph.contact);
    }
  }
  return out;
}

// The distinct heights of the contacts, ascending (heights within 1e-9 m are one).
std::vector<double> levels(const std::vector<ContactSpec>& contacts) {
  std::vector<double> z;
  for (const ContactSpec& c : contacts)
    z.push_back(c.pose.position.z());
  std::sort(z.begin(), z.end());
  z.erase(std::unique(z.begin(), z.end(), [](double a, double b) { return b - a < 1e-9; }),
          z.end());
  return z;
}

// The levels are `first`, first + rise, ..., `count` rises in all.
void expect_even_levels(const std::vector<double>& z, double first, int count, double rise,
                        const char* what) {
  ASSERT_EQ(z.size(), static_cast<std::size_t>(count + 1)) << what;
  for (int k = 0; k <= count; ++k)
    EXPECT_NEAR(z[static_cast<std::size_t>(k)], first + k * rise, 1e-12) << what << " level " << k;
}

// Every foot contact on a slope pitched up by `deg` about y: the sole's normal `deg` from the
// vertical, tilted back (-x), and its origin on the plane z = x tan(deg) through the first one.
void expect_on_incline(const std::vector<ContactSpec>& feet, double deg, const char* what) {
  ASSERT_FALSE(feet.empty()) << what;
  const double a = deg * M_PI / 180.0;
  const Vector3d n(-std::sin(a), 0.0, std::cos(a));
  for (const ContactSpec& c : feet) {
    EXPECT_NEAR((c.pose.rotation.col(2) - n).norm(), 0.0, 1e-12) << what;
    EXPECT_NEAR(c.pose.position.z(), c.pose.position.x() * std::tan(a), 5e-5) << what;
  }
}

TEST(MotionFile, ReadmeGeometryWalkStairsThreeStepsOf120mm) {
  const Motion m = load_motion_file(motion_path("walk_stairs"));
  expect_even_levels(levels(contacts_of(m, 0, 1)), 0.0, 3, 0.12, "walk_stairs");
}

TEST(MotionFile, ReadmeGeometryWalkRampTenDegrees) {
  const Motion m = load_motion_file(motion_path("walk_ramp"));
  expect_on_incline(contacts_of(m, 0, 1), 10.0, "walk_ramp");
}

TEST(MotionFile, ReadmeGeometryScaffoldWallBoardsOf25DegreesAndAHandOnAWall) {
  const Motion m = load_motion_file(motion_path("scaffold_wall"));
  expect_on_incline(contacts_of(m, 0, 1), 25.0, "scaffold_wall");
  // The hands on vertical walls: a horizontal contact normal, and surfaces (not grasps).
  const std::vector<ContactSpec> hands = contacts_of(m, 2, 3);
  ASSERT_FALSE(hands.empty());
  for (const ContactSpec& c : hands) {
    EXPECT_EQ(c.kind, ContactKind::kSurface);
    EXPECT_NEAR(c.pose.rotation.col(2).z(), 0.0, 1e-12);
  }
}

TEST(MotionFile, ReadmeGeometryHandrailStairsFourStepsOf150mmWithGraspedRails) {
  const Motion m = load_motion_file(motion_path("handrail_stairs"));
  expect_even_levels(levels(contacts_of(m, 0, 1)), 0.0, 4, 0.15, "handrail_stairs");
  const std::vector<ContactSpec> hands = contacts_of(m, 2, 3);
  ASSERT_FALSE(hands.empty());
  for (const ContactSpec& c : hands)
    EXPECT_EQ(c.kind, ContactKind::kGrasp);
}

TEST(MotionFile, ReadmeGeometryLadderRungsEvery200mm) {
  const Motion m = load_motion_file(motion_path("ladder"));
  // The feet start on the floor and take the rungs at 0.2 and 0.4 m; the hands hold the rungs at
  // 1.2, 1.4 and 1.6 m; every rung is on the ladder's plane (toe strips centred on x = 0.3 m,
  // ScenarioSpecifics, and the hands' grasp axes there).
  expect_even_levels(levels(contacts_of(m, 0, 1)), 0.0, 2, 0.2, "ladder feet");
  const std::vector<ContactSpec> hands = contacts_of(m, 2, 3);
  expect_even_levels(levels(hands), 1.2, 2, 0.2, "ladder hands");
  for (const ContactSpec& c : hands) {
    EXPECT_EQ(c.kind, ContactKind::kGrasp);
    EXPECT_NEAR(c.pose.position.x(), 0.3, 1e-12);
  }
}

TEST(MotionFile, ReadmeGeometryMovingFloorsPlus20mmAnd2Degrees) {
  const Motion m = load_motion_file(motion_path("moving_floors"));
  const std::vector<ContactSpec> all = contacts_of(m, 0, 3);
  ASSERT_EQ(all.size(), 4u);  // two floors and two walls
  for (const ContactSpec& c : all) {
    // Each surface moves by 20 mm and 2 deg along some axes and by nothing along the others.
    for (int i = 0; i < 3; ++i) {
      const double t = std::abs(c.motion.translation_amplitude(i));
      const double r = std::abs(c.motion.rotation_amplitude(i));
      EXPECT_TRUE(t < 1e-12 || std::abs(t - 0.02) < 1e-12) << t;
      EXPECT_TRUE(r < 1e-12 || std::abs(r - 2.0 * M_PI / 180.0) < 1e-12) << r;
    }
    EXPECT_NEAR(c.motion.translation_amplitude.cwiseAbs().maxCoeff(), 0.02, 1e-12);
    EXPECT_NEAR(c.motion.rotation_amplitude.cwiseAbs().maxCoeff(), 2.0 * M_PI / 180.0, 1e-12);
  }
}

// Fig. 3B: with the walking file's timing the planned ZMP (from the planner's CoM and its
// acceleration, flat ground: zmp = c - c_z c''_xy / (c''_z + g)) stays inside the support region:
// the supporting sole (0.24 x 0.14 m) in single support, the convex hull of both in double support
// (for two equal, axis-aligned rectangles: the rectangle swept along the segment between them).
TEST(MotionFile, WalkFlatPlannedZmpStaysInTheSupportRegion) {
  const Motion m = load_motion_file(motion_path("walk_flat"));
  const ReferenceTimeline tl = m.make_timeline();
  mcpc::CentroidalPlanner planner;
  mcpc::CentroidalPlanState init;
  init.com = tl.sample(0.0).com;
  planner.reset(init, 0.0);
  double worst = 1e9;
  while (planner.time() < m.sequence.end_time()) {
    fill_references(planner, tl);
    const mcpc::PlannerOutput out = planner.update();
    const mcpc::CentroidalPlanState& p = out.planned;
    const double k = p.com.z() / (p.com_acc.z() + mcpc::kGravity);
    const double zx = p.com.x() - k * p.com_acc.x(), zy = p.com.y() - k * p.com_acc.y();
    const ContactSet set = m.sequence.contacts_at(out.time);
    ASSERT_GE(set.count, 1);
    const Vector3d a = set.contacts[0].pose.position;
    const Vector3d b = set.contacts[static_cast<size_t>(set.count - 1)].pose.position;
    double best = -1e9;  // signed distance inside the region [m] (sampled sweep, 1 mm steps)
    for (int i = 0; i <= 200; ++i) {
      const Vector3d c = a + (b - a) * (i / 200.0);
      mcpc::test::keep_max(best,
                           std::min(0.12 - std::abs(zx - c.x()), 0.07 - std::abs(zy - c.y())));
    }
    worst = std::min(worst, best);
  }
  EXPECT_GT(worst, 0.0);
}

// Robustness: damaged scenario files (truncated, a line dropped, a character changed) either load
// or fail with MotionFileError; never with another exception type.
TEST(MotionFile, DamagedFilesFailCleanly) {
  std::mt19937 rng(5);
  int rejected = 0, loaded = 0;
  for (const char* name : {"walk_flat", "handrail_stairs", "ladder", "moving_floors"}) {
    std::ifstream in(motion_path(name));
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string text = ss.str();
    for (int k = 0; k < 60; ++k) {
      std::string bad = text;
      const size_t pos = std::uniform_int_distribution<size_t>(0, text.size() - 1)(rng);
      switch (k % 3) {
        case 0:
          bad = text.substr(0, pos);
          break;
        case 1: {
          const size_t a = text.rfind('\n', pos), b = text.find('\n', pos);
          bad = text.substr(0, a == std::string::npos ? 0 : a) +
                (b == std::string::npos ? "" : text.substr(b));
          break;
        }
        default:
          bad[pos] = "x9-:[{ ,"[k % 8];
      }
      try {
        load_motion_string(bad, name);
        ++loaded;
      } catch (const MotionFileError&) {
        ++rejected;
      } catch (const std::exception& e) {
        ADD_FAILURE() << name << " case " << k << ": " << e.what();
      }
    }
  }
  EXPECT_GT(rejected, 60);  // most damage is detected
  EXPECT_EQ(rejected + loaded, 240);
}

}  // namespace
