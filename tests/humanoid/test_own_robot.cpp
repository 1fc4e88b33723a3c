// A robot a user brings as they describe it (docs/robots.md): here one with feet only, the mcpc
// humanoid's description without its hands. Hands are optional: such a robot walks, and a motion
// that needs a hand is refused before anything runs, naming the key the robot lacks.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "mcpc/motion/motion_file.hpp"
#include "mcpc/mujoco/humanoid_simulation.hpp"

namespace mcpc {
namespace {

std::string feet_only_robot() {
  const std::string robots = std::string(MCPC_SOURCE_DIR) + "/examples/robots";
  std::ifstream in(robots + "/mcpc_humanoid.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  auto cut = [&](const std::string& from, const std::string& to) {
    const std::size_t a = yaml.find(from), b = yaml.find(to, a);
    EXPECT_NE(a, std::string::npos) << from;
    EXPECT_NE(b, std::string::npos) << to;
    yaml.erase(a, b - a);
  };
  cut("  left_hand:\n", "\nimu:");  // both hands
  cut("    left_hand: [l_palm_geom", "  contact_class:");
  // The URDF and the model beside the shipped files (the copy lives elsewhere).
  for (std::size_t at; (at = yaml.find("../models/")) != std::string::npos;)
    yaml.replace(at, 3, std::string(MCPC_SOURCE_DIR) + "/examples/");
  const std::string path = ::testing::TempDir() + "feet_only.yaml";
  std::ofstream(path) << yaml;
  return path;
}

motion::Motion shipped(const std::string& name) {
  return motion::load_motion_file(std::string(MCPC_SOURCE_DIR) + "/examples/motions/" + name +
                                  ".yaml");
}

TEST(OwnRobot, AFeetOnlyRobotWalksAndRefusesAMotionWithHands) {
  const std::string robot = feet_only_robot();
  const motion::Motion walk = shipped("walk_flat");
  sim::HumanoidSimOptions opt;
  opt.robot = robot;
  opt.controller = sim::humanoid_controller_params(walk);
  const sim::HumanoidRunResult r = sim::run_humanoid(walk, opt);
  EXPECT_EQ(sim::humanoid_outcome(r), sim::HumanoidOutcome::kPerformed)
      << r.fall_reason << " at " << r.fall_time;
  // The same robot as the shipped one for its feet: the walk as the README's (0.88 deg, 0.8 mm)
  // to the rounding bound of the invariance tests.
  EXPECT_NEAR(r.max_tilt_deg, 0.88, 0.25);
  EXPECT_LT(r.final_com_error, 0.004);

  const motion::Motion rails = shipped("handrail_stairs");
  opt.controller = sim::humanoid_controller_params(rails);
  try {
    sim::HumanoidLoop loop(rails, opt);
    ADD_FAILURE() << "a hand motion on a robot without hands started";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("does not describe (limbs.left_hand)"), std::string::npos)
        << e.what();
  }
}

// DRC-HUBO (Debian's dart-doc), described from the docs alone (examples/robots/drc_hubo.yaml):
// walk_flat performed with the bounds (measured 0.83 deg, 1.9 mm), its meshes found
// through package://drchubo/; and with the realistic sensor noise (seed 1: 1.32 deg, 6.6 mm),
// which it fell under (at 6.0 s, its roll growing every step) while its feet's rotational damper
// was the gain rule's 41.9 N m s/rad instead of the description's damping.foot_contact_kd.
TEST(OwnRobot, DrcHuboWalksOnFlatGround) {
  if (!std::ifstream("/usr/share/doc/dart/data/urdf/drchubo/drchubo.urdf")) {
    GTEST_SKIP() << "DRC-HUBO needs Debian's dart-doc (scripts/deps.sh)";
  }
  const motion::Motion walk = shipped("walk_flat");
  for (const bool noise : {false, true}) {
    sim::HumanoidSimOptions opt;
    opt.robot = std::string(MCPC_SOURCE_DIR) + "/examples/robots/drc_hubo.yaml";
    opt.controller = sim::humanoid_controller_params(walk);
    opt.sensor_noise = noise;
    opt.seed = 1;
    const sim::HumanoidRunResult r = sim::run_humanoid(walk, opt);
    EXPECT_EQ(sim::humanoid_outcome(r), sim::HumanoidOutcome::kPerformed)
        << noise << ": " << r.fall_reason << " at " << r.fall_time;
    EXPECT_LE(r.max_tilt_deg, 5.0) << noise;
    EXPECT_LE(r.final_com_error, 0.05) << noise;
    EXPECT_EQ(r.holding, 0) << noise;
  }
}

}  // namespace
}  // namespace mcpc
