// The centroidal plant driven through the hardware interface.
#include <gtest/gtest.h>

#include "common/alloc_counter.hpp"
#include "mcpc/hal/validator.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/sim/centroidal_plant_robot.hpp"

using mcpc::CentroidalPlantParams;
using mcpc::CentroidalPlantRobot;
using mcpc::CentroidalState;
using mcpc::HalStatus;
using mcpc::LimbWrenchCommand;
using mcpc::Matrix3d;
using mcpc::Vector3d;
using mcpc::Vector6d;
namespace so3 = mcpc::so3;

namespace {
std::array<LimbWrenchCommand, mcpc::kMaxLimbs> standing(double total_force) {
  std::array<LimbWrenchCommand, mcpc::kMaxLimbs> c{};
  for (int i = 0; i < 2; ++i) {
    auto& l = c[static_cast<std::size_t>(i)];
    l.active = true;
    l.point = Vector3d(0.0, i == 0 ? 0.1 : -0.1, 0.0);
    l.wrench.setZero();
    l.wrench[2] = total_force / 2;
  }
  return c;
}
}  // namespace

TEST(CentroidalPlantRobot, ReadsImuAndForceTorqueThroughTheInterface) {
  std::array<mcpc::SensorPlacement, mcpc::kMaxLimbs> placements{};
  placements[0].position = Vector3d(0.0, 0.0, 0.1);  // sensor 10 cm above the sole
  placements[0].rotation = so3::exp(Vector3d(0.0, 0.0, M_PI / 2));
  CentroidalPlantParams p;
  CentroidalPlantRobot robot(p, placements);
  CentroidalState s0;
  s0.com = Vector3d(0.0, 0.0, 0.9);
  s0.rotation = so3::from_euler_zyx(Vector3d(0.0, 0.1, 0.3));
  s0.angular_velocity = Vector3d(0.0, 0.0, 0.0);
  robot.plant().reset(s0);
  // Gravity-compensating support: the body stays at rest, so the accelerometer reads +g along
  // the world z expressed in the IMU (base) frame.
  const double mg = p.mass * mcpc::kGravity;
  auto cmds = standing(mg);
  cmds[0].wrench[3] = 2.0;  // a roll moment at the left sole (world x)
  cmds[1].wrench[3] = -2.0;
  ASSERT_EQ(robot.write_limb_wrenches(cmds), HalStatus::kOk);
  ASSERT_EQ(robot.step(0.002), mcpc::PlantStatus::kOk);

  mcpc::RobotInterface& hal = robot;
  mcpc::SensorReadings r(hal.layout());
  ASSERT_EQ(hal.read(r), HalStatus::kOk);
  EXPECT_DOUBLE_EQ(r.stamp, 0.002);
  EXPECT_EQ(r.num_joints, 0);
  EXPECT_LT((r.imu.orientation.toRotationMatrix() - s0.rotation).norm(), 1e-12);
  EXPECT_LT((r.imu.linear_acceleration - s0.rotation.transpose() * mcpc::gravity_up()).norm(),
            1e-9);
  EXPECT_LT(r.imu.angular_velocity.norm(), 1e-12);
  // The F/T reading, moved back to the limb-end frame, is the applied wrench (limb frame = world
  // here since the command rotation is identity).
  const Vector6d w0 = mcpc::ft_to_limb_frame(r.ft[0], placements[0]);
  EXPECT_LT((w0 - robot.plant().applied_wrench(0)).norm(), 1e-9);
  // In the sensor frame the force is rotated by -90 deg about z and the moment is about the sensor.
  EXPECT_NEAR(r.ft[0].force.z(), mg / 2, 1e-9);
  EXPECT_LT((robot.estimated_state().com - robot.plant().true_state().com).norm(), 1e-15);

  // The readings pass the validator.
  mcpc::SensorValidator validator(hal.layout());
  const auto check = validator.check(r);
  EXPECT_TRUE(check.ok()) << check.message();
}

TEST(CentroidalPlantRobot, CommandSide) {
  CentroidalPlantRobot robot(CentroidalPlantParams{});
  mcpc::JointCommands none(robot.layout());
  EXPECT_EQ(robot.write(none), HalStatus::kOk);
  mcpc::JointCommands some;
  some.num_joints = 3;
  EXPECT_EQ(robot.write(some), HalStatus::kInvalidCommand);
  auto cmds = standing(1000.0);
  cmds[1].wrench[0] = std::nan("");
  EXPECT_EQ(robot.write_limb_wrenches(cmds), HalStatus::kInvalidCommand);
}

TEST(CentroidalPlantRobot, ReadDoesNotAllocate) {
  CentroidalPlantRobot robot(CentroidalPlantParams::realistic());
  mcpc::SensorReadings r(robot.layout());
  const auto cmds = standing(1000.0);
  mcpc::test::AllocationScope scope;
  for (int k = 0; k < 50; ++k) {
    robot.write_limb_wrenches(cmds);
    robot.step(0.002);
    robot.read(r);
  }
  EXPECT_EQ(scope.count(), 0u);
}
