// The pipeline's less travelled paths (controller.hpp): re-tuning the mass, the moment point of
// the distribution, the integral term's clamp, solver iteration limits, non-finite limb poses,
// reset() and the roll-back of a non-finite cycle; and allocation on every path.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "common/alloc_counter.hpp"
#include "common/keep_max.hpp"
#include "controller/bench_scenes.hpp"

using mcpc::CentroidalState;
using mcpc::Controller;
using mcpc::ControllerInput;
using mcpc::ControllerOutput;
using mcpc::ControllerParams;
using mcpc::ControllerStatus;
using mcpc::Vector3d;
using mcpc::Vector6d;
using mcpc::contact::WrenchStatus;

namespace {

constexpr double kMass = 105.0;  // CentroidalPlannerParams default [kg]

// CoM reference swaying 2 cm sideways at 0.5 Hz over the support centre.
class Sway final : public mcpc::CentroidalReferenceSource {
 public:
  explicit Sway(const Vector3d& centre) : centre_(centre) {}
  mcpc::CentroidalReference reference(double t) const noexcept override {
    mcpc::CentroidalReference r;
    r.com = centre_ + Vector3d(0.0, 0.02 * std::sin(M_PI * t), 0.0);
    return r;
  }

 private:
  Vector3d centre_;
};

CentroidalState at(const Vector3d& com) {
  return CentroidalState::from_euler(com, Vector3d::Zero(), Vector3d::Zero(), Vector3d::Zero());
}

ControllerInput input_for(const mcpc::contact::ContactSet& set, const CentroidalState& actual) {
  ControllerInput in;
  in.actual = actual;
  in.contacts = &set;
  for (int l = 0; l < mcpc::kNumStandardLimbs; ++l) {
    if (const auto* c = set.find(l)) {
      in.limbs[static_cast<std::size_t>(l)].desired_position = c->position();
      in.limbs[static_cast<std::size_t>(l)].desired_rotation = c->rotation();
    }
  }
  return in;
}

// Sum of the limb wrenches w_i^d (moments about p^d) as a resultant about `point`.
Vector6d limb_sum_about(const ControllerOutput& o, const ControllerInput& in,
                        const Vector3d& point) {
  Vector6d sum = Vector6d::Zero();
  for (int l = 0; l < mcpc::kNumStandardLimbs; ++l) {
    const auto& lo = o.limbs[static_cast<std::size_t>(l)];
    if (!lo.in_contact) continue;
    const Vector3d p = in.limbs[static_cast<std::size_t>(l)].desired_position;
    sum.head<3>() += lo.desired_wrench_world.head<3>();
    sum.tail<3>() +=
        lo.desired_wrench_world.tail<3>() + (p - point).cross(lo.desired_wrench_world.head<3>());
  }
  return sum;
}

const Vector3d kCentre(0.02, 0.0, 0.95);  // support centre of test::standing(), CoM height

}  // namespace

// set_mass() must re-tune the planner and the gravity terms m g of eq. (9)-(13) (the projection
// adds m g to the plan, the distribution to w-bar^d): afterwards the controller is one built for
// the new mass, to the last bit, since the same numbers go through the same operations.
TEST(Controller, SetMassBehavesAsAControllerBuiltForThatMass) {
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::standing(5.0), 0.0, set);
  ControllerParams heavy;
  heavy.planner.mass = 130.0;
  Controller retuned, built(heavy);
  retuned.set_mass(heavy.planner.mass);
  EXPECT_EQ(retuned.params().planner.mass, heavy.planner.mass);
  const Sway ref(kCentre);
  ControllerInput in = input_for(set, at(kCentre));
  retuned.reset(at(kCentre));
  built.reset(at(kCentre));
  for (int k = 0; k < 500; ++k) {
    const ControllerOutput& a = retuned.update(in, ref);
    const ControllerOutput& b = built.update(in, ref);
    ASSERT_EQ(a.status, ControllerStatus::kOk) << a.message;
    ASSERT_EQ(a.desired.com, b.desired.com) << k;
    ASSERT_EQ(a.distributed_wrench, b.distributed_wrench) << k;
    for (int l = 0; l < 2; ++l) {
      ASSERT_EQ(a.limbs[static_cast<std::size_t>(l)].desired_wrench_world,
                b.limbs[static_cast<std::size_t>(l)].desired_wrench_world)
          << k;
    }
    // The feet carry the new weight: sum f_z = m (g + c-dot-dot^d_z) + the feedback force.
    const double fz = limb_sum_about(a, in, in.actual.com)(2);
    EXPECT_NEAR(fz,
                130.0 * (mcpc::kGravity + a.desired_com_acceleration.z()) + a.feedback_wrench(2),
                1e-6 * 130.0 * mcpc::kGravity)
        << k;
    in.actual = a.desired;
  }
  EXPECT_THROW(retuned.set_mass(-1.0), std::invalid_argument);
}

// r^d integrates the projected acceleration over each period as the planner integrates its
// constant-jerk step: p += v dt + (a / 3 + a1 / 6) dt^2, v += (a + a1) / 2 dt (the acceleration
// linear from a to a1). Each cycle the plan starts from r^d, so when the projection reproduces the
// plan (a feasible CoM step inside the support), r^d after the cycle is r^p after it, up to the
// regularization's bias on the acceleration (eps g = 1e-5 m/s^2: 1e-5 dt^2 / 2 = 2e-11 m per
// cycle, 2e-8 m/s). Integrating with a constant acceleration instead (p += v dt + a dt^2 / 2)
// would be off by the jerk times dt^3 / 6 = 1.3e-9 m per m/s^3 of jerk.
TEST(Controller, DesiredStateIsThePlanWhenTheProjectionChangesNothing) {
  class Step final : public mcpc::CentroidalReferenceSource {
   public:
    mcpc::CentroidalReference reference(double t) const noexcept override {
      mcpc::CentroidalReference r;
      r.com = kCentre + Vector3d(t > 0.5 ? 0.03 : 0.0, t > 0.8 ? -0.02 : 0.0, 0.0);
      return r;
    }
  } step;
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::standing(3.0), 0.0, set);
  Controller c;
  c.reset(at(kCentre));
  ControllerInput in = input_for(set, at(kCentre));
  const double dt = c.params().planner.control_dt;
  double largest_jerk = 0.0;
  Vector3d previous_acc = Vector3d::Zero();
  for (int k = 0; k < 1000; ++k) {
    const ControllerOutput& o = c.update(in, step);
    ASSERT_EQ(o.status, ControllerStatus::kOk) << o.message;
    EXPECT_LT((o.desired.com - o.planned.com).norm(), 1e-10) << k;
    EXPECT_LT((o.desired.com_velocity - o.planned.com_vel).norm(), 1e-7) << k;
    mcpc::test::keep_max(largest_jerk, (o.planned.com_acc - previous_acc).norm() / dt);
    previous_acc = o.planned.com_acc;
    in.actual = o.desired;
  }
  // The plan does jerk enough for the integration rule to show (> 10 x the bound).
  EXPECT_GT(largest_jerk * dt * dt * dt / 6.0, 1e-9);
}

// The moment point of the distribution (eq. 13): c^a (the paper's choice) or c^d. With the robot
// 1 cm off its desired CoM the two differ by (c^a - c^d) x f ~ 10 N m. A feasible w-bar^d is
// reproduced about the chosen point up to the regularization's bias (eps m g = 1e-3 N, N m).
TEST(Controller, DistributionIsAboutTheChosenMomentPoint) {
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::standing(2.0), 0.0, set);
  const Vector3d offset(0.01, -0.006, 0.004);
  for (const bool about_actual : {true, false}) {
    ControllerParams p;
    p.distribute_about_actual_com = about_actual;
    Controller c(p);
    c.reset(at(kCentre));
    const ControllerInput in = input_for(set, at(kCentre + offset));
    const Sway ref(kCentre);
    for (int k = 0; k < 50; ++k) {
      const ControllerOutput& o = c.update(in, ref);
      ASSERT_EQ(o.status, ControllerStatus::kOk) << o.message;
      const Vector3d point = about_actual ? in.actual.com : o.desired.com;
      EXPECT_EQ(c.distribution().moment_point, point);
      Vector6d expected = o.desired_wrench;
      expected(2) += kMass * mcpc::kGravity;
      EXPECT_LT((limb_sum_about(o, in, point) - expected).norm(), 1e-6 * kMass * mcpc::kGravity)
          << "about_actual " << about_actual << " k " << k;
      // About the other point the same limb wrenches miss w-bar^d's moment by d x f.
      const Vector3d other = about_actual ? o.desired.com : in.actual.com;
      EXPECT_GT((limb_sum_about(o, in, other) - expected).tail<3>().norm(), 1.0);
    }
  }
}

// The CoM integral term K_I int (c^d - c^a) dt is clamped per axis to com_integral_limit: with
// the robot held 1 cm off r^d it grows by K_I e dt = 0.04 N per cycle and must stop at 50 N
// (after 1250 cycles), while the PD part of eq. (11) stays K_P e.
TEST(Controller, IntegralTermIsClampedAtItsLimit) {
  ControllerParams p;
  p.com_integral_gain = Vector3d::Constant(2000.0);
  p.com_integral_limit = 50.0;
  Controller c(p);
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::standing(10.0), 0.0, set);
  c.reset(at(kCentre));
  const ControllerInput in = input_for(set, at(kCentre + Vector3d(0.01, 0.0, 0.0)));
  const Sway still(kCentre);  // sways in y only: x stays at the centre
  Vector3d integral = Vector3d::Zero();
  const double dt = p.planner.control_dt;
  for (int k = 0; k < 2000; ++k) {
    const ControllerOutput& o = c.update(in, still);
    ASSERT_EQ(o.status, ControllerStatus::kOk) << o.message;
    const Vector3d e = o.desired.com - in.actual.com;
    integral = (integral + p.com_integral_gain.cwiseProduct(e) * dt)
                   .cwiseMax(-p.com_integral_limit)
                   .cwiseMin(p.com_integral_limit);
    const Vector3d pd =
        p.feedback.kp.head<3>().cwiseProduct(e) +
        p.feedback.kd.head<3>().cwiseProduct(o.desired.com_velocity - in.actual.com_velocity);
    ASSERT_LT((o.feedback_wrench.head<3>() - pd - integral).norm(), 1e-9) << k;
  }
  EXPECT_EQ(integral.x(), -p.com_integral_limit);  // saturated, and the output followed it
}

// A solver at its iteration cap (projection or distribution.max_iterations = 1 on two feet, 32
// generators, unregularized: one Lawson-Hanson step) gives kIterationLimit: the cycle runs with
// the best feasible wrench found, and is kDegraded with the stage named, never kOk. The
// projection check on the residual is off here so that the iteration limit is what the message
// names. (With eps > 0 the regularized solver certifies its first Newton step: no cap is hit.)
TEST(Controller, SolverIterationLimitIsDegradedAndNamesTheStage) {
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::standing(2.0), 0.0, set);
  const Sway ref(kCentre);
  for (const bool projection : {true, false}) {
    ControllerParams p;
    p.max_projection_residual = 1.0;
    mcpc::contact::ContactWrenchSolverParams& capped = projection ? p.projection : p.distribution;
    capped.max_iterations = 1;
    capped.regularization = 0.0;
    Controller c(p);
    c.reset(at(kCentre));
    const ControllerInput in = input_for(set, at(kCentre));
    const ControllerOutput& o = c.update(in, ref);
    EXPECT_EQ(o.status, ControllerStatus::kDegraded) << o.message;
    EXPECT_EQ(projection ? o.projection_status : o.distribution_status,
              WrenchStatus::kIterationLimit);
    EXPECT_NE(std::string(o.message).find(projection ? "projection" : "distribution"),
              std::string::npos)
        << o.message;
    EXPECT_NE(std::string(o.message).find("iteration limit"), std::string::npos) << o.message;
    // What is used is feasible: lambda >= 0.
    const auto& sol = projection ? c.projection() : c.distribution();
    EXPECT_GE(sol.lambda.head(sol.num_columns).minCoeff(), 0.0);
  }
}

// A non-finite desired limb pose (position or rotation) is invalid input naming the limb: nothing
// advances and the last output is held. (Without the check the NaN reached the damping control,
// which held its state, and the cycle was only "degraded".)
TEST(Controller, NonFiniteDesiredLimbPoseIsInvalidInput) {
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::three_phases(), 3.0, set);  // two feet + left hand
  const Sway ref(kCentre);
  Controller c;
  c.reset(at(kCentre));
  const ControllerInput in = input_for(set, at(kCentre));
  const ControllerOutput first = c.update(in, ref);
  ASSERT_EQ(first.status, ControllerStatus::kOk) << first.message;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const bool position : {true, false}) {
    ControllerInput bad = in;
    if (position) {
      bad.limbs[2].desired_position.y() = nan;
    } else {
      bad.limbs[2].desired_rotation(1, 2) = nan;
    }
    const ControllerOutput& o = c.update(bad, ref);
    EXPECT_EQ(o.status, ControllerStatus::kInvalidInput);
    EXPECT_STREQ(o.message, "input.limbs[2] desired pose is not finite");
    EXPECT_EQ(o.time, first.time);
    EXPECT_EQ(o.desired.com, first.desired.com);
  }
  EXPECT_EQ(c.update(in, ref).status, ControllerStatus::kOk);
}

// reset() starts over: the limb displacements of the damping control (eq. 16) go back to zero,
// so a controller reset after running under a wrench error behaves as a new one.
TEST(Controller, ResetStartsTheDampingControlOver) {
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::standing(5.0), 0.0, set);
  const Sway ref(kCentre);
  Controller used, fresh;
  used.reset(at(kCentre));
  ControllerInput pushed = input_for(set, at(kCentre));
  pushed.limbs[0].measured_wrench << 40.0, -20.0, 700.0, 5.0, -3.0, 0.0;  // 200 N too much
  for (int k = 0; k < 500; ++k)
    used.update(pushed, ref);
  ASSERT_GT((used.output().limbs[0].compliance_position - pushed.limbs[0].desired_position).norm(),
            1e-3);  // displaced by the error: K_f/K_d 1e-4 x ~200 N x 1 s
  ASSERT_TRUE(used.reset(at(kCentre)));
  fresh.reset(at(kCentre));
  const ControllerInput in = input_for(set, at(kCentre));
  for (int k = 0; k < 20; ++k) {
    const ControllerOutput& a = used.update(in, ref);
    const ControllerOutput& b = fresh.update(in, ref);
    for (int l = 0; l < 2; ++l) {
      ASSERT_EQ(a.limbs[static_cast<std::size_t>(l)].compliance_position,
                b.limbs[static_cast<std::size_t>(l)].compliance_position)
          << k;
    }
  }
}

// A cycle whose result would not be finite is rolled back: r^d, the limb displacements and the
// CoM integral term are as before it. An Euler rate of 1e308 rad/s times the ladder's K_DA = 333
// overflows the feedback moment to inf, after the integral had been updated in that cycle (the
// robot is held 1 cm off r^d: K_I e dt = 0.04 N per cycle). The integral force, read from the
// feedback wrench minus its PD part, must go on from where it was before that cycle.
TEST(Controller, RolledBackCycleRestoresTheIntegralTerm) {
  ControllerParams p;
  p.feedback = mcpc::CentroidalFeedbackParams::ladder();
  p.com_integral_gain = Vector3d::Constant(2000.0);
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::standing(5.0), 0.0, set);
  const Sway ref(kCentre);
  Controller c(p);
  c.reset(at(kCentre));
  const ControllerInput in = input_for(set, at(kCentre + Vector3d(0.01, 0.0, 0.0)));
  const double dt = p.planner.control_dt;
  auto integral_of = [&](const ControllerOutput& o) {
    const Vector3d pd =
        p.feedback.kp.head<3>().cwiseProduct(o.desired.com - in.actual.com) +
        p.feedback.kd.head<3>().cwiseProduct(o.desired.com_velocity - in.actual.com_velocity);
    return Vector3d(o.feedback_wrench.head<3>() - pd);
  };
  for (int k = 0; k < 10; ++k)
    ASSERT_EQ(c.update(in, ref).status, ControllerStatus::kOk);
  const Vector3d before = integral_of(c.output());
  EXPECT_NEAR(before.x(), 10 * 2000.0 * -0.01 * dt, 1e-9);
  ControllerInput bad = in;
  bad.actual.euler_rate.x() = 1e308;
  const ControllerOutput& o = c.update(bad, ref);
  ASSERT_EQ(o.status, ControllerStatus::kDegraded);
  EXPECT_NE(std::string(o.message).find("non-finite result"), std::string::npos) << o.message;
  const ControllerOutput& next = c.update(in, ref);
  ASSERT_EQ(next.status, ControllerStatus::kOk) << next.message;
  const Vector3d expected =
      before + p.com_integral_gain.cwiseProduct(next.desired.com - in.actual.com) * dt;
  EXPECT_LT((integral_of(next) - expected).norm(), 1e-9);
}

// update() allocates nothing on any path: the first cycle after reset() (it pulls the whole
// horizon), kOk, kDegraded (an iteration limit, an empty contact set, a rolled-back cycle) and
// kInvalidInput.
TEST(Controller, UpdateAllocatesNothingOnAnyPath) {
  ControllerParams p;
  p.feedback = mcpc::CentroidalFeedbackParams::ladder();
  p.distribution.max_iterations = 1;
  p.distribution.regularization = 0.0;
  Controller limited(p);
  p.distribution = mcpc::contact::ContactWrenchSolverParams{};
  Controller normal(p);
  mcpc::contact::ContactSet set(8), none(8);
  mcpc::test::contacts_at(mcpc::test::standing(5.0), 0.0, set);
  const Sway ref(kCentre);
  const ControllerInput in = input_for(set, at(kCentre));
  ControllerInput empty = input_for(none, at(kCentre));
  ControllerInput nan = in;
  nan.actual.com.x() = std::numeric_limits<double>::quiet_NaN();
  ControllerInput overflow = in;
  overflow.actual.euler_rate.x() = 1e308;
  int statuses[4] = {0, 0, 0, 0};
  mcpc::test::AllocationScope scope;
  normal.reset(at(kCentre));
  limited.reset(at(kCentre));
  for (int k = 0; k < 20; ++k) {
    ++statuses[static_cast<int>(normal.update(in, ref).status)];
    ++statuses[static_cast<int>(limited.update(in, ref).status)];
    ++statuses[static_cast<int>(normal.update(empty, ref).status)];
    ++statuses[static_cast<int>(normal.update(nan, ref).status)];
    ++statuses[static_cast<int>(normal.update(overflow, ref).status)];
    normal.reset(at(kCentre));   // and the first cycle after reset() again
    limited.reset(at(kCentre));  // a cold start: a warm one converges within the cap
  }
  const std::size_t allocations = scope.count();
  EXPECT_EQ(allocations, 0u);
  EXPECT_EQ(statuses[static_cast<int>(ControllerStatus::kOk)], 20);
  EXPECT_EQ(statuses[static_cast<int>(ControllerStatus::kDegraded)], 60);
  EXPECT_EQ(statuses[static_cast<int>(ControllerStatus::kInvalidInput)], 20);
}
