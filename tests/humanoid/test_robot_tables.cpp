// The per-robot tables of the README ("Your own robot") and docs/robots.md ("Atlas v3 results",
// "A third robot from the docs alone"), run by run: what `mcpc-sim --robot ROBOT.yaml MOTION.yaml`
// reports for each of the paper's full-body motions on Atlas v3 and DRC-HUBO (Debian's dart-doc
// URDFs), the controller seeing only encoders, F/T and IMU. Each row is asserted as written:
// a performed run by its max tilt and final |c - c^ref|, a fall by its time and reason, a motion
// the robot cannot start by the start's refusal. When a change moves a row, the tables and this
// file change together.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <ostream>
#include <stdexcept>
#include <string>

#include "mcpc/motion/motion_file.hpp"
#include "mcpc/mujoco/humanoid_simulation.hpp"

namespace mcpc {
namespace {

enum class Row { kPerformed, kFalls, kNoStart };

struct TableRow {
  const char* robot;   // examples/robots/<robot>.yaml
  const char* urdf;    // what the description needs installed
  const char* motion;  // examples/motions/<motion>.yaml
  Row row;
  double tilt_deg;          // performed: max base tilt [deg]
  double final_com_mm;      // performed: final |c - c^ref| [mm]
  double fall_time;         // falls: [s]
  const char* reason;       // falls: a part of fall_reason; no start: a part of the message
  double tilt_tol = 0.25;   // performed: [deg]
  double com_tol_mm = 3.0;  // performed: [mm]
};

constexpr const char* kAtlasUrdf = "/usr/share/doc/dart/data/sdf/atlas/atlas_v3_no_head.urdf";
constexpr const char* kHuboUrdf = "/usr/share/doc/dart/data/urdf/drchubo/drchubo.urdf";

// Measured with mcpc-sim on main (Release, gcc 12), 2026-12-25; docs/robots.md says why each
// failing row fails.
constexpr TableRow kRows[] = {
    {"atlas_v3", kAtlasUrdf, "walk_flat", Row::kPerformed, 0.91, 1.3, 0, ""},
    {"atlas_v3", kAtlasUrdf, "walk_ramp", Row::kPerformed, 0.92, 4.1, 0, ""},
    // Its toe strikes the stair noses (docs/robots.md): six equivalent runs (headings 0, 45, 90,
    // 137, 200, 290 and 315 deg) tilted 6.24-6.53 deg and ended 4.4-25.0 mm from c^ref: twice that
    // spread, 0.6 deg and 45 mm (the final error then only within the 5 cm of "performed").
    {"atlas_v3", kAtlasUrdf, "walk_stairs", Row::kPerformed, 6.49, 4.4, 0, "", 0.6, 45.0},
    {"atlas_v3", kAtlasUrdf, "moving_floors", Row::kPerformed, 2.19, 17.9, 0, ""},
    {"atlas_v3", kAtlasUrdf, "scaffold_wall", Row::kFalls, 0, 0, 3.74, "base tilted"},
    {"atlas_v3", kAtlasUrdf, "ladder", Row::kFalls, 0, 0, 3.63, "a grasp slipped"},
    // Its hands hold the rails the other way round (MotionFit::reverse_grasps); headings 45, 137
    // and 290 deg, moved by (3, -2) m, fell at 1.988-1.990 s.
    {"atlas_v3", kAtlasUrdf, "handrail_stairs", Row::kFalls, 0, 0, 1.99, "a grasp slipped"},
    {"atlas_v3", kAtlasUrdf, "hands_support_swing", Row::kNoStart, 0, 0, 0, "no initial posture"},
    {"drc_hubo", kHuboUrdf, "walk_flat", Row::kPerformed, 0.83, 1.9, 0, ""},
    {"drc_hubo", kHuboUrdf, "walk_ramp", Row::kPerformed, 0.88, 5.7, 0, ""},
    {"drc_hubo", kHuboUrdf, "walk_stairs", Row::kPerformed, 2.70, 12.1, 0, ""},
    {"drc_hubo", kHuboUrdf, "moving_floors", Row::kPerformed, 4.87, 20.5, 0, ""},
    {"drc_hubo", kHuboUrdf, "scaffold_wall", Row::kFalls, 0, 0, 5.77, "touched the environment"},
    // Performed by mcpc-sim's criterion, far above 5 deg (its knees on 100 N m): the original and
    // two turned and moved copies tilted 13.6-14.1 deg and ended 35.8-46.1 mm off; twice that
    // spread, 1.0 deg and 20 mm.
    {"drc_hubo", kHuboUrdf, "handrail_stairs", Row::kPerformed, 14.1, 37.9, 0, "", 1.0, 20.0},
    {"drc_hubo", kHuboUrdf, "ladder", Row::kFalls, 0, 0, 3.84, "touched the environment"},
    {"drc_hubo", kHuboUrdf, "hands_support_swing", Row::kNoStart, 0, 0, 0, "no initial posture"},
};

void PrintTo(const TableRow& t, std::ostream* os) { *os << t.robot << " " << t.motion; }

class RobotTable : public ::testing::TestWithParam<TableRow> {};

TEST_P(RobotTable, RowAsDocumented) {
  const TableRow& t = GetParam();
  if (!std::ifstream(t.urdf))
    GTEST_SKIP() << t.robot << " needs Debian's dart-doc (scripts/deps.sh)";
  const std::string root = MCPC_SOURCE_DIR;
  const motion::Motion m =
      motion::load_motion_file(root + "/examples/motions/" + t.motion + ".yaml");
  sim::HumanoidSimOptions opt;
  opt.robot = root + "/examples/robots/" + t.robot + ".yaml";
  opt.controller = sim::humanoid_controller_params(m);
  if (t.row == Row::kNoStart) {
    try {
      sim::run_humanoid(m, opt);
      ADD_FAILURE() << t.robot << " " << t.motion << " started";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(t.reason), std::string::npos) << e.what();
    }
    return;
  }
  const sim::HumanoidRunResult r = sim::run_humanoid(m, opt);
  if (t.row == Row::kPerformed) {
    EXPECT_EQ(sim::humanoid_outcome(r), sim::HumanoidOutcome::kPerformed)
        << r.fall_reason << " at " << r.fall_time << " s";
    // The tables print 0.01 deg and 0.1 mm. A run differs from another build's (another CPU's
    // SIMD path, another compiler) by its rounding. The motions turned by 137 deg and moved by
    // (3, -2) m (scripts/transform_motion.py), which change only the rounding, moved these rows
    // by at most 0.15 deg (HUBO's moving_floors) and 0.5 mm: 0.25 deg and 3 mm, as for the mcpc
    // humanoid's table, but for the one row that says otherwise.
    EXPECT_NEAR(r.max_tilt_deg, t.tilt_deg, t.tilt_tol);
    EXPECT_NEAR(1e3 * r.final_com_error, t.final_com_mm, t.com_tol_mm);  // NaN fails both
  } else {
    EXPECT_TRUE(r.fell);
    // The fall is detected within a cycle of its cause; the turned and moved copies moved the
    // falls by at most 0.044 s (Atlas's scaffold_wall): 0.1 s.
    EXPECT_NEAR(r.fall_time, t.fall_time, 0.1);
    EXPECT_NE(r.fall_reason.find(t.reason), std::string::npos) << r.fall_reason;
  }
}

std::string row_name(const ::testing::TestParamInfo<TableRow>& info) {
  return std::string(info.param.robot) + "_" + info.param.motion;
}

INSTANTIATE_TEST_SUITE_P(Robots, RobotTable, ::testing::ValuesIn(kRows), row_name);

}  // namespace
}  // namespace mcpc
