// MujocoRobot: the HAL readings of the simulated humanoid against MuJoCo's own state and against
// Newton-Euler on the bodies below the sensors; noise integration; the servo; pushes, external
// wrenches and the mass scale against momentum; allocation-free runtime calls; errors.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <vector>

#include "common/alloc_counter.hpp"
#include "common/keep_max.hpp"
#include "mcpc/robot/kinematics.hpp"
#include "mujoco_test_util.hpp"

namespace mcpc::sim {
namespace {

using RowMatrix3 = Eigen::Matrix<mjtNum, 3, 3, Eigen::RowMajor>;
Vector3d vec3(const mjtNum* v) { return Vector3d(v[0], v[1], v[2]); }
Matrix3d mat3(const mjtNum* m) { return Eigen::Map<const RowMatrix3>(m); }

const char* kFtSites[4] = {"l_ankle_ft", "r_ankle_ft", "l_wrist_ft", "r_wrist_ft"};

// "At rest" after 1.5 s in the crouch: every body below a sensor accelerates by less than
// kRestAcceleration [m/s^2] and kRestAngularAcceleration [rad/s^2] (asserted where used). The
// servos settle with time constants of tens of ms (kd / kp), so 1.5 s leaves only the soft
// contacts' residual creep.
constexpr double kRestAcceleration = 0.05;
constexpr double kRestAngularAcceleration = 0.5;

/// Acceleration of body b's CoM, world [m/s^2], and its angular acceleration [rad/s^2].
/// MuJoCo's cacc carries the gravity offset (the world accelerates at -g), so add g back.
void body_acceleration(const mjModel* m, mjData* d, int b, Vector3d& a, Vector3d& alpha) {
  mjtNum res[6];
  mj_objectAcceleration(m, d, mjOBJ_BODY, b, res, 0);
  alpha = vec3(res);
  a = vec3(res + 3) + Vector3d(m->opt.gravity[0], m->opt.gravity[1], m->opt.gravity[2]);
}

TEST(MujocoRobot, KeyframeConfigurationIsTheCrouchOfTheRobotModel) {
  MujocoRobot robot(test::humanoid_params());
  const robot::Configuration q = robot.keyframe_configuration("crouch");
  const robot::Configuration expected = test::crouch(test::humanoid());  // mcpc's FK
  EXPECT_LT((q.base_position - expected.base_position).norm(), 1e-9);
  EXPECT_LT((q.base_rotation - expected.base_rotation).norm(), 1e-12);
  EXPECT_LT((q.joints - expected.joints).cwiseAbs().maxCoeff(), 1e-12);
  const JointCommands cmd = robot.keyframe_command("crouch");
  for (int j = 0; j < cmd.num_joints; ++j)
    EXPECT_EQ(cmd.positions[static_cast<std::size_t>(j)], q.joints(j));
}

TEST(MujocoRobot, AnkleReadingsCarryTheRobotWeight) {
  MujocoRobot robot(test::humanoid_params());
  const auto start = std::chrono::steady_clock::now();
  test::stand_in_crouch(robot, 1.5);
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf(
      "[ timing   ] 1.5 s of humanoid physics at 1 kHz (500 Hz control): %.3f s wall, "
      "real-time factor %.1f\n",
      wall, 1.5 / wall);
  const mjModel* m = robot.model();
  const mjData* d = robot.data();
  const GroundTruth& gt = robot.ground_truth();
  SensorReadings r(robot.layout());
  ASSERT_EQ(robot.read(r), HalStatus::kOk);
  EXPECT_EQ(gt.physics_warnings, 0);
  EXPECT_EQ(gt.foreign_contacts, 0) << gt.first_foreign_geom;
  EXPECT_GT(gt.limb_contacts[0], 0);
  EXPECT_GT(gt.limb_contacts[1], 0);
  EXPECT_EQ(gt.limb_contacts[2] + gt.limb_contacts[3], 0);
  EXPECT_NEAR(gt.total_mass, test::humanoid().total_mass(), 1e-9);

  const double weight = gt.total_mass * kGravity;
  Vector3d total = Vector3d::Zero();
  for (int l = 0; l < 2; ++l) {
    const int site = mj_name2id(m, mjOBJ_SITE, kFtSites[l]);
    const double m_plate = m->body_mass[m->site_bodyid[site]];
    EXPECT_NEAR(m_plate, 0.6, 1e-12);  // docs/robot.md: the sole plate hangs below the sensor
    const Vector3d f_world =
        mat3(d->site_xmat + 9 * site) * r.ft[static_cast<std::size_t>(l)].force;
    // Sign: the floor pushes the robot up, so the reading in world axes points up.
    EXPECT_GT(f_world.z(), 0.3 * weight) << kFtSites[l];
    total += f_world + m_plate * kGravity * Vector3d::UnitZ();
  }
  EXPECT_NEAR(total.z(), weight, 0.01 * weight);
  EXPECT_LT(total.head<2>().norm(), 0.01 * weight);
}

TEST(MujocoRobot, ReadingIsTheNegatedMujocoSensor) {
  MujocoRobot robot(test::humanoid_params());
  test::stand_in_crouch(robot, 0.5);
  const mjModel* m = robot.model();
  const mjData* d = robot.data();
  SensorReadings r(robot.layout());
  robot.read(r);
  for (int l = 0; l < 4; ++l) {
    const std::string name = kFtSites[l];
    const int fs = mj_name2id(m, mjOBJ_SENSOR, (name + "_force").c_str());
    const int ts = mj_name2id(m, mjOBJ_SENSOR, (name + "_torque").c_str());
    EXPECT_EQ(r.ft[static_cast<std::size_t>(l)].force, -vec3(d->sensordata + m->sensor_adr[fs]));
    EXPECT_EQ(r.ft[static_cast<std::size_t>(l)].moment, -vec3(d->sensordata + m->sensor_adr[ts]));
  }
}

TEST(MujocoRobot, ReadingsAgreeWithContactWrenchesAndNewtonEulerBelowTheSensor) {
  MujocoRobot robot(test::humanoid_params());
  test::stand_in_crouch(robot, 1.5);
  const mjModel* m = robot.model();
  mjData* d = robot.data();
  const GroundTruth& gt = robot.ground_truth();
  SensorReadings r(robot.layout());
  robot.read(r);
  const Vector3d g_vec(0.0, 0.0, -kGravity);
  for (int l = 0; l < 4; ++l) {
    const auto li = static_cast<std::size_t>(l);
    const int site = mj_name2id(m, mjOBJ_SITE, kFtSites[l]);
    const int b = m->site_bodyid[site];  // the body below the sensor (sole plate / hand)
    const double mass = m->body_mass[b];
    const Matrix3d rs = mat3(d->site_xmat + 9 * site);
    const Vector3d ps = vec3(d->site_xpos + 3 * site);
    const Vector3d lever = vec3(d->xipos + 3 * b) - ps;  // sensor origin -> body CoM
    const Vector3d f = rs * r.ft[li].force;              // reading, world axes
    const Vector3d n = rs * r.ft[li].moment;             // about the sensor origin
    const Vector3d fc = gt.limb_contact_wrench[li].head<3>();
    const Vector3d nc = gt.limb_contact_wrench[li].tail<3>();

    // (1) Static: the reading is the contact wrench plus the weight of the body below the sensor
    // (the backend does not compensate it). The neglected inertial wrench m a, I alpha +
    // (c - p) x m a is bounded by the rest condition.
    Vector3d a, alpha;
    body_acceleration(m, d, b, a, alpha);
    ASSERT_LT(a.norm(), kRestAcceleration) << kFtSites[l];
    ASSERT_LT(alpha.norm(), kRestAngularAcceleration) << kFtSites[l];
    const Vector3d inertia = vec3(m->body_inertia + 3 * b);
    const double tol_f = mass * kRestAcceleration;
    const double tol_n = lever.norm() * tol_f + inertia.maxCoeff() * kRestAngularAcceleration;
    EXPECT_LT((f - (fc + mass * g_vec)).norm(), tol_f) << kFtSites[l];
    EXPECT_LT((n - (nc + lever.cross(mass * g_vec))).norm(), tol_n) << kFtSites[l];

    // (2) Dynamic, exact: Newton-Euler of that body with its actual accelerations. Forces on it:
    // the proximal side -reading, the environment (fc, nc) and gravity.
    //   m a = fc + m g - f,   I alpha + w x I w = nc + lever x m (g - a) - n   (about its CoM,
    // moments moved from the sensor origin).
    const Matrix3d ri = mat3(d->ximat + 9 * b);
    const Matrix3d inertia_world = ri * inertia.asDiagonal() * ri.transpose();
    mjtNum vel[6];
    mj_objectVelocity(m, d, mjOBJ_BODY, b, vel, 0);
    const Vector3d w = vec3(vel);
    const Vector3d f_ne = fc + mass * (g_vec - a);
    const Vector3d n_ne =
        nc + lever.cross(mass * (g_vec - a)) - inertia_world * alpha - w.cross(inertia_world * w);
    EXPECT_LT((f - f_ne).norm(), 1e-6 * (1.0 + f.norm())) << kFtSites[l];
    EXPECT_LT((n - n_ne).norm(), 1e-6 * (1.0 + n.norm())) << kFtSites[l];
  }
  // The hands touch nothing: their readings are the hand weight, pulling down.
  for (int l = 2; l < 4; ++l) {
    const int site = mj_name2id(m, mjOBJ_SITE, kFtSites[l]);
    const double mass = m->body_mass[m->site_bodyid[site]];
    EXPECT_NEAR(mass, 0.9, 1e-12);
    const Vector3d f = mat3(d->site_xmat + 9 * site) * r.ft[static_cast<std::size_t>(l)].force;
    EXPECT_LT((f - Vector3d(0.0, 0.0, -mass * kGravity)).norm(), mass * kRestAcceleration);
  }
}

TEST(MujocoRobot, ReadingsDescribeTheReportedState) {
  // While the chest turns at about 1 rad/s (waist yaw step), a reading one physics step stale
  // (MuJoCo's sensors after mj_step) would be 1e-3 rad off. mcpc's own FK of the reported
  // configuration must reproduce the IMU attitude and MuJoCo's site poses.
  MujocoRobot robot(test::humanoid_params());
  test::stand_in_crouch(robot, 0.2);
  JointCommands cmd = robot.keyframe_command("crouch");
  cmd.positions[static_cast<std::size_t>(test::humanoid().joint_index("waist_y"))] = 0.4;
  robot::Kinematics kin(test::humanoid());
  const int imu = test::humanoid().frame_index("imu");
  const int site = mj_name2id(robot.model(), mjOBJ_SITE, "imu");
  SensorReadings r(robot.layout());
  double max_rate = 0.0;
  for (int k = 0; k < 50; ++k) {
    robot.write(cmd);
    robot.advance();
    robot.read(r);
    const GroundTruth& gt = robot.ground_truth();
    const robot::Configuration q = gt.configuration();
    for (int j = 0; j < r.num_joints; ++j)
      EXPECT_EQ(r.joint_positions[static_cast<std::size_t>(j)], q.joints(j));
    kin.update(q);
    const robot::Pose pose = kin.frame_pose(imu);
    EXPECT_LT((r.imu.orientation.toRotationMatrix() - pose.rotation).norm(), 1e-9) << k;
    EXPECT_LT((vec3(robot.data()->site_xpos + 3 * site) - pose.position).norm(), 1e-9) << k;
    EXPECT_LT((gt.com - kin.com()).norm(), 1e-9) << k;
    mcpc::test::keep_max(max_rate, r.imu.angular_velocity.norm());
  }
  EXPECT_GT(max_rate, 0.5);  // the check above is sensitive to a one-step lag
}

TEST(MujocoRobot, ImuAtRestReadsTheSiteAttitudeAndPlusGUp) {
  MujocoRobot robot(test::humanoid_params());
  test::stand_in_crouch(robot, 1.5);
  const mjModel* m = robot.model();
  mjData* d = robot.data();
  SensorReadings r(robot.layout());
  robot.read(r);
  const int site = mj_name2id(m, mjOBJ_SITE, "imu");
  const Matrix3d rs = mat3(d->site_xmat + 9 * site);
  EXPECT_LT((r.imu.orientation.toRotationMatrix() - rs).norm(), 1e-9);
  // Gyro: the site's angular velocity in its own frame.
  mjtNum vel[6];
  mj_objectVelocity(m, d, mjOBJ_SITE, site, vel, 1);
  EXPECT_LT((r.imu.angular_velocity - vec3(vel)).norm(), 1e-12);
  EXPECT_LT(r.imu.angular_velocity.norm(), 0.01);
  // Accelerometer: specific force a - g_vec in the site frame; at rest +g along world z.
  Vector3d a, alpha;
  body_acceleration(m, d, m->site_bodyid[site], a, alpha);
  ASSERT_LT(a.norm(), kRestAcceleration);
  const Vector3d up_in_site = rs.transpose() * Vector3d::UnitZ();
  // The chest's (site's) acceleration at rest: the body's CoM acceleration plus alpha x r,
  // |r| < 0.3 m, so the bound is kRestAcceleration + 0.3 kRestAngularAcceleration.
  ASSERT_LT(alpha.norm(), kRestAngularAcceleration);
  EXPECT_LT((r.imu.linear_acceleration - kGravity * up_in_site).norm(),
            kRestAcceleration + 0.3 * kRestAngularAcceleration);
  EXPECT_GT(r.imu.linear_acceleration.dot(up_in_site), 0.99 * kGravity);
  // The ground truth's noise-free sample is what read() returns without noise.
  EXPECT_EQ(r.imu.linear_acceleration, robot.ground_truth().sensors.imu.linear_acceleration);
}

TEST(MujocoRobot, NoiseIsAppliedAroundTheTruthWithTheConfiguredStatistics) {
  MujocoRobotParams p = test::humanoid_params();
  p.imu_noise.gyro_std = Vector3d(0.01, 0.02, 0.01);
  p.imu_noise.gyro_bias = Vector3d(0.005, 0.0, -0.005);
  p.ft_noise.force_std = Vector3d(2.0, 2.0, 4.0);
  p.ft_noise.force_bias = Vector3d(0.0, 1.0, -3.0);
  p.encoder_noise.std = 2e-4;
  p.seed = 5;
  MujocoRobot robot(p);
  test::stand_in_crouch(robot, 0.2);
  // n samples: bounds of 4.5 standard errors (see tests/sim/test_sensor_noise.cpp).
  const int n = 1000;
  double sum_gyro = 0, sum2_gyro = 0, sum_fz = 0, sum2_fz = 0, sum_enc = 0, sum2_enc = 0;
  SensorReadings r(robot.layout());
  const JointCommands cmd = robot.keyframe_command("crouch");
  for (int k = 0; k < n; ++k) {
    robot.write(cmd);
    robot.advance();
    robot.read(r);
    const SensorReadings& clean = robot.ground_truth().sensors;
    const double eg = r.imu.angular_velocity(1) - clean.imu.angular_velocity(1);
    const double ef = r.ft[0].force(2) - clean.ft[0].force(2);
    const double ee = r.joint_positions[3] - clean.joint_positions[3];
    sum_gyro += eg;
    sum2_gyro += eg * eg;
    sum_fz += ef;
    sum2_fz += ef * ef;
    sum_enc += ee;
    sum2_enc += ee * ee;
  }
  auto check = [&](double sum, double sum2, double bias, double sigma, const char* what) {
    const double mean = sum / n, sd = std::sqrt((sum2 - sum * sum / n) / (n - 1));
    EXPECT_NEAR(mean, bias, 4.5 * sigma / std::sqrt(n)) << what;
    EXPECT_NEAR(sd / sigma, 1.0, 4.5 / std::sqrt(2.0 * n)) << what;
  };
  check(sum_gyro, sum2_gyro, 0.0, 0.02, "gyro y");
  check(sum_fz, sum2_fz, -3.0, 4.0, "left ankle force z");
  check(sum_enc, sum2_enc, 0.0, 2e-4, "encoder 3");
}

TEST(MujocoRobot, SeededNoiseIsReproducibleAndDoesNotTouchThePhysics) {
  MujocoRobotParams p = test::humanoid_params();
  p.imu_noise.accelerometer_std = Vector3d::Constant(0.1);
  p.encoder_noise.std = 1e-3;
  p.seed = 42;
  MujocoRobot a(p), b(p);
  p.seed = 43;
  MujocoRobot c(p);
  SensorReadings ra(a.layout()), rb(b.layout()), rc(c.layout());
  for (MujocoRobot* robot : {&a, &b, &c})
    robot->reset(robot->keyframe_configuration("crouch"));
  const JointCommands cmd = a.keyframe_command("crouch");
  int differ = 0;
  for (int k = 0; k < 50; ++k) {
    for (MujocoRobot* robot : {&a, &b, &c}) {
      robot->write(cmd);
      robot->advance();
    }
    a.read(ra);
    b.read(rb);
    c.read(rc);
    EXPECT_EQ(ra.joint_positions, rb.joint_positions);
    EXPECT_EQ(ra.imu.linear_acceleration, rb.imu.linear_acceleration);
    differ += ra.joint_positions != rc.joint_positions;
    // The noise is on the readings only: the simulated states are bit-identical.
    EXPECT_EQ(a.ground_truth().com, c.ground_truth().com);
  }
  EXPECT_EQ(differ, 50);
}

TEST(MujocoRobot, DelayedAndQuantizedReadings) {
  MujocoRobotParams p = test::humanoid_params();
  p.encoder_noise.delay = 3;
  p.encoder_noise.quantization = 2.0 * M_PI / 131072.0;
  p.ft_noise.delay = 2;
  p.imu_noise.delay = 1;
  MujocoRobot robot(p);
  robot.reset(robot.keyframe_configuration("crouch"));
  std::vector<SensorReadings> history{robot.ground_truth().sensors};
  const JointCommands cmd = robot.keyframe_command("crouch");
  SensorReadings r(robot.layout());
  for (int k = 1; k <= 10; ++k) {
    robot.write(cmd);
    robot.advance();
    history.push_back(robot.ground_truth().sensors);
    robot.read(r);
    auto past = [&](int delay) -> const SensorReadings& {
      return history[static_cast<std::size_t>(std::max(0, k - delay))];
    };
    for (int j = 0; j < r.num_joints; ++j) {
      const auto i = static_cast<std::size_t>(j);
      const double q = p.encoder_noise.quantization;
      EXPECT_NEAR(r.joint_positions[i], q * std::round(past(3).joint_positions[i] / q), 1e-15);
    }
    EXPECT_EQ(r.ft[1].force, past(2).ft[1].force);
    EXPECT_EQ(r.imu.angular_velocity, past(1).imu.angular_velocity);
    EXPECT_DOUBLE_EQ(r.stamp, robot.time());
  }
}

TEST(MujocoRobot, JointServoTracksTheTarget) {
  MujocoRobot robot(test::humanoid_params());
  test::stand_in_crouch(robot, 0.3);
  JointCommands cmd = robot.keyframe_command("crouch");
  const int elbow = test::humanoid().joint_index("l_elbow_p");
  const auto e = static_cast<std::size_t>(elbow);
  cmd.positions[e] -= 0.3;  // bend the free left elbow by 0.3 rad
  SensorReadings r(robot.layout());
  robot.read(r);
  const double start_error = std::abs(r.joint_positions[e] - cmd.positions[e]);
  EXPECT_GT(start_error, 0.29);
  test::hold(robot, cmd, 0.5);
  robot.read(r);
  // A position servo holds the target up to the gravity load / kp: the distal chain of the elbow
  // (forearm, wrist, hand: 4.1 kg) at no more than 0.47 m gives 18.9 N m, kp = 1500 N m/rad.
  const double bound = 4.1 * kGravity * 0.47 / 1500.0;
  EXPECT_LT(std::abs(r.joint_positions[e] - cmd.positions[e]), bound);
  EXPECT_LT(std::abs(robot.ground_truth().joint_velocities[e]), 0.01);
}

TEST(MujocoRobot, PushChangesTheComVelocityByExactlyDv) {
  MujocoRobot robot(test::humanoid_params());
  test::stand_in_crouch(robot, 0.3);
  const GroundTruth before = robot.ground_truth();
  const Vector3d dv(0.3, -0.2, 0.1);
  robot.apply_push(dv);
  const GroundTruth& after = robot.ground_truth();
  EXPECT_LT((after.com_velocity - before.com_velocity - dv).norm(), 1e-9);
  EXPECT_LT((after.angular_momentum - before.angular_momentum).norm(), 1e-9);
  EXPECT_LT((after.com - before.com).norm(), 1e-15);
}

// A diverging simulation is reported through the ground truth and last_warning(), and MuJoCo's
// warning goes to stderr: not to stdout (mcpc-sim's JSON) and not into MUJOCO_LOG.TXT.
TEST(MujocoRobot, DivergenceIsReportedOnStderrOnly) {
  MujocoRobot robot(test::humanoid_params());
  test::stand_in_crouch(robot, 0.1);
  EXPECT_EQ(robot.ground_truth().physics_warnings, 0);
  EXPECT_EQ(robot.last_warning(), "");
  std::remove("MUJOCO_LOG.TXT");
  robot.apply_push(Vector3d(1e11, 0.0, 0.0));  // |qvel| above mjMAXVAL: MuJoCo resets the state
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  test::hold(robot, robot.keyframe_command("crouch"), 0.01);
  const std::string out = ::testing::internal::GetCapturedStdout();
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_GT(robot.ground_truth().physics_warnings, 0);
  EXPECT_NE(robot.last_warning(), "");
  EXPECT_EQ(out, "");
  EXPECT_NE(err.find("MuJoCo warning"), std::string::npos) << err;
  std::FILE* log = std::fopen("MUJOCO_LOG.TXT", "r");
  EXPECT_EQ(log, nullptr);
  if (log) std::fclose(log);
  robot.reset(robot.keyframe_configuration("crouch"));
  EXPECT_EQ(robot.ground_truth().physics_warnings, 0);
}

TEST(MujocoRobot, ExternalWrenchChangesTheMomentumByItsImpulse) {
  // In the air (2 m up, no contact) the CoM obeys m c'' = F + m g exactly up to the
  // discretization of the CoM Jacobian (joints held still by the servos).
  MujocoRobot robot(test::humanoid_params());
  robot::Configuration q = robot.keyframe_configuration("crouch");
  q.base_position.z() += 2.0;
  robot.reset(q);
  const double mass = robot.ground_truth().total_mass;
  const Vector3d force(60.0, -30.0, 0.0);
  robot.set_external_wrench(force, Vector3d::Zero(), 0.1);
  const JointCommands cmd = robot.keyframe_command("crouch");
  test::hold(robot, cmd, 0.1);
  const Vector3d v1 = robot.ground_truth().com_velocity;
  EXPECT_LT((v1.head<2>() - force.head<2>() * 0.1 / mass).norm(), 1e-3 * force.norm() * 0.1 / mass);
  EXPECT_NEAR(v1.z(), -kGravity * 0.1, 1e-3);
  test::hold(robot, cmd, 0.1);  // the force has ended: horizontal momentum is conserved
  EXPECT_LT((robot.ground_truth().com_velocity.head<2>() - v1.head<2>()).norm(), 1e-6);
  EXPECT_EQ(robot.ground_truth().limb_contacts[0] + robot.ground_truth().limb_contacts[1], 0);
}

TEST(MujocoRobot, MassScaleScalesTheWeight) {
  MujocoRobotParams p = test::humanoid_params();
  p.mass_scale = 1.1;
  MujocoRobot robot(p);
  const double m_nominal = test::humanoid().total_mass();
  EXPECT_NEAR(robot.ground_truth().total_mass, 1.1 * m_nominal, 1e-9 * m_nominal);
  double bodies = 0.0;
  for (int b = 1; b < robot.model()->nbody; ++b)
    bodies += robot.model()->body_mass[b];
  EXPECT_NEAR(bodies, 1.1 * m_nominal, 1e-9 * m_nominal);
  // The dynamics use it: the floor carries 1.1 m g.
  test::stand_in_crouch(robot, 1.0);
  const GroundTruth& gt = robot.ground_truth();
  const double fz = gt.limb_contact_wrench[0](2) + gt.limb_contact_wrench[1](2);
  EXPECT_NEAR(fz, 1.1 * m_nominal * kGravity, 0.01 * m_nominal * kGravity);
}

TEST(MujocoRobot, RuntimeCallsAllocateNothing) {
  MujocoRobotParams p = test::humanoid_params();
  p.imu_noise.gyro_std = Vector3d::Constant(0.01);
  p.imu_noise.delay = 2;
  p.ft_noise.force_std = Vector3d::Constant(1.0);
  p.encoder_noise.delay = 1;
  MujocoRobot robot(p);
  robot.reset(robot.keyframe_configuration("crouch"));
  JointCommands cmd = robot.keyframe_command("crouch");
  SensorReadings r(robot.layout());
  double sink = 0.0;
  test::AllocationScope scope;
  for (int k = 0; k < 200; ++k) {
    robot.read(r);
    cmd.positions[0] = 0.001 * k;
    robot.write(cmd);
    robot.advance();
    sink += robot.ground_truth().com.z() + robot.time();
  }
  robot.apply_push(Vector3d(0.01, 0.0, 0.0));
  robot.set_external_wrench(Vector3d(1.0, 0.0, 0.0), Vector3d::Zero(), 0.01);
  robot.advance();
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(MujocoRobot, InvalidCommandsAreRejectedAndIgnored) {
  MujocoRobot robot(test::humanoid_params());
  robot.reset(robot.keyframe_configuration("crouch"));
  JointCommands bad(robot.layout());
  bad.num_joints = robot.layout().num_joints - 1;
  EXPECT_EQ(robot.write(bad), HalStatus::kInvalidCommand);
  JointCommands nan = robot.keyframe_command("crouch");
  nan.positions[4] = std::nan("");
  EXPECT_EQ(robot.write(nan), HalStatus::kInvalidCommand);
  robot.advance();  // the crouch (from reset) is still the target
  EXPECT_EQ(
      robot.data()
          ->ctrl[mj_name2id(robot.model(), mjOBJ_ACTUATOR, test::humanoid().joint(4).name.c_str())],
      robot.keyframe_command("crouch").positions[4]);
}

std::string error_of(const MujocoRobotParams& p) {
  try {
    MujocoRobot robot(p);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no throw";
}

TEST(MujocoRobot, ConstructionErrorsNameTheCulprit) {
  MujocoRobotParams p = test::humanoid_params();
  p.scene_path = "/nonexistent/scene.xml";
  EXPECT_NE(error_of(p).find("/nonexistent/scene.xml"), std::string::npos);
  p = test::humanoid_params();
  p.joint_names[3] = "no_such_joint";
  EXPECT_NE(error_of(p).find("'no_such_joint'"), std::string::npos);
  p = test::humanoid_params();
  p.ft_sites[2] = "no_such_site";
  EXPECT_NE(error_of(p).find("'no_such_site'"), std::string::npos);
  p = test::humanoid_params();
  p.ft_sites[2] = "l_palm";  // a site without force/torque sensors
  EXPECT_NE(error_of(p).find("no force sensor on site 'l_palm'"), std::string::npos);
  p = test::humanoid_params();
  p.limb_geoms[0] = {"floor"};  // not a robot geom
  EXPECT_NE(error_of(p).find("'floor'"), std::string::npos);
  p = test::humanoid_params();
  p.physics_dt = 0.0015;
  EXPECT_NE(error_of(p).find("physics_dt"), std::string::npos);
  p = test::humanoid_params();
  p.mass_scale = -1.0;
  EXPECT_NE(error_of(p).find("mass_scale"), std::string::npos);
  p = test::humanoid_params();
  p.joint_names.push_back(p.joint_names[0]);
  EXPECT_NE(error_of(p).find("repeated"), std::string::npos);
  MujocoRobot robot(test::humanoid_params());
  EXPECT_THROW(robot.reset(robot::Configuration(3)), std::invalid_argument);
  EXPECT_THROW(robot.keyframe_configuration("nope"), std::invalid_argument);
}

TEST(MujocoRobot, SceneTextResolvesIncludesAgainstTheAssetDir) {
  MujocoRobotParams p = test::humanoid_params();
  p.scene_path.clear();
  p.scene_xml = "<mujoco model=\"wrapped\"><include file=\"mcpc_humanoid.xml\"/></mujoco>";
  p.asset_dir = test::model_dir();
  MujocoRobot robot(p);
  EXPECT_EQ(robot.model()->nu, test::humanoid().num_joints());
  EXPECT_EQ(robot.model()->opt.timestep, p.physics_dt);
}

}  // namespace
}  // namespace mcpc::sim
