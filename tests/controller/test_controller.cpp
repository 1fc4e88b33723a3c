// Unit tests of the pipeline (controller.hpp): data flow, statuses, allocation, timing guard.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "common/alloc_counter.hpp"
#include "common/keep_max.hpp"
#include "contact/paper_contact_sets.hpp"
#include "controller/bench_scenes.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/math/stats.hpp"

using mcpc::CentroidalState;
using mcpc::Controller;
using mcpc::ControllerInput;
using mcpc::ControllerOutput;
using mcpc::ControllerParams;
using mcpc::ControllerStatus;
using mcpc::Matrix3d;
using mcpc::Vector3d;
using mcpc::Vector6d;
namespace scenes = mcpc::contact::scenes;

namespace {

class ConstantReference final : public mcpc::CentroidalReferenceSource {
 public:
  explicit ConstantReference(const Vector3d& com) : com_(com) {}
  mcpc::CentroidalReference reference(double) const noexcept override {
    mcpc::CentroidalReference r;
    r.com = com_;
    return r;
  }

 private:
  Vector3d com_;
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

}  // namespace

TEST(Controller, RequiresResetAndRejectsInvalidInput) {
  Controller c;
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::standing(2.0), 0.0, set);
  const Vector3d com(0.02, 0.0, 0.95);
  const ConstantReference ref(com);
  ControllerInput in = input_for(set, at(com));
  EXPECT_EQ(c.update(in, ref).status, ControllerStatus::kNotInitialized);
  c.reset(at(com));
  const ControllerOutput first = c.update(in, ref);
  ASSERT_EQ(first.status, ControllerStatus::kOk) << first.message;

  ControllerInput bad = in;
  bad.actual.com.x() = std::numeric_limits<double>::quiet_NaN();
  const ControllerOutput& held = c.update(bad, ref);
  EXPECT_EQ(held.status, ControllerStatus::kInvalidInput);
  EXPECT_NE(std::string(held.message).find("actual"), std::string::npos) << held.message;
  EXPECT_EQ(held.time, first.time) << "nothing may advance on invalid input";
  EXPECT_EQ(held.desired.com, first.desired.com);

  bad = in;
  bad.limbs[1].measured_wrench(3) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(c.update(bad, ref).status, ControllerStatus::kInvalidInput);
  bad = in;
  bad.contacts = nullptr;
  EXPECT_EQ(c.update(bad, ref).status, ControllerStatus::kInvalidInput);
  EXPECT_EQ(c.update(in, ref).status, ControllerStatus::kOk);
}

// The projection and the distribution share a parameter type: the message says which one.
TEST(Controller, SolverParameterErrorsNameTheSolver) {
  ControllerParams p;
  p.distribution.max_contacts = std::numeric_limits<int>::max();
  try {
    Controller c(p);
    FAIL() << "max_contacts = INT_MAX accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ControllerParams.distribution: "
                                         "ContactWrenchSolverParams.max_contacts = 2147483647: "),
              std::string::npos)
        << e.what();
  }
}

TEST(Controller, RejectsInvalidParamsNamingTheField) {
  ControllerParams p;
  p.planner.mass = 0.0;
  EXPECT_THROW(Controller{p}, std::invalid_argument);
  p = {};
  p.feedback.kp(0) = -1.0;
  try {
    Controller c(p);
    FAIL() << "negative K_P accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("kp"), std::string::npos) << e.what();
  }
}

// Standing still over the support: the plan is feasible, so the projection changes nothing,
// r^d follows r^p, and the limb wrenches add up to the distributed resultant.
TEST(Controller, FeasiblePlanPassesThroughAndLimbWrenchesAddUp) {
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::three_phases(), 3.0, set);  // two feet + hand
  ASSERT_EQ(set.size(), 3);
  const Vector3d com(0.02, 0.0, 0.95);
  const ConstantReference ref(com);
  Controller c;
  c.reset(at(com));
  const ControllerInput in = input_for(set, at(com));
  for (int k = 0; k < 50; ++k) {
    const ControllerOutput& o = c.update(in, ref);
    ASSERT_EQ(o.status, ControllerStatus::kOk) << o.message;
    // A feasible wrench is reproduced up to the bias of the regularization eps ||lambda||^2
    // (eps = 1e-6): O(eps) relative to m g.
    EXPECT_LT((o.projected_wrench - o.planned_wrench).norm(), 1e-6 * 105.0 * mcpc::kGravity) << k;
    EXPECT_LT((o.desired.com - o.planned.com).norm(), 1e-9) << k;
    Vector6d sum = Vector6d::Zero();  // about the actual CoM
    for (int l = 0; l < mcpc::kNumStandardLimbs; ++l) {
      const auto& lo = o.limbs[static_cast<std::size_t>(l)];
      EXPECT_EQ(lo.in_contact, set.find(l) != nullptr);
      if (!lo.in_contact) continue;
      const Vector3d p = in.limbs[static_cast<std::size_t>(l)].desired_position;
      sum.head<3>() += lo.desired_wrench_world.head<3>();
      sum.tail<3>() += lo.desired_wrench_world.tail<3>() +
                       (p - in.actual.com).cross(lo.desired_wrench_world.head<3>());
    }
    Vector6d expected = o.distributed_wrench;
    expected(2) += 105.0 * mcpc::kGravity;
    EXPECT_LT((sum - expected).norm(), 1e-9 * expected.norm()) << k;
  }
}

// Two feet standing still on a high-friction floor: the wrench is feasible, so the projection
// reproduces it up to the regularization's bias, whatever mu. With unit ridges lambda grew with
// sqrt(1 + mu^2) and the regularization eps ||lambda||^2 with mu^2: at mu = 1000 r^d sank 13.5 cm
// in 2 s, at 1e4 10.9 m, at 1e6 it fell freely, all with a "converged" projection.
TEST(Controller, HighFrictionStandingStillStaysStill) {
  for (const double mu : {0.6, 10.0, 1e3, 1e4, 1e6}) {
    mcpc::motion::ContactSequence seq;
    auto left = mcpc::test::sole(0.1), right = mcpc::test::sole(-0.1);
    left.friction = right.friction = mu;
    seq.add_contact_phase(mcpc::Limb::kLeftFoot, 0.0, 10.0, left);
    seq.add_contact_phase(mcpc::Limb::kRightFoot, 0.0, 10.0, right);
    const auto m = mcpc::test::make_motion("high_friction", seq);
    mcpc::contact::ContactSet set(8);
    mcpc::test::contacts_at(m, 0.0, set);
    const Vector3d com(0.02, 0.0, 0.95);
    const ConstantReference ref(com);
    Controller c;
    c.reset(at(com));
    ControllerInput in = input_for(set, at(com));
    double worst_residual = 0.0, worst_drift = 0.0;
    for (int k = 0; k < 1000; ++k) {  // 2 s
      const ControllerOutput& o = c.update(in, ref);
      ASSERT_EQ(o.status, ControllerStatus::kOk) << "mu = " << mu << ": " << o.message;
      mcpc::test::keep_max(worst_residual, c.projection().residual.norm());
      mcpc::test::keep_max(worst_drift, (o.desired.com - com).norm());
      in.actual = o.desired;
    }
    // Feasible wrench, ridges with unit normal components: the regularized fit misses m g by
    // at most eps m g / (eps + n) < eps m g (n >= 1 ridges share the load; eps = 1e-6).
    EXPECT_LT(worst_residual, 1e-6 * 105.0 * mcpc::kGravity) << "mu = " << mu;
    // That force error, 1e-5 m/s^2 at most, moves r^d by less than 1e-5 * (2 s)^2 / 2 = 2e-5 m.
    EXPECT_LT(worst_drift, 2e-5) << "mu = " << mu;
  }
}

// References the contacts cannot support: a CoM reference 0.2 m ahead of the support centre
// (the soles end 0.12 m ahead of it), and a 40 ms fx = 1e4 N wrench pulse (friction allows
// 0.6 m g = 620 N). Integrating the projected wrench put r^d at (71, 0, 36) m and 175 m away
// after 10 s, every cycle kOk. The cycle must say so, and r^d must stay near the contacts.
TEST(Controller, InfeasibleReferenceIsReportedAndRDoesNotRunAway) {
  class Infeasible final : public mcpc::CentroidalReferenceSource {
   public:
    Infeasible(const Vector3d& com, double fx) : com_(com), fx_(fx) {}
    mcpc::CentroidalReference reference(double t) const noexcept override {
      mcpc::CentroidalReference r;
      r.com = com_;
      if (t >= 1.0 && t < 1.04) r.wrench(0) = fx_;
      return r;
    }

   private:
    Vector3d com_;
    double fx_;
  };
  const Vector3d centre(0.02, 0.0, 0.95);
  const Infeasible step(centre + Vector3d(0.2, 0.0, 0.0), 0.0), pulse(centre, 1e4);
  for (const Infeasible* ref : {&step, &pulse}) {
    mcpc::contact::ContactSet set(8);
    mcpc::test::contacts_at(mcpc::test::standing(20.0), 0.0, set);
    Controller c;
    c.reset(at(centre));
    ControllerInput in = input_for(set, at(centre));
    int degraded = 0;
    double farthest = 0.0;
    for (int k = 0; k < 5000; ++k) {  // 10 s, the robot tracking r^d exactly
      const ControllerOutput& o = c.update(in, *ref);
      ASSERT_NE(o.status, ControllerStatus::kInvalidInput) << o.message;
      if (o.status == ControllerStatus::kDegraded) {
        ++degraded;
        EXPECT_NE(std::string(o.message).find("cannot produce"), std::string::npos) << o.message;
        // Held at rest, not integrating a wrench the contacts cannot explain.
        EXPECT_EQ(o.desired.com_velocity.norm(), 0.0);
      } else {
        EXPECT_LE(c.projection().relative_residual, c.params().max_projection_residual);
      }
      mcpc::test::keep_max(farthest, (o.desired.com - centre).norm());
      in.actual = o.desired;
    }
    EXPECT_GT(degraded, 0);
    // A CoM more than a leg length (1 m) from the feet is not a state a humanoid can be in.
    EXPECT_LT(farthest, 1.0);
  }
}

namespace {
bool output_finite(const ControllerOutput& o) {
  bool ok = o.desired.all_finite() && o.planned_wrench.allFinite() &&
            o.projected_wrench.allFinite() && o.feedback_wrench.allFinite() &&
            o.desired_wrench.allFinite() && o.distributed_wrench.allFinite();
  for (const auto& l : o.limbs) {
    ok = ok && l.compliance_position.allFinite() && l.compliance_rotation.allFinite() &&
         l.desired_wrench_world.allFinite() && l.desired_wrench_local.allFinite();
  }
  return ok;
}
}  // namespace

// Finite matrices that are not rotations: a desired limb rotation of 1e300 I gave kOk with a -inf
// compliance position and a NaN rotation (and a NaN damping state until reset()); an actual
// rotation of 0 gave NaN wrenches. They are invalid input naming the field, nothing advances,
// and the next valid cycle is as if they had never come.
TEST(Controller, MatricesThatAreNotRotationsAreInvalidInput) {
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::standing(2.0), 0.0, set);
  const Vector3d com(0.02, 0.0, 0.95);
  const ConstantReference ref(com);
  Controller c, twin;
  c.reset(at(com));
  twin.reset(at(com));
  const ControllerInput in = input_for(set, at(com));
  c.update(in, ref);
  twin.update(in, ref);
  mcpc::Matrix3d reflection = mcpc::Matrix3d::Identity();
  reflection(2, 2) = -1.0;
  const mcpc::Matrix3d bad[] = {1e300 * mcpc::Matrix3d::Identity(), mcpc::Matrix3d::Zero(),
                                2.0 * mcpc::Matrix3d::Identity(), reflection};
  for (const auto& r : bad) {
    ControllerInput limb = in;
    limb.limbs[1].desired_rotation = r;
    const ControllerOutput& o1 = c.update(limb, ref);
    EXPECT_EQ(o1.status, ControllerStatus::kInvalidInput);
    EXPECT_NE(std::string(o1.message).find("limbs[1].desired_rotation"), std::string::npos)
        << o1.message;
    ControllerInput actual = in;
    actual.actual.rotation = r;
    const ControllerOutput& o2 = c.update(actual, ref);
    EXPECT_EQ(o2.status, ControllerStatus::kInvalidInput);
    EXPECT_NE(std::string(o2.message).find("actual.rotation"), std::string::npos) << o2.message;
    EXPECT_TRUE(output_finite(o2));
  }
  for (int k = 0; k < 10; ++k) {
    const ControllerOutput& o = c.update(in, ref);
    const ControllerOutput& t = twin.update(in, ref);
    ASSERT_EQ(o.status, ControllerStatus::kOk) << o.message;
    EXPECT_EQ(o.desired.com, t.desired.com);
    for (int l = 0; l < 2; ++l) {
      EXPECT_EQ(o.limbs[static_cast<std::size_t>(l)].compliance_position,
                t.limbs[static_cast<std::size_t>(l)].compliance_position);
    }
  }
}

// A finite but absurd r^a (CoM velocity 1e300 m/s) overflowed the feedback and the distribution
// into a NaN compliance rotation, reported as kOk. Whatever the stages make of it, no output is
// non-finite, the cycle is not kOk, and no state is poisoned: later valid cycles are kOk and
// finite.
TEST(Controller, OverflowingInputNeverGivesANonFiniteOutputOrState) {
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::standing(2.0), 0.0, set);
  const Vector3d com(0.02, 0.0, 0.95);
  const ConstantReference ref(com);
  for (const double v : {1e300, -1e300, 1e200, 1e160}) {
    Controller c;
    c.reset(at(com));
    const ControllerInput in = input_for(set, at(com));
    c.update(in, ref);
    ControllerInput bad = in;
    bad.actual.com_velocity.x() = v;
    const ControllerOutput& o = c.update(bad, ref);
    EXPECT_NE(o.status, ControllerStatus::kOk) << "v = " << v;
    EXPECT_TRUE(output_finite(o)) << "v = " << v << ": " << o.message;
    for (int k = 0; k < 10; ++k) {
      const ControllerOutput& g = c.update(in, ref);
      EXPECT_EQ(g.status, ControllerStatus::kOk) << "v = " << v << ": " << g.message;
      EXPECT_TRUE(output_finite(g)) << "v = " << v;
    }
  }
}

// Issue 15 item 9, end to end: a finite reference of 1e300 (CoM or wrench) reached the NNLS
// with the scale failures of that item, and r^d fell 19.6 m in 2 s with kOk. With references of
// that size (their squares overflow, or nearly) r^d must stay with the contacts, and a cycle that
// cannot follow them must say so. (Not covered: an upward wrench reference the contacts can
// produce, e.g. fz = 1e20 N, which the cones do not bound: open, see docs/controller.md.)
TEST(Controller, HugeFiniteReferenceNeitherDropsRdNorSaysOk) {
  class Huge final : public mcpc::CentroidalReferenceSource {
   public:
    Huge(int kind, double v) : kind_(kind), v_(v) {}
    mcpc::CentroidalReference reference(double t) const noexcept override {
      mcpc::CentroidalReference r;
      r.com = Vector3d(0.02, 0.0, 0.95);
      if (t >= 0.5) {
        if (kind_ == 0) r.com.x() = v_;
        if (kind_ == 1) r.com.z() = v_;
        if (kind_ == 2) r.wrench(2) = v_;
        if (kind_ == 3) r.wrench(3) = v_;
      }
      return r;
    }

   private:
    int kind_;
    double v_;
  };
  const Vector3d centre(0.02, 0.0, 0.95);
  for (int kind = 0; kind < 4; ++kind) {
    for (const double v : {1e300, -1e300, 1e154, -1e154}) {
      SCOPED_TRACE(testing::Message() << "kind " << kind << " value " << v);
      mcpc::contact::ContactSet set(8);
      mcpc::test::contacts_at(mcpc::test::standing(20.0), 0.0, set);
      Controller c;
      c.reset(at(centre));
      ControllerInput in = input_for(set, at(centre));
      const Huge ref(kind, v);
      int ok_while_huge = 0;
      double farthest = 0.0;
      for (int k = 0; k < 1000; ++k) {  // 2 s, the robot tracking r^d exactly
        const ControllerOutput& o = c.update(in, ref);
        ASSERT_TRUE(output_finite(o)) << o.message;
        // The first 0.5 s the horizon (2 s) already sees the huge samples: not one cycle from
        // then on may claim kOk while r^d leaves the contacts.
        mcpc::test::keep_max(farthest, (o.desired.com - centre).norm());
        if (o.status == ControllerStatus::kOk && farthest > 1.0) ++ok_while_huge;
        if (o.desired.all_finite()) in.actual = o.desired;
      }
      EXPECT_EQ(ok_while_huge, 0);
      // A CoM more than a leg length (1 m) from the feet is not a state a humanoid can be in.
      EXPECT_LT(farthest, 1.0);
    }
  }
}

// Issue 30, item 4: kOk promises that r^a is within max_com_divergence (0.2 m) of c^d and
// max_attitude_divergence (0.3 rad) of R^d. An estimate off by more along any axis is kDegraded
// with its own message (every stage ran: the outputs are finite); just inside both bounds is kOk.
TEST(Controller, AnEstimateOffTheDesiredStateIsNotOk) {
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::standing(2.0), 0.0, set);
  const Vector3d com(0.02, 0.0, 0.95);
  const ConstantReference ref(com);
  const ControllerParams p;
  for (int axis = 0; axis < 6; ++axis) {
    for (const double sign : {1.0, -1.0}) {
      for (const double f : {0.95, 1.05}) {
        Controller c(p);
        c.reset(at(com));
        CentroidalState actual = at(com);
        if (axis < 3) {
          actual.com(axis) += sign * f * p.max_com_divergence;
        } else {
          const Matrix3d r =
              mcpc::so3::exp(sign * f * p.max_attitude_divergence * Vector3d::Unit(axis - 3));
          actual = CentroidalState::from_rotation(com, Vector3d::Zero(), r, Vector3d::Zero());
        }
        const ControllerOutput& o = c.update(input_for(set, actual), ref);
        SCOPED_TRACE(testing::Message()
                     << "axis " << axis << " x" << sign * f << ": " << o.message);
        EXPECT_TRUE(output_finite(o));
        if (f < 1.0) {
          EXPECT_EQ(o.status, ControllerStatus::kOk);
        } else {
          EXPECT_EQ(o.status, ControllerStatus::kDegraded);
          EXPECT_NE(std::string(o.message).find("diverges"), std::string::npos);
          EXPECT_NE(std::string(o.message).find(axis < 3 ? "max_com_divergence"
                                                         : "max_attitude_divergence"),
                    std::string::npos);
        }
      }
    }
  }
  ControllerParams bad;
  bad.max_com_divergence = 0.0;
  EXPECT_THROW(Controller{bad}, std::invalid_argument);
  bad = ControllerParams{};
  bad.max_attitude_divergence = std::nan("");
  EXPECT_THROW(Controller{bad}, std::invalid_argument);
}

// Issue 30, item 7: a projection the solver cannot certify (WrenchStatus::kInaccurate, here from a
// lateral-force weight of 1e55: BadlyScaledWeightsGiveInaccurate) made a kOk cycle. It is
// kDegraded with its own message; the residual check is off (max_projection_residual = 1) so that
// it is this status and not the infeasible plan (residual 0.6) that the message reports.
TEST(Controller, AnInaccurateProjectionIsNotAnOkCycle) {
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::standing(2.0), 0.0, set);
  const Vector3d com(0.02, 0.0, 0.95);
  const ConstantReference ref(com);
  ControllerParams p;
  p.projection.simd = p.distribution.simd = false;  // the same rounding on every CPU
  p.projection.wrench_weight(1) = 1e55;
  p.max_projection_residual = 1.0;
  Controller c(p);
  c.reset(at(com));
  const ControllerOutput& o = c.update(input_for(set, at(com)), ref);
  ASSERT_EQ(o.projection_status, mcpc::contact::WrenchStatus::kInaccurate);
  EXPECT_EQ(o.status, ControllerStatus::kDegraded);
  EXPECT_NE(std::string(o.message).find("could not certify"), std::string::npos) << o.message;
  EXPECT_TRUE(output_finite(o));
}

// reset() accepted any state: a NaN CoM made every later update kDegraded with a NaN r^d, t0 = NaN
// gave kOk with time NaN, Euler angles of 1e300 beside an identity rotation gave kOk with a 3e300 N
// force, and a CoM velocity of 1e200 m/s (which the planner refuses, issue 30 item 6) was started
// from anyway. A state the controller cannot start from is refused and says why.
TEST(Controller, ResetRefusesAStateItCannotStartFrom) {
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::standing(2.0), 0.0, set);
  const Vector3d com(0.02, 0.0, 0.95);
  const ConstantReference ref(com);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Case {
    CentroidalState state;
    double t0;
    const char* field;
  };
  std::vector<Case> cases;
  cases.push_back({at(com), nan, "t0"});
  cases.push_back({at(com), std::numeric_limits<double>::infinity(), "t0"});
  cases.push_back({at(Vector3d(nan, 0.0, 0.95)), 0.0, "not finite"});
  CentroidalState s = at(com);
  s.euler = Vector3d::Constant(1e300);  // rotation left at identity
  cases.push_back({s, 0.0, "euler"});
  s = at(com);
  s.rotation.setZero();
  cases.push_back({s, 0.0, "rotation"});
  s = at(com);
  s.euler_rate = Vector3d(0.5, 0.0, 0.0);  // angular_velocity left at zero
  cases.push_back({s, 0.0, "angular_velocity"});
  s = at(com);
  s.com_velocity.x() = 1e200;  // finite, and consistent, but beyond the planner's range
  cases.push_back({s, 0.0, "kMaxPlanMagnitude"});
  for (const Case& k : cases) {
    Controller c;
    c.reset(at(com));  // running, then reset with a bad state
    const ControllerInput in = input_for(set, at(com));
    ASSERT_EQ(c.update(in, ref).status, ControllerStatus::kOk);
    EXPECT_FALSE(c.reset(k.state, k.t0)) << k.field;
    const ControllerOutput& o = c.update(in, ref);
    EXPECT_EQ(o.status, ControllerStatus::kNotInitialized) << k.field;
    EXPECT_NE(std::string(o.message).find(k.field), std::string::npos) << o.message;
    EXPECT_TRUE(c.reset(at(com), 1.0));
    const ControllerOutput& g = c.update(in, ref);
    EXPECT_EQ(g.status, ControllerStatus::kOk) << g.message;
    EXPECT_NEAR(g.time, 1.0 + c.params().planner.control_dt, 1e-12);
  }
  // A consistent state from either factory is accepted, far from the origin too.
  Controller c;
  EXPECT_TRUE(c.reset(CentroidalState::from_rotation(
      Vector3d(1e3, -2e3, 1.0), Vector3d(0.1, 0.0, 0.0),
      mcpc::so3::from_euler_zyx(Vector3d(0.1, -0.2, 3.0)), Vector3d(0.0, 0.3, -0.1))));
}

// An empty contact set: nothing can carry the robot. r^d fell freely (0.19 m in 0.2 s) with kOk;
// the motion layer never plans a flight phase, so it is reported and r^d is held.
TEST(Controller, EmptyContactSetIsDegradedAndHoldsTheDesiredState) {
  mcpc::contact::ContactSet none(8);
  const Vector3d com(0, 0, 0.95);
  const ConstantReference ref(com);
  Controller c;
  c.reset(at(com));
  const ControllerInput in = input_for(none, at(com));
  for (int k = 0; k < 100; ++k) {  // 0.2 s
    const ControllerOutput& o = c.update(in, ref);
    ASSERT_EQ(o.status, ControllerStatus::kDegraded);
    EXPECT_NE(std::string(o.message).find("empty"), std::string::npos) << o.message;
    EXPECT_EQ(o.projection_status, mcpc::contact::WrenchStatus::kNoContact);
    EXPECT_EQ(o.desired.com, com);
    EXPECT_EQ(o.num_contacts, 0);
    for (const auto& lo : o.limbs)
      EXPECT_EQ(lo.desired_wrench_world.norm(), 0.0);
  }
}

// update() allocates nothing, also when the contact set changes between cycles (A, B, C).
TEST(Controller, UpdateAllocatesNothing) {
  const auto a = scenes::scene_a(), b = scenes::scene_b(), cc = scenes::scene_c();
  const Vector3d com = b.com;
  const ConstantReference ref(com);
  Controller c;
  c.reset(at(com));
  ControllerInput in[3] = {input_for(a.contacts, at(com)), input_for(b.contacts, at(com)),
                           input_for(cc.contacts, at(com))};
  c.update(in[0], ref);  // the first call pulls the whole horizon; steady state is measured
  double sink = 0.0;
  mcpc::test::AllocationScope scope;
  for (int k = 0; k < 600; ++k) {
    const int i = (k / 50) % 3;
    sink += c.update(in[i], ref).desired.com.x();
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
}

// reset() with the reference source pulls the whole horizon (N_h + 1 samples) without
// allocating, so the first update() pulls only what every later cycle does; and since the
// samples are the same, every output matches that of the reset() that leaves them to update().
TEST(Controller, ResetWithReferencesPrefillsTheHorizon) {
  class Counting final : public mcpc::CentroidalReferenceSource {
   public:
    explicit Counting(const Vector3d& c) : c_(c) {}
    mcpc::CentroidalReference reference(double t) const noexcept override {
      ++calls;
      mcpc::CentroidalReference r;
      r.com = c_ + Vector3d(0.03 * std::sin(3.0 * t), 0.02 * std::cos(2.0 * t), 0.0);
      return r;
    }
    mutable int calls = 0;

   private:
    Vector3d c_;
  };
  const auto b = scenes::scene_b();
  const Counting lazy_ref(b.com), eager_ref(b.com);
  Controller lazy, eager;
  const int n_h = eager.params().planner.horizon_steps;
  ASSERT_TRUE(lazy.reset(at(b.com), 0.3));
  {
    mcpc::test::AllocationScope scope;
    ASSERT_TRUE(eager.reset(at(b.com), eager_ref, 0.3));
    EXPECT_EQ(scope.count(), 0u);
  }
  EXPECT_EQ(eager_ref.calls, n_h + 1);
  ControllerInput in = input_for(b.contacts, at(b.com));
  for (int k = 0; k < 300; ++k) {
    const int before = eager_ref.calls;
    const ControllerOutput& ol = lazy.update(in, lazy_ref);
    const ControllerOutput& oe = eager.update(in, eager_ref);
    // 2 ms control period, 5 ms horizon grid: at most one new sample per cycle.
    EXPECT_LE(eager_ref.calls - before, 1) << "cycle " << k;
    ASSERT_EQ(oe.status, ControllerStatus::kOk) << oe.message;
    EXPECT_EQ(ol.desired.com, oe.desired.com) << "cycle " << k;
    EXPECT_EQ(ol.desired_wrench, oe.desired_wrench) << "cycle " << k;
    EXPECT_EQ(ol.distributed_wrench, oe.distributed_wrench) << "cycle " << k;
    in.actual = oe.desired;
  }
  EXPECT_EQ(lazy_ref.calls, eager_ref.calls);
  // A refused initial state pulls nothing and leaves the controller uninitialized.
  const int calls = eager_ref.calls;
  CentroidalState bad = at(b.com);
  bad.com.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(eager.reset(bad, eager_ref, 0.0));
  EXPECT_EQ(eager_ref.calls, calls);
  EXPECT_EQ(eager.update(in, eager_ref).status, ControllerStatus::kNotInitialized);
}

// A heading near +-180 deg: the estimate's Euler angles are principal values (yaw in (-pi, pi]),
// a reference's yaw need not be (the feet's heading, unwrapped). The robot facing -pi + 1e-3
// against a reference of pi - 1e-3 is 2 mrad from its reference heading; the planner tracked the
// numbers and planned a whole turn about the vertical (the ladder turned by 180 deg fell at
// 0.27 s with a grip torn off). With both resets the plan must be the one of a controller
// started from the same rotation written on the reference's branch (yaw pi + 1e-3): the same
// desired orientations to round-off, and so within 2 mrad and its overshoot of the start.
TEST(Controller, EulerBranchOfTheReferenceAtReset) {
  class Heading final : public mcpc::CentroidalReferenceSource {
   public:
    Heading(const Vector3d& c, double yaw) : c_(c), yaw_(yaw) {}
    mcpc::CentroidalReference reference(double) const noexcept override {
      mcpc::CentroidalReference r;
      r.com = c_;
      r.euler = Vector3d(0.0, 0.0, yaw_);
      return r;
    }

   private:
    Vector3d c_;
    double yaw_;
  };
  const auto b = scenes::scene_b();
  const double pi = 3.14159265358979323846;
  for (const double sign : {1.0, -1.0}) {
    const Heading ref(b.com, sign * (pi - 1e-3));
    auto facing = [&](double yaw) {
      return CentroidalState::from_euler(b.com, Vector3d::Zero(), Vector3d(0.0, 0.0, yaw),
                                         Vector3d::Zero());
    };
    const CentroidalState principal = facing(-sign * (pi - 1e-3));
    const CentroidalState same_branch = facing(sign * (pi + 1e-3));
    ASSERT_LT((principal.rotation - same_branch.rotation).norm(), 1e-12);
    for (const bool eager : {false, true}) {
      Controller c, expected;
      ASSERT_TRUE(eager ? c.reset(principal, ref, 0.0) : c.reset(principal, 0.0));
      ASSERT_TRUE(expected.reset(same_branch, ref, 0.0));
      ControllerInput in = input_for(b.contacts, principal);
      ControllerInput in_expected = input_for(b.contacts, same_branch);
      double worst = 0.0, turned = 0.0;
      for (int k = 0; k < 1000; ++k) {  // 2 s, the whole horizon
        const ControllerOutput& o = c.update(in, ref);
        const ControllerOutput& e = expected.update(in_expected, ref);
        ASSERT_EQ(o.status, e.status) << o.message;
        mcpc::test::keep_max(worst, (o.desired.rotation - e.desired.rotation).norm());
        turned = std::max(
            turned, mcpc::so3::log(o.desired.rotation * principal.rotation.transpose()).norm());
        in.actual = o.desired;
        in_expected.actual = e.desired;
      }
      EXPECT_LT(worst, 1e-9) << "sign " << sign << " eager " << eager;
      EXPECT_LT(turned, 2.0 * 2e-3) << "sign " << sign << " eager " << eager;
    }
  }
}

// Coarse guard only (the machine is shared): one update of the ladder scene (C), the paper's
// heaviest, stays well inside the paper's 2 ms control period. Benchmarks measure the real time.
TEST(Controller, UpdateFitsTheControlPeriod) {
  const auto cc = scenes::scene_c();
  const ConstantReference ref(cc.com);
  Controller c;
  c.reset(at(cc.com));
  const ControllerInput in = input_for(cc.contacts, at(cc.com));
  std::vector<double> us;
  for (int k = 0; k < 500; ++k)
    us.push_back(c.update(in, ref).times.total);
  EXPECT_LT(mcpc::math::median(us), 2000.0);  // NaN fails
}

// warm_start() after reset: the first update of each paper contact set starts both solvers from
// the support of the static wrench, so they take one Newton step (the projection's cold start
// takes 3 on the ladder C), and every output is the one of the cold start: both end on the same
// support, where the Newton step is a direct solve, so they agree to rounding (1e-9 of m g for
// the wrenches). Before reset() warm_start() refuses.
TEST(Controller, WarmStartMakesTheFirstUpdateWarmWithTheSameOutput) {
  Controller never;
  const auto cc0 = scenes::scene_c();
  EXPECT_FALSE(never.warm_start(cc0.contacts));
  int scene = 0;
  for (const auto& sc : {scenes::scene_a(), scenes::scene_b(), scenes::scene_c()}) {
    const bool ladder = scene++ == 2;
    const ConstantReference ref(sc.com + Vector3d(0.01, 0.0, 0.0));  // a step, like a motion
    const ControllerInput in = input_for(sc.contacts, at(sc.com));
    Controller cold, warm;
    ASSERT_TRUE(cold.reset(at(sc.com)));
    ASSERT_TRUE(warm.reset(at(sc.com)));
    EXPECT_TRUE(warm.warm_start(sc.contacts));
    const double mg = cold.params().planner.mass * 9.81;
    for (int k = 0; k < 3; ++k) {
      const ControllerOutput& a = cold.update(in, ref);
      const ControllerOutput& b = warm.update(in, ref);
      ASSERT_EQ(a.status, ControllerStatus::kOk);
      ASSERT_EQ(b.status, ControllerStatus::kOk);
      if (k == 0) {
        // A and B cold already take one step; the ladder's cold start takes three.
        if (ladder) {
          EXPECT_GT(cold.projection().iterations, 1);
          // Without warm_start() the distribution still starts from this cycle's projection
          // (a new layout for it: warm_start_from), one step.
          EXPECT_TRUE(cold.distribution().warm_started);
          EXPECT_EQ(cold.distribution().iterations, 1);
        }
        EXPECT_TRUE(warm.projection().warm_started);
        EXPECT_TRUE(warm.distribution().warm_started);
        EXPECT_EQ(warm.projection().iterations, 1);
        EXPECT_EQ(warm.distribution().iterations, 1);
      }
      EXPECT_LT((a.desired.com - b.desired.com).norm(), 1e-12);
      for (int l = 0; l < mcpc::kMaxLimbs; ++l) {
        const std::size_t li = static_cast<std::size_t>(l);
        EXPECT_LT((a.limbs[li].desired_wrench_world - b.limbs[li].desired_wrench_world).norm(),
                  1e-9 * mg)
            << "limb " << l << " cycle " << k;
      }
    }
  }
}

// A non-finite reference sample (a motion-layer bug) must not make the desired CoM fall: the
// planner holds the newest valid sample, and the cycle is flagged as degraded.
TEST(Controller, NonFiniteReferenceDoesNotDropTheCoM) {
  class Glitch final : public mcpc::CentroidalReferenceSource {
   public:
    mcpc::CentroidalReference reference(double t) const noexcept override {
      mcpc::CentroidalReference r;
      r.com = Vector3d(0.02, 0.0, 0.95);
      if (std::abs(t - 1.0) < 1e-6) r.com.x() = std::numeric_limits<double>::quiet_NaN();
      return r;
    }
  } glitch;
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::standing(2.0), 0.0, set);
  const Vector3d com(0.02, 0.0, 0.95);
  Controller c;
  c.reset(at(com));
  const ControllerInput in = input_for(set, at(com));
  int degraded = 0;
  double worst = 0.0;
  for (int k = 0; k < 1000; ++k) {
    const ControllerOutput& o = c.update(in, glitch);
    degraded += o.status == ControllerStatus::kDegraded;
    mcpc::test::keep_max(worst, (o.desired.com - com).norm());
  }
  EXPECT_EQ(degraded, 1);
  EXPECT_LT(worst, 1e-6);
}

// More contacts than the projection can hold: the projection reports invalid input, and r^d is
// held instead of falling with a zero contact wrench.
TEST(Controller, ContactCapacityExceededHoldsTheDesiredState) {
  ControllerParams p;
  p.projection.max_contacts = 1;
  Controller c(p);
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::standing(2.0), 0.0, set);  // two feet
  const Vector3d com(0.02, 0.0, 0.95);
  const ConstantReference ref(com);
  c.reset(at(com));
  const ControllerInput in = input_for(set, at(com));
  for (int k = 0; k < 100; ++k) {
    const ControllerOutput& o = c.update(in, ref);
    ASSERT_EQ(o.status, ControllerStatus::kDegraded);
    ASSERT_EQ(o.projection_status, mcpc::contact::WrenchStatus::kCapacityExceeded);
    EXPECT_LT((o.desired.com - com).norm(), 1e-12);
  }
  EXPECT_NE(std::string(c.output().message).find("projection.max_contacts"), std::string::npos)
      << c.output().message;
}

// A distribution over its capacity (the projection's is larger) was reported as "did not
// converge". It says what happened.
TEST(Controller, DistributionOverCapacityIsReportedAsSuch) {
  ControllerParams p;
  p.distribution.max_contacts = 1;
  Controller c(p);
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::standing(2.0), 0.0, set);  // two feet
  const Vector3d com(0.02, 0.0, 0.95);
  const ConstantReference ref(com);
  c.reset(at(com));
  const ControllerOutput& o = c.update(input_for(set, at(com)), ref);
  EXPECT_EQ(o.status, ControllerStatus::kDegraded);
  EXPECT_EQ(o.distribution_status, mcpc::contact::WrenchStatus::kCapacityExceeded);
  const std::string message = o.message;
  EXPECT_NE(message.find("distribution.max_contacts"), std::string::npos) << message;
  EXPECT_EQ(message.find("converge"), std::string::npos) << message;
}

// A reference source that only returns NaN: with 2 ms cycles over 5 ms samples only 2 of 5 cycles
// pull a sample, and only those were flagged (40 of 100); the other 60 said kOk.
TEST(Controller, AlwaysInvalidReferenceIsFlaggedEveryCycle) {
  class Broken final : public mcpc::CentroidalReferenceSource {
   public:
    mcpc::CentroidalReference reference(double) const noexcept override {
      mcpc::CentroidalReference r;
      r.com = Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
      return r;
    }
  } broken;
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::standing(2.0), 0.0, set);
  const Vector3d com(0.02, 0.0, 0.95);
  Controller c;
  c.reset(at(com));
  const ControllerInput in = input_for(set, at(com));
  int flagged = 0;
  for (int k = 0; k < 100; ++k) {
    const ControllerOutput& o = c.update(in, broken);
    flagged += o.planner_status == mcpc::PlannerStatus::kInvalidReference &&
               o.status == ControllerStatus::kDegraded;
    // The plan holds the current state; r^d moves only by the regularization's bias, an
    // acceleration below eps g = 1e-5 m/s^2: less than 1e-5 (0.2 s)^2 / 2 = 2e-7 m in 0.2 s.
    EXPECT_LT((o.desired.com - com).norm(), 2e-7);
  }
  EXPECT_EQ(flagged, 100);
}

// Limb ends whose origin is not the contact origin (p^d offset from the contact frame): the
// limb wrenches, with their moments about p^d, still add up to the distributed resultant.
TEST(Controller, LimbWrenchesAboutOffsetLimbOrigins) {
  mcpc::contact::ContactSet set(8);
  mcpc::test::contacts_at(mcpc::test::three_phases(), 3.0, set);
  const Vector3d com(0.02, 0.0, 0.95);
  const ConstantReference ref(com);
  Controller c;
  c.reset(at(com));
  ControllerInput in = input_for(set, at(com));
  const Vector3d offsets[3] = {{0.1, -0.05, 0.02}, {-0.08, 0.03, 0.05}, {0.0, 0.12, -0.04}};
  for (int l = 0; l < 3; ++l)
    in.limbs[static_cast<std::size_t>(l)].desired_position += offsets[l];
  const ControllerOutput& o = c.update(in, ref);
  ASSERT_EQ(o.status, ControllerStatus::kOk) << o.message;
  Vector6d sum = Vector6d::Zero();
  for (int l = 0; l < 3; ++l) {
    const auto& lo = o.limbs[static_cast<std::size_t>(l)];
    const Vector3d p = in.limbs[static_cast<std::size_t>(l)].desired_position;
    sum.head<3>() += lo.desired_wrench_world.head<3>();
    sum.tail<3>() +=
        lo.desired_wrench_world.tail<3>() + (p - com).cross(lo.desired_wrench_world.head<3>());
    // The local wrench is the world one in the limb frame (same moment point p^d).
    const mcpc::Matrix3d r = in.limbs[static_cast<std::size_t>(l)].desired_rotation;
    EXPECT_LT((r * lo.desired_wrench_local.head<3>() - lo.desired_wrench_world.head<3>()).norm(),
              1e-9);
    EXPECT_LT((r * lo.desired_wrench_local.tail<3>() - lo.desired_wrench_world.tail<3>()).norm(),
              1e-9);
  }
  Vector6d expected = o.distributed_wrench;
  expected(2) += 105.0 * mcpc::kGravity;
  EXPECT_LT((sum - expected).norm(), 1e-9 * expected.norm());
}
