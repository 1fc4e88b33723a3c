// The names and signatures of 0.1 that 0.2 replaced (issue 29, item 3: XResult for solvers,
// XOutput for per-cycle blocks, `const XOutput& update(const XInput&)` for every per-cycle block)
// still compile for one release and give what the new ones give, to the last bit: they forward to
// the same code. This file is the one place that calls them.
#include <gtest/gtest.h>

#include <limits>
#include <type_traits>

#include "common/alloc_counter.hpp"
#include "mcpc/contact/wrench_distribution.hpp"
#include "mcpc/hal/validator.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/preview/centroidal_planner.hpp"
#include "mcpc/robot/state_estimator.hpp"
#include "mcpc/stabilizer/centroidal_feedback.hpp"
#include "mcpc/stabilizer/damping_control.hpp"
#include "robot/humanoid.hpp"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wdeprecated-declarations"

namespace mcpc {
namespace {

static_assert(std::is_same<contact::WrenchSolution, contact::WrenchResult>::value, "");
static_assert(std::is_same<SensorCheck, SensorCheckResult>::value, "");
static_assert(std::is_same<CentroidalFeedbackResult, CentroidalFeedbackOutput>::value, "");

void expect_same(const PlannerOutput& a, const PlannerOutput& b, int k) {
  EXPECT_EQ(a.status, b.status) << k;
  EXPECT_EQ(a.time, b.time) << k;
  EXPECT_EQ(a.planned.com, b.planned.com) << k;
  EXPECT_EQ(a.planned.com_vel, b.planned.com_vel) << k;
  EXPECT_EQ(a.planned.com_acc, b.planned.com_acc) << k;
  EXPECT_EQ(a.planned.euler, b.planned.euler) << k;
  EXPECT_EQ(a.planned.euler_rate, b.planned.euler_rate) << k;
  EXPECT_EQ(a.planned.euler_acc, b.planned.euler_acc) << k;
  EXPECT_EQ(a.jerk, b.jerk) << k;
  EXPECT_EQ(a.resultant_wrench, b.resultant_wrench) << k;
  EXPECT_EQ(a.contact_wrench, b.contact_wrench) << k;
}

void expect_same(const DampingOutput& a, const DampingOutput& b, int num_limbs, int k) {
  EXPECT_EQ(a.status, b.status) << k;
  EXPECT_EQ(a.failed_limb, b.failed_limb) << k;
  EXPECT_EQ(a.num_contacts, b.num_contacts) << k;
  for (int l = 0; l < num_limbs; ++l) {
    const DampingLimbOutput& x = a.limbs[static_cast<std::size_t>(l)];
    const DampingLimbOutput& y = b.limbs[static_cast<std::size_t>(l)];
    EXPECT_EQ(x.compliance_position, y.compliance_position) << k << " limb " << l;
    EXPECT_EQ(x.compliance_rotation, y.compliance_rotation) << k << " limb " << l;
    EXPECT_EQ(x.displacement, y.displacement) << k << " limb " << l;
    EXPECT_EQ(x.displacement_world, y.displacement_world) << k << " limb " << l;
    EXPECT_EQ(x.gains.kd, y.gains.kd) << k << " limb " << l;
    EXPECT_EQ(x.gains.ks, y.gains.ks) << k << " limb " << l;
    EXPECT_EQ(x.gains.kf, y.gains.kf) << k << " limb " << l;
  }
}

void expect_same(const CentroidalState& a, const CentroidalState& b, int k) {
  EXPECT_EQ(a.com, b.com) << k;
  EXPECT_EQ(a.com_velocity, b.com_velocity) << k;
  EXPECT_EQ(a.rotation, b.rotation) << k;
  EXPECT_EQ(a.euler, b.euler) << k;
  EXPECT_EQ(a.euler_rate, b.euler_rate) << k;
  EXPECT_EQ(a.angular_velocity, b.angular_velocity) << k;
}

// A planner stepped with step() plans what one stepped with update() plans, through a CoM step
// and a NaN sample (kInvalidReference), and step() leaves output() as update() does.
TEST(DeprecatedNames, PlannerStepIsUpdate) {
  CentroidalPlannerParams p;
  p.horizon_steps = 80;
  CentroidalPlanner old_api(p), new_api(p);
  CentroidalPlanState s0;
  s0.com = Vector3d(0.0, 0.0, 0.95);
  ASSERT_TRUE(old_api.reset(s0));
  ASSERT_TRUE(new_api.reset(s0));
  const auto reference = [](double t) {
    CentroidalReference r;
    r.com = Vector3d(t < 0.3 ? 0.0 : 0.1, 0.0, 0.95);
    if (t > 0.5 && t < 0.51) r.com.x() = std::numeric_limits<double>::quiet_NaN();
    return r;
  };
  int invalid = 0;
  for (int k = 0; k < 500; ++k) {
    while (old_api.needs_reference())
      old_api.push_reference(reference(old_api.next_reference_time()));
    while (new_api.needs_reference())
      new_api.push_reference(reference(new_api.next_reference_time()));
    const PlannerOutput a = old_api.step();
    const PlannerOutput& b = new_api.update();
    expect_same(a, b, k);
    expect_same(old_api.output(), b, k);
    invalid += b.status == PlannerStatus::kInvalidReference ? 1 : 0;
  }
  EXPECT_GT(invalid, 0);                              // the NaN sample was seen by both
  EXPECT_GT(new_api.output().planned.com.x(), 0.05);  // and the step was followed
}

// compute() gives update()'s output for the same states, valid or not, and is const.
TEST(DeprecatedNames, FeedbackComputeIsUpdate) {
  CentroidalFeedback fb(CentroidalFeedbackParams::ladder());
  CentroidalState d, a;
  d.com = Vector3d(0.02, -0.01, 0.9);
  d.com_velocity = Vector3d(0.1, 0.0, 0.0);
  d.euler_rate = Vector3d(0.0, 0.2, 0.0);
  a.com = Vector3d(0.0, 0.0, 0.88);
  a.rotation = so3::exp(Vector3d(0.05, -0.1, 0.2));
  const Vector6d wp = (Vector6d() << 1.0, 2.0, 3.0, 4.0, 5.0, 6.0).finished();
  for (const bool finite : {true, false}) {
    if (!finite) a.euler_rate.z() = std::numeric_limits<double>::quiet_NaN();
    const CentroidalFeedback& const_fb = fb;
    const CentroidalFeedbackOutput old_out = const_fb.compute(d, a, wp);
    const CentroidalFeedbackOutput& new_out = fb.update({d, a, wp});
    EXPECT_EQ(old_out.status, new_out.status);
    EXPECT_EQ(old_out.status, finite ? FeedbackStatus::kOk : FeedbackStatus::kNonFiniteInput);
    EXPECT_EQ(old_out.delta_wrench, new_out.delta_wrench);
    EXPECT_EQ(old_out.desired_resultant_wrench, new_out.desired_resultant_wrench);
    EXPECT_EQ(old_out.orientation_error, new_out.orientation_error);
  }
}

// update(in, out) copies what update(in) returns and returns its status, through contact
// changes, the single-contact rule and an input it rejects (state held).
TEST(DeprecatedNames, DampingUpdateIntoOutIsUpdate) {
  DampingControl old_api(DampingControlParams::ladder()), new_api(DampingControlParams::ladder());
  DampingInput in;
  in.dt = 0.002;
  DampingOutput out;
  for (int k = 0; k < 300; ++k) {
    for (int l = 0; l < 4; ++l) {
      DampingLimbInput& li = in.limbs[static_cast<std::size_t>(l)];
      li.in_contact = l < 2 ? (k / 50 + l) % 3 != 0 : k > 150;
      li.desired_position = Vector3d(0.1 * l, 0.002 * k, 0.3);
      li.desired_rotation = so3::exp(Vector3d(0.1, -0.05 * l, 0.001 * k));
      li.measured_wrench << 5.0 * l, -3.0, 300.0 + k, 2.0, -1.0, 0.5;
      li.desired_wrench << 0.0, 0.0, 280.0, 0.0, 0.0, 0.1 * l;
    }
    if (k == 200) in.limbs[1].measured_wrench(2) = std::numeric_limits<double>::infinity();
    const DampingStatus status = old_api.update(in, out);
    const DampingOutput& expected = new_api.update(in);
    EXPECT_EQ(status, expected.status) << k;
    EXPECT_EQ(status, k == 200 ? DampingStatus::kNonFiniteInput : DampingStatus::kOk) << k;
    expect_same(out, expected, 4, k);
    expect_same(old_api.output(), expected, 4, k);
  }
}

// The five-argument update() estimates what update(StateEstimatorInput) does, a rejected reading
// included, and allocates nothing either.
TEST(DeprecatedNames, EstimatorUpdateWithArgumentsIsUpdate) {
  const robot::RobotModel& model = test::humanoid();
  robot::KinematicStateEstimator old_api(model), new_api(model);
  const int sole = model.find_frame("l_sole");
  robot::StateEstimatorInput in;
  in.joints = model.neutral_joints();
  in.anchor_frame = sole;
  in.imu_orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.2, Vector3d::UnitY()));
  test::AllocationScope scope;
  for (int k = 0; k < 50; ++k) {
    in.joints(0) = 0.01 * k;
    in.gyro = Vector3d(0.1, -0.2, 0.01 * k);
    in.anchor_world = Vector3d(0.001 * k, 0.0, 0.0);
    if (k == 30) in.anchor_frame = -1;  // rejected: both hold their last estimate
    if (k == 31) in.anchor_frame = sole;
    const CentroidalState& a =
        old_api.update(in.joints, in.imu_orientation, in.gyro, in.anchor_frame, in.anchor_world);
    const robot::StateEstimatorOutput& b = new_api.update(in);
    EXPECT_EQ(old_api.ok(), new_api.ok()) << k;
    EXPECT_EQ(old_api.ok(), k != 30) << k;
    EXPECT_EQ(old_api.output().status, b.status) << k;
    expect_same(a, b.state, k);
  }
  EXPECT_EQ(scope.count(), 0u);
}

// solution() is result(); the validator's old result name is its new one.
TEST(DeprecatedNames, WrenchSolutionAndSensorCheck) {
  contact::ContactWrenchSolver solver;
  EXPECT_EQ(&solver.solution(), &solver.result());
  HalLayout layout;
  layout.num_joints = 2;
  layout.num_limbs = 2;
  SensorValidator validator(layout);
  SensorReadings r(layout);
  r.stamp = 1.0;
  const SensorCheck c = validator.check(r);
  EXPECT_TRUE(c.ok()) << c.message();
}

}  // namespace
}  // namespace mcpc

#pragma GCC diagnostic pop
