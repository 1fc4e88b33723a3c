#include <gtest/gtest.h>

#include "humanoid.hpp"

namespace mcpc::robot {
namespace {
TEST(RobotModel, LoadsHumanoid) {
  const RobotModel& m = test::humanoid();
  EXPECT_EQ(m.num_joints(), 29);
  EXPECT_NEAR(m.total_mass(), 105.0, 1e-9);
}
}  // namespace
}  // namespace mcpc::robot
