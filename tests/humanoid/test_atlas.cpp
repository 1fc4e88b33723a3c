// Atlas v3 (Debian's dart-doc URDF, examples/robots/atlas_v3.yaml) in the full-body closed loop:
// its MuJoCo model generated from the URDF and the description, the controller taking its frames,
// posture, inertia and gains from the description and seeing only encoders, F/T and IMU.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "common/stand_motion.hpp"
#include "mcpc/motion/motion_file.hpp"
#include "mcpc/mujoco/humanoid_simulation.hpp"
#include "mcpc/robot/kinematics.hpp"

namespace mcpc {
namespace {

const std::string kAtlas = std::string(MCPC_SOURCE_DIR) + "/examples/robots/atlas_v3.yaml";

#define REQUIRE_ATLAS()                                                               \
  do {                                                                                \
    if (!std::ifstream("/usr/share/doc/dart/data/sdf/atlas/atlas_v3_no_head.urdf")) { \
      GTEST_SKIP() << "Atlas v3 needs Debian's dart-doc (scripts/deps.sh)";           \
    }                                                                                 \
  } while (false)

sim::HumanoidSimOptions atlas(const motion::Motion& m) {
  sim::HumanoidSimOptions opt;
  opt.robot = kAtlas;
  opt.controller = sim::humanoid_controller_params(m);
  return opt;
}

// The humanoid's standing motion (tests/common/stand_motion.hpp), fitted to Atlas by its
// description (feet 0.178 m apart, its soles, CoM 1.06 m).

TEST(Atlas, StandsWithItsFeetCarryingItsWeight) {
  REQUIRE_ATLAS();
  const motion::Motion m = motion::load_motion_string(test::kStandMotion, "stand");
  sim::HumanoidSimOptions opt = atlas(m);
  opt.duration = 2.0;
  const sim::HumanoidRunResult r = sim::run_humanoid(m, opt);
  EXPECT_FALSE(r.fell) << r.fall_reason;
  EXPECT_LT(r.max_tilt_deg, 1.0);
  EXPECT_LT(r.final_com_error, 0.005);
  EXPECT_EQ(r.not_ok, 0);
  // The measured foot wrenches, the feet's weight (2 x 2.05 kg, payload: subtree) removed, sum to
  // the weight within 1 % (at rest after 2 s; without the compensation they would miss 2.8 %).
  ASSERT_FALSE(r.log.empty());
  const sim::HumanoidSample& s = r.log.back();
  const double fz = s.limb_measured[0](2) + s.limb_measured[1](2);
  const double mg = 146.554 * kGravity;
  EXPECT_NEAR(fz, mg, 0.01 * mg);
}

// walk_flat fitted to Atlas: the criteria (no fall, tilt <= 5 deg, final CoM within 5 cm),
// no cycle holding; measured 0.91 deg and 1.3 mm.
TEST(Atlas, WalksOnFlatGround) {
  REQUIRE_ATLAS();
  const motion::Motion m =
      motion::load_motion_file(std::string(MCPC_SOURCE_DIR) + "/examples/motions/walk_flat.yaml");
  const sim::HumanoidRunResult r = sim::run_humanoid(m, atlas(m));
  EXPECT_FALSE(r.fell) << r.fall_reason << " at " << r.fall_time << " s";
  EXPECT_LE(r.max_tilt_deg, 5.0);
  EXPECT_LE(r.final_com_error, 0.05);
  EXPECT_EQ(r.holding, 0);
  if (std::getenv("MCPC_SANITIZED") == nullptr) {
    EXPECT_LT(r.update_p99, 100.0);
  }
  std::printf("[ atlas    ] %s\n", sim::humanoid_summary_json(r).c_str());
}

// Atlas's grasp frames moved 8 cm further out along the hand block (to y = +-0.10 m): on the
// ladder's first rungs the 6-DoF arms then reach them in a configuration where the start's IK
// stalls 2e-5 rad short of its 1e-7 tolerance. That start is accepted (within 0.1 mm and 0.1 mrad
// of every target), where it used to be refused as "no initial posture".
TEST(Atlas, StartsWhereAnIllConditionedArmStallsShortOfTheSolverTolerance) {
  REQUIRE_ATLAS();
  std::ifstream in(kAtlas);
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  for (const char* side : {"0.045", "-0.045"}) {
    const std::string from = std::string("position: [0, ") + side + ", -0.065]";
    const std::string to =
        std::string("position: [0, ") + (side[0] == '-' ? "-0.10" : "0.10") + ", -0.065]";
    const std::size_t at = yaml.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    yaml.replace(at, from.size(), to);
  }
  // Its URDF path is absolute: the copy may live anywhere.
  const std::string path = ::testing::TempDir() + "atlas_v3_long_grasp.yaml";
  std::ofstream(path) << yaml;
  const motion::Motion m =
      motion::load_motion_file(std::string(MCPC_SOURCE_DIR) + "/examples/motions/ladder.yaml");
  sim::HumanoidSimOptions opt = atlas(m);
  opt.robot = path;
  std::unique_ptr<sim::HumanoidLoop> loop;
  ASSERT_NO_THROW(loop = std::make_unique<sim::HumanoidLoop>(m, opt));
  // Found with the rungs as written: a start held to the solver's 1e-7 fails them, and the
  // rungs held the other way round (MotionFit::reverse_grasps) must not hide that.
  EXPECT_FALSE(loop->grasps_reversed(2));
  EXPECT_FALSE(loop->grasps_reversed(3));
  // The start holds both grasp frames on their rungs, within the start's 0.1 mm.
  robot::Kinematics kin(loop->model());
  kin.update(loop->start_configuration());
  for (int l = 2; l < 4; ++l) {
    const WholeBodyLimbTarget& target = loop->input().limbs[static_cast<std::size_t>(l)];
    ASSERT_TRUE(target.active && target.grasp) << l;
    const robot::Pose p = kin.frame_pose(
        loop->model().frame_index(loop->params().limbs[static_cast<std::size_t>(l)].grasp));
    EXPECT_LT((p.position - target.position).norm(), 1e-4) << l;
  }
  std::remove(path.c_str());
}

// A bar has no direction (MotionFit::reverse_grasps): Atlas's hands reach handrail_stairs' rails
// only held the other way round from the motion file's frames (their forearm roll on its limit
// otherwise), so mcpc-sim holds every grasp of both hands turned half a turn about z. The same
// description with its grasp frames turned that half turn instead starts with the rails as
// written, in the same configuration: the same targets, the same IK, to its rounding.
TEST(Atlas, HoldsABarTheOtherWayRoundWhenItReachesItOnlySo) {
  REQUIRE_ATLAS();
  const motion::Motion m = motion::load_motion_file(std::string(MCPC_SOURCE_DIR) +
                                                    "/examples/motions/handrail_stairs.yaml");
  sim::HumanoidSimOptions opt = atlas(m);
  std::unique_ptr<sim::HumanoidLoop> shipped;
  ASSERT_NO_THROW(shipped = std::make_unique<sim::HumanoidLoop>(m, opt));
  EXPECT_TRUE(shipped->grasps_reversed(2));
  EXPECT_TRUE(shipped->grasps_reversed(3));
  EXPECT_FALSE(shipped->grasps_reversed(0));
  // Every grasp of a reversed hand is turned, its position and its surface contacts kept.
  for (int l = 2; l < 4; ++l) {
    const auto& raw = m.sequence.phases(l);
    const auto& run = shipped->motion().sequence.phases(l);
    ASSERT_EQ(raw.size(), run.size());
    for (std::size_t k = 0; k < raw.size(); ++k) {
      if (raw[k].kind != motion::PhaseKind::kContact) continue;
      const Matrix3d turn = raw[k].contact.pose.rotation.transpose() * run[k].contact.pose.rotation;
      EXPECT_LT((turn - Vector3d(-1.0, -1.0, 1.0).asDiagonal().toDenseMatrix()).norm(), 1e-12)
          << l << " " << k;
    }
  }

  std::ifstream in(kAtlas);
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  for (const char* side : {"l", "r"}) {
    const bool left = side[0] == 'l';
    const std::string from =
        std::string("rpy_deg: [0, 0, ") + (left ? "90" : "-90") + "], name: " + side + "_grasp";
    const std::string to =
        std::string("rpy_deg: [0, 0, ") + (left ? "-90" : "90") + "], name: " + side + "_grasp";
    const std::size_t at = yaml.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    yaml.replace(at, from.size(), to);
  }
  const std::string path = ::testing::TempDir() + "atlas_v3_turned_grasp.yaml";
  std::ofstream(path) << yaml;
  opt.robot = path;
  std::unique_ptr<sim::HumanoidLoop> turned;
  ASSERT_NO_THROW(turned = std::make_unique<sim::HumanoidLoop>(m, opt));
  EXPECT_FALSE(turned->grasps_reversed(2));
  EXPECT_FALSE(turned->grasps_reversed(3));
  const robot::Configuration& a = shipped->start_configuration();
  const robot::Configuration& b = turned->start_configuration();
  EXPECT_LT((a.joints - b.joints).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((a.base_position - b.base_position).norm(), 1e-7);
  std::remove(path.c_str());
}

}  // namespace
}  // namespace mcpc
