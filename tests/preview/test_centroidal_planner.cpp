#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "common/alloc_counter.hpp"
#include "common/keep_max.hpp"
#include "mcpc/preview/centroidal_planner.hpp"

using mcpc::CentroidalPlanner;
using mcpc::CentroidalPlanState;
using mcpc::CentroidalReference;
using mcpc::PlannerOutput;
using mcpc::PlannerStatus;
using mcpc::Vector3d;

namespace {

using RefFn = std::function<CentroidalReference(double)>;

std::vector<PlannerOutput> run(CentroidalPlanner& planner, const CentroidalPlanState& init,
                               const RefFn& ref, double duration) {
  planner.reset(init);
  std::vector<PlannerOutput> out;
  const int steps = static_cast<int>(std::lround(duration / planner.params().control_dt));
  for (int k = 0; k < steps; ++k) {
    while (planner.needs_reference())
      planner.push_reference(ref(planner.next_reference_time()));
    out.push_back(planner.update());
    EXPECT_EQ(out.back().status, PlannerStatus::kOk);
  }
  return out;
}

// Component i of the planned resultant wrench at output k is the mass (or inertia) `m` times the
// acceleration that moves the plan: the central difference of the planned velocities around k.
// Within each control period the acceleration changes at the rate of that period's jerk, so the
// central difference is within max |jerk| dt / 2 of c''(k) (m/s^2 or rad/s^2).
void expect_wrench_moves_the_plan(const std::vector<PlannerOutput>& out, std::size_t k, int i,
                                  double m, double dt) {
  ASSERT_TRUE(k >= 1 && k + 1 < out.size());
  const auto vel = [&](std::size_t n) {
    return i < 3 ? out[n].planned.com_vel(i) : out[n].planned.euler_rate(i - 3);
  };
  const double acc = (vel(k + 1) - vel(k - 1)) / (2.0 * dt);
  double jerk = 0.0;
  for (std::size_t n = k - 1; n <= k + 1; ++n)
    mcpc::test::keep_max(jerk, std::abs(out[n].jerk(i)));
  ASSERT_GT(std::abs(acc), 10.0 * jerk * dt);  // the check tells a wrong wrench from rounding
  EXPECT_NEAR(out[k].resultant_wrench(i), m * acc, m * jerk * dt / 2.0 + 1e-9) << "component " << i;
}

CentroidalPlanState standing(const Vector3d& com) {
  CentroidalPlanState s;
  s.com = com;
  return s;
}

// CoM reference that steps by `step` at t = 1 s (the paper's references are piecewise constant).
RefFn com_step(const Vector3d& start, const Vector3d& step) {
  return [=](double t) {
    CentroidalReference r;
    r.com = t < 1.0 ? start : Vector3d(start + step);
    return r;
  };
}

}  // namespace

// The defaults are the paper's Table I (weights, Delta tau = 5 ms, N_h = 400: a 2 s horizon) and
// its 2 ms control period (Sec. V-A), as the README and docs/parameters.md print them.
TEST(CentroidalPlanner, DefaultsAreTableI) {
  const mcpc::CentroidalPlannerParams p;
  EXPECT_EQ(p.q_linear_position, 2e2);
  EXPECT_EQ(p.q_linear_wrench, 5e-4);
  EXPECT_EQ(p.r_linear, 1e-8);
  EXPECT_EQ(p.q_angular_position, 1e2);
  EXPECT_EQ(p.q_angular_wrench, 5e-3);
  EXPECT_EQ(p.r_angular, 1e-8);
  EXPECT_EQ(p.horizon_dt, 0.005);
  EXPECT_EQ(p.horizon_steps, 400);
  EXPECT_EQ(p.control_dt, 0.002);
}

TEST(CentroidalPlanner, RejectsInvalidParamsNamingTheField) {
  auto expect_field = [](mcpc::CentroidalPlannerParams p, const std::string& field) {
    try {
      CentroidalPlanner planner(p);
      FAIL() << field << " accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  mcpc::CentroidalPlannerParams p;
  p.mass = -1.0;
  expect_field(p, "mass");
  p = {};
  p.inertia.y() = 0.0;
  expect_field(p, "inertia.y");
  p = {};
  p.r_angular = 0.0;
  expect_field(p, "r_angular");
  p = {};
  p.horizon_steps = 0;
  expect_field(p, "horizon_steps");
  p = {};
  p.control_dt = std::numeric_limits<double>::quiet_NaN();
  expect_field(p, "control_dt");
  p = {};
  p.q_linear_wrench = -5e-4;
  expect_field(p, "q_linear_wrench");
}

namespace {
// The message of the std::invalid_argument thrown by constructing a planner with `p` ("" if none).
std::string construction_error(const mcpc::CentroidalPlannerParams& p) {
  try {
    CentroidalPlanner planner(p);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

// Axis a's state (position, velocity, acceleration) of the plan x.
Eigen::Vector3d axis_state(const CentroidalPlanState& x, int a) {
  return a < 3 ? Eigen::Vector3d(x.com(a), x.com_vel(a), x.com_acc(a))
               : Eigen::Vector3d(x.euler(a - 3), x.euler_rate(a - 3), x.euler_acc(a - 3));
}

// Axis a's references (position row, wrench row) on the grid after t, as the generic
// PreviewController takes them.
mcpc::PreviewController<3, 1, 2>::References grid_references(
    const RefFn& ref, double t, int a, const mcpc::CentroidalPlannerParams& p) {
  mcpc::PreviewController<3, 1, 2>::References refs(2, p.horizon_steps);
  for (int i = 1; i <= p.horizon_steps; ++i) {
    const CentroidalReference r = ref(t + i * p.horizon_dt);
    refs(0, i - 1) = a < 3 ? r.com(a) : r.euler(a - 3);
    refs(1, i - 1) = r.wrench(a);
  }
  return refs;
}
}  // namespace

// R = 1e-60 or 1e-300 next to Table I's Q is beyond double precision: the Riccati iterate has a
// relative residual ~1 and its gains drive a 5 cm step to 6e5 m. A doubling tolerance of 0.5
// stops at such an iterate too. Both must fail at construction, naming the field.
TEST(CentroidalPlanner, RejectsGainsTheRiccatiSolverCannotResolve) {
  for (const double r : {1e-60, 1e-300}) {
    mcpc::CentroidalPlannerParams p;
    p.r_linear = r;
    const std::string e = construction_error(p);
    EXPECT_NE(e.find("r_linear = 1"), std::string::npos) << "r_linear = " << r << ": " << e;
    EXPECT_NE(e.find("residual"), std::string::npos) << e;
  }
  mcpc::CentroidalPlannerParams p;
  p.dare.tolerance = 0.5;
  EXPECT_NE(construction_error(p).find("dare.tolerance = 0.5"), std::string::npos)
      << construction_error(p);
}

// The gains are optimal for a jerk held over horizon_dt. Held over 2 horizon_dt the Table I
// closed loop has spectral radius 1.017 (a 1 cm offset grows to 15 m in 10 s), and a period of
// 1e300 s overflowed the grid index. control_dt <= horizon_dt is the rule; at the boundary the
// plan still converges.
TEST(CentroidalPlanner, ControlPeriodLongerThanTheHorizonPeriodIsRejected) {
  for (const double dt : {0.0050001, 0.01, 0.02, 1e4, 1e300}) {
    mcpc::CentroidalPlannerParams p;
    p.control_dt = dt;
    const std::string e = construction_error(p);
    EXPECT_NE(e.find("control_dt"), std::string::npos) << dt << ": " << e;
    EXPECT_NE(e.find("horizon_dt"), std::string::npos) << dt << ": " << e;
  }
  mcpc::CentroidalPlannerParams p;
  p.control_dt = p.horizon_dt;
  CentroidalPlanner planner(p);
  const Vector3d start(0.0, 0.0, 0.95), step(0.01, 0.0, 0.0);
  const auto out = run(planner, standing(start), com_step(start, step), 10.0);
  // Slowest closed-loop pole 0.9914 per 5 ms: after 9 s the error is below 0.9914^1800 ~ 2e-7
  // of the step.
  EXPECT_LT((out.back().planned.com - (start + step)).norm(), 1e-6 * step.norm());
}

// A Riccati failure names the planner fields that made the matrices, and the rank tests do not
// mistake a fine sampling period for an uncontrollable mode.
TEST(CentroidalPlanner, RiccatiFailuresNameThePlannerFields) {
  mcpc::CentroidalPlannerParams p;
  p.mass = 1e12;  // the force weight m^2 q_w (5e20) swamps the position: no stable plan
  std::string e = construction_error(p);
  EXPECT_NE(e.find("mass = 1e+12"), std::string::npos) << e;
  EXPECT_EQ(e.find("unobservable"), std::string::npos) << e;
  p.mass = 1e300;  // m^2 overflows
  e = construction_error(p);
  EXPECT_NE(e.find("mass = 1e+300"), std::string::npos) << e;
  p = {};
  p.q_linear_position = 0.0;
  e = construction_error(p);
  EXPECT_NE(e.find("q_linear_position = 0"), std::string::npos) << e;
  EXPECT_NE(e.find("never converges"), std::string::npos) << e;
  p = {};
  p.q_angular_position = 0.0;
  EXPECT_NE(construction_error(p).find("q_angular_position = 0"), std::string::npos);
  p = {};
  p.horizon_dt = 1e-6;  // Krylov rows dt^3, dt^2, dt: a scale-dependent rank test fails here
  p.control_dt = 1e-6;
  EXPECT_EQ(construction_error(p), "");
}

// A 0.1 m CoM step in x (and 0.05 m down in z): the plan anticipates it, settles with no
// steady-state error and overshoots by less than 5 % of the step (the preview of the whole step
// lets the optimal trajectory approach monotonically; 5 % is a design requirement here, matching
// the smooth CoM motions of the paper's Fig. 3).
TEST(CentroidalPlanner, CoMStepResponse) {
  CentroidalPlanner planner;
  const Vector3d start(0.0, 0.0, 0.95), step(0.1, 0.0, -0.05);
  const auto out = run(planner, standing(start), com_step(start, step), 8.0);
  const auto& last = out.back().planned;
  EXPECT_LT((last.com - (start + step)).norm(), 1e-6);
  EXPECT_LT(last.com_vel.norm(), 1e-5);
  double max_x = -1e9, min_z = 1e9;
  for (const auto& o : out) {
    mcpc::test::keep_max(max_x, o.planned.com.x());
    min_z = std::min(min_z, o.planned.com.z());
  }
  EXPECT_LT(max_x - (start.x() + step.x()), 0.05 * std::abs(step.x()));
  EXPECT_GT(min_z - (start.z() + step.z()), -0.05 * std::abs(step.z()));
  // Preview: the CoM starts moving before the reference steps at t = 1 s.
  const auto before = out[static_cast<size_t>(std::lround(0.9 / 0.002))].planned.com.x();
  EXPECT_GT(before, 1e-3);
  // The wrench is the one the planned motion needs: w-bar = [m c''; I alpha''], w^p = w-bar +
  // [m g; 0], with c'' taken from the planned velocities (see expect_wrench_moves_the_plan).
  expect_wrench_moves_the_plan(out, 600, 0, 105.0, planner.params().control_dt);
  expect_wrench_moves_the_plan(out, 600, 2, 105.0, planner.params().control_dt);
  const auto& o = out[600];
  EXPECT_NEAR(o.contact_wrench(2), o.resultant_wrench(2) + 105.0 * mcpc::kGravity, 1e-9);
}

TEST(CentroidalPlanner, OrientationStepResponse) {
  CentroidalPlanner planner;
  const Vector3d target(0.1, -0.05, 0.3);
  const RefFn ref = [&](double t) {
    CentroidalReference r;
    r.com = Vector3d(0, 0, 0.95);
    if (t >= 1.0) r.euler = target;
    return r;
  };
  const auto out = run(planner, standing(Vector3d(0, 0, 0.95)), ref, 8.0);
  EXPECT_LT((out.back().planned.euler - target).norm(), 1e-6);
  for (const auto& o : out) {
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT(std::abs(o.planned.euler(i)), 1.05 * std::abs(target(i)) + 1e-12);
    }
  }
  expect_wrench_moves_the_plan(out, 600, 5, 3.5, planner.params().control_dt);
}

// The planner's specialised evaluation (ring buffer, row-major gains, skipped zero wrench rows)
// must give the same jerk as the generic controller fed the same references.
TEST(CentroidalPlanner, MatchesGenericPreviewController) {
  mcpc::CentroidalPlannerParams p;
  p.control_dt = p.horizon_dt;  // on the grid: no interpolation
  CentroidalPlanner planner(p);
  const RefFn ref = [](double t) {
    CentroidalReference r;
    r.com = Vector3d(0.3 * std::sin(t), 0.1 * (t > 0.7025), 0.9 + 0.02 * t);
    r.euler = Vector3d(0.05 * std::cos(2 * t), 0.0, 0.2 * (t > 1.1025));
    r.wrench << 3.0 * t, 0, -1.0, 0, 0.5, 0;
    return r;
  };
  planner.reset(standing(Vector3d(0.0, 0.0, 0.9)));
  for (int k = 0; k < 50; ++k) {
    while (planner.needs_reference())
      planner.push_reference(ref(planner.next_reference_time()));
    const CentroidalPlanState x = planner.state();
    const double t = planner.time();
    const PlannerOutput o = planner.update();
    for (int a = 0; a < 6; ++a) {
      const auto& c = planner.axis_controller(a);
      const auto refs = grid_references(ref, t, a, p);
      const Eigen::Vector3d xa = axis_state(x, a);
      const double u = c.control(xa, refs)(0);
      EXPECT_NEAR(o.jerk(a), u, 1e-9 * std::max(1.0, std::abs(u))) << "axis " << a << " k " << k;
    }
  }
}

// The wrench rows are skipped while no nonzero wrench sample is in the window (the paper's
// wrench reference is zero). A wrench pulse that is already in the window, but no longer its
// newest part, must still count: the jerk equals the generic controller's while the pulse
// (0.05-0.15 s) passes through the 2 s horizon, and after it has left.
TEST(CentroidalPlanner, WrenchPulseInsideTheWindowIsNotSkipped) {
  mcpc::CentroidalPlannerParams p;
  p.control_dt = p.horizon_dt;  // on the grid: the generic controller sees the same samples
  CentroidalPlanner planner(p);
  const RefFn ref = [](double t) {
    CentroidalReference r;
    r.com = Vector3d(0.0, 0.0, 0.9);
    if (t > 0.0512 && t < 0.1512) r.wrench << 20.0, -10.0, 50.0, 2.0, -1.0, 0.5;
    return r;
  };
  planner.reset(standing(Vector3d(0.0, 0.0, 0.9)));
  double largest_wrench_effect = 0.0;
  for (int k = 0; k < 60; ++k) {  // the pulse is in the window, then behind it (k > 30)
    while (planner.needs_reference())
      planner.push_reference(ref(planner.next_reference_time()));
    const CentroidalPlanState x = planner.state();
    const double t = planner.time();
    const PlannerOutput o = planner.update();
    for (int a = 0; a < 6; ++a) {
      const auto refs = grid_references(ref, t, a, p);
      const Eigen::Vector3d xa = axis_state(x, a);
      const auto& c = planner.axis_controller(a);
      const double u = c.control(xa, refs)(0);
      ASSERT_NEAR(o.jerk(a), u, 1e-9 * std::max(1.0, std::abs(u))) << "axis " << a << " k " << k;
      double wrench_part = 0.0;  // sum_i F_i(wrench) y_ref,wrench[k + i]
      for (int i = 1; i <= p.horizon_steps; ++i)
        wrench_part += c.preview_gain(i)(0, 1) * refs(1, i - 1);
      mcpc::test::keep_max(largest_wrench_effect, std::abs(wrench_part));
    }
  }
  // The pulse matters (F_1 alone is 1.9 per N for the CoM axes): skipping it would show.
  EXPECT_GT(largest_wrench_effect, 1.0);
}

// Numerics must not depend on where the robot stands: the same scenario 1000 m away gives the
// same plan. Difference relative to the size of the motion (stricter than relative to 1000 m).
TEST(CentroidalPlanner, TranslationInvariance) {
  const Vector3d shift(1000.0, 1000.0, 0.0);
  const RefFn ref = [](double t) {
    CentroidalReference r;
    r.com = Vector3d(0.15 * std::floor(t / 0.8), 0.1 * ((static_cast<int>(t / 0.8) % 2) ? 1 : -1),
                     0.95);
    return r;
  };
  const RefFn shifted = [&](double t) {
    CentroidalReference r = ref(t);
    r.com += shift;
    return r;
  };
  CentroidalPlanner a, b;
  const auto oa = run(a, standing(Vector3d(0, 0, 0.95)), ref, 4.0);
  const auto ob = run(b, standing(Vector3d(0, 0, 0.95) + shift), shifted, 4.0);
  double motion = 0.0, diff = 0.0, wrench = 0.0, wdiff = 0.0;
  for (size_t k = 0; k < oa.size(); ++k) {
    mcpc::test::keep_max(motion, (oa[k].planned.com - Vector3d(0, 0, 0.95)).norm());
    mcpc::test::keep_max(diff, (ob[k].planned.com - shift - oa[k].planned.com).norm());
    mcpc::test::keep_max(diff, (ob[k].planned.com_vel - oa[k].planned.com_vel).norm());
    mcpc::test::keep_max(wrench, oa[k].contact_wrench.norm());
    mcpc::test::keep_max(wdiff, (ob[k].contact_wrench - oa[k].contact_wrench).norm());
  }
  ASSERT_GT(motion, 0.1);
  EXPECT_LT(diff / motion, 1e-9);
  EXPECT_LT(wdiff / wrench, 1e-9);
}

// A 2 ms control period over the 5 ms horizon grid tracks the same plan as a 5 ms period: the
// two differ only by how finely the same continuous-time law is applied.
TEST(CentroidalPlanner, ControlPeriodOffTheHorizonGrid) {
  mcpc::CentroidalPlannerParams fast, slow;
  fast.control_dt = 0.001;
  slow.control_dt = 0.005;
  CentroidalPlanner pf(fast), ps(slow), p2;  // p2: 2 ms
  const Vector3d start(0, 0, 0.95), step(0.1, 0.05, 0.0);
  const auto of = run(pf, standing(start), com_step(start, step), 8.0);
  const auto os = run(ps, standing(start), com_step(start, step), 8.0);
  const auto o2 = run(p2, standing(start), com_step(start, step), 8.0);
  double max_diff = 0.0;
  for (size_t k = 0; k < os.size(); ++k) {  // common times: every 5 ms = 5 fast, 2.5 2ms steps
    const size_t kf = 5 * (k + 1) - 1;
    mcpc::test::keep_max(max_diff, (of[kf].planned.com - os[k].planned.com).norm());
    if ((k + 1) % 2 == 0) {
      const size_t k2 = 5 * (k + 1) / 2 - 1;
      mcpc::test::keep_max(max_diff, (o2[k2].planned.com - os[k].planned.com).norm());
    }
  }
  double peak_vel = 0.0;
  for (const auto& o : o2)
    mcpc::test::keep_max(peak_vel, o.planned.com_vel.norm());
  // A reference quantized to the 5 ms grid instead of interpolated shifts the step by up to 5 ms,
  // i.e. up to peak_vel * 5 ms of position; the interpolated plans must agree 5x better.
  EXPECT_LT(max_diff, 0.2 * peak_vel * 0.005);
  RecordProperty("max_diff_m", std::to_string(max_diff));
  EXPECT_LT((o2.back().planned.com - (start + step)).norm(), 1e-5);
}

// Reusing the feed-forward sums within a horizon interval, and carrying the next window's sum
// into the next interval, is the same law as recomputing both sums every cycle.
TEST(CentroidalPlanner, ReusedFeedforwardMatchesRecomputingIt) {
  // 2 ms (fractions 0, .4, .8, .2, .6), on the grid (no second sum is ever formed, so none may be
  // carried), 1 ms and 1.5 ms (a period of 10 cycles). The wrench reference starts at 0.7 s, so
  // its sums are first formed in the middle of the run.
  for (const double dt : {0.002, 0.005, 0.001, 0.0015}) {
    mcpc::CentroidalPlannerParams with, without;
    with.control_dt = without.control_dt = dt;
    without.reuse_feedforward = false;
    CentroidalPlanner a(with), b(without);
    const RefFn ref = [](double t) {
      CentroidalReference r;
      r.com = Vector3d(0.2 * std::sin(3 * t), 0.1 * (t > 0.9013), 0.9);
      r.euler = Vector3d(0.0, 0.1 * std::sin(t), 0.0);
      r.wrench(2) = t > 0.7 ? 10.0 * std::cos(t) : 0.0;
      return r;
    };
    const auto oa = run(a, standing(Vector3d(0, 0, 0.9)), ref, 1.5);
    const auto ob = run(b, standing(Vector3d(0, 0, 0.9)), ref, 1.5);
    for (size_t k = 0; k < oa.size(); ++k) {
      ASSERT_LT((oa[k].jerk - ob[k].jerk).norm(), 1e-9 * std::max(1.0, ob[k].jerk.norm()))
          << "control_dt " << dt << ", cycle " << k;
    }
  }
}

// reset() inside the first horizon interval, where the grid index of the new run equals that of
// the sums already formed: they belong to other references and another anchor and must not be
// reused. The planner must plan as one that forms every sum afresh (to rounding, as above).
TEST(CentroidalPlanner, ResetDropsTheFeedforwardSums) {
  mcpc::CentroidalPlannerParams with, without;
  without.reuse_feedforward = false;
  CentroidalPlanner a(with), b(without);
  const RefFn first = [](double) {
    CentroidalReference r;
    r.com = Vector3d(0.3, 0.0, 0.9);
    return r;
  };
  const RefFn second = [](double t) {
    CentroidalReference r;
    r.com = Vector3d(-0.1, 0.05 * t, 0.85);
    r.euler = Vector3d(0.05, 0.0, 0.0);
    return r;
  };
  run(a, standing(Vector3d(0, 0, 0.9)), first, 0.004);  // 2 cycles: both sums of grid 0 formed
  run(b, standing(Vector3d(0, 0, 0.9)), first, 0.004);
  const auto oa = run(a, standing(Vector3d(1.0, 2.0, 0.95)), second, 0.5);
  const auto ob = run(b, standing(Vector3d(1.0, 2.0, 0.95)), second, 0.5);
  for (size_t k = 0; k < oa.size(); ++k) {
    ASSERT_LT((oa[k].jerk - ob[k].jerk).norm(), 1e-9 * std::max(1.0, ob[k].jerk.norm())) << k;
  }
}

// Off the grid (2 ms over 5 ms) the planner's jerk equals the generic controller's fed the
// linearly interpolated grid samples y(t + i dtau) = (1 - s) y[g+i] + s y[g+i+1].
TEST(CentroidalPlanner, OffGridMatchesGenericControllerWithInterpolatedReferences) {
  CentroidalPlanner planner;  // 2 ms control, 5 ms horizon
  const auto& p = planner.params();
  const RefFn ref = [](double t) {
    CentroidalReference r;
    r.com = Vector3d(0.2 * std::sin(2 * t), 0.1 * (t > 0.4513), 0.9 + 0.03 * t);
    r.euler = Vector3d(0.05 * std::cos(3 * t), 0.0, 0.1 * (t > 0.8117));
    r.wrench << 0, 2.0 * t, 0, 0, 0, -0.3;
    return r;
  };
  planner.reset(standing(Vector3d(0.0, 0.0, 0.9)));
  for (int k = 0; k < 40; ++k) {
    while (planner.needs_reference())
      planner.push_reference(ref(planner.next_reference_time()));
    const CentroidalPlanState x = planner.state();
    const double pos = k * p.control_dt / p.horizon_dt;
    const double g = std::floor(pos + 1e-9), s = pos - g < 1e-9 ? 0.0 : pos - g;
    const PlannerOutput o = planner.update();
    for (int a = 0; a < 6; ++a) {
      mcpc::PreviewController<3, 1, 2>::References refs(2, p.horizon_steps);
      for (int i = 1; i <= p.horizon_steps; ++i) {
        const CentroidalReference r0 = ref((g + i) * p.horizon_dt);
        const CentroidalReference r1 = ref((g + i + 1) * p.horizon_dt);
        const double y0 = a < 3 ? r0.com(a) : r0.euler(a - 3);
        const double y1 = a < 3 ? r1.com(a) : r1.euler(a - 3);
        refs(0, i - 1) = (1 - s) * y0 + s * y1;
        refs(1, i - 1) = (1 - s) * r0.wrench(a) + s * r1.wrench(a);
      }
      const Eigen::Vector3d xa = axis_state(x, a);
      const double u = planner.axis_controller(a).control(xa, refs)(0);
      ASSERT_NEAR(o.jerk(a), u, 1e-9 * std::max(1.0, std::abs(u))) << "axis " << a << " k " << k;
    }
  }
}

// A non-finite sample neither poisons the horizon nor stalls the push loop: it is replaced by the
// newest valid one, push_reference() says false and the next step reports it.
TEST(CentroidalPlanner, NonFiniteReferenceIsReplaced) {
  CentroidalPlanner a, b;
  const Vector3d c0(0.0, 0.0, 0.95);
  a.reset(standing(c0));
  b.reset(standing(c0));
  CentroidalReference good;
  good.com = c0;
  CentroidalReference bad = good;
  bad.com.x() = std::numeric_limits<double>::quiet_NaN();
  int pushes = 0;
  while (a.needs_reference()) {
    const bool ok = a.push_reference(pushes == 200 ? bad : good);
    EXPECT_EQ(ok, pushes != 200);
    b.push_reference(good);
    ++pushes;
  }
  const PlannerOutput oa = a.update(), ob = b.update();
  EXPECT_EQ(oa.status, PlannerStatus::kInvalidReference);
  EXPECT_EQ(ob.status, PlannerStatus::kOk);
  EXPECT_EQ(oa.jerk, ob.jerk);
  EXPECT_TRUE(oa.planned.com.allFinite());
  while (a.needs_reference())
    a.push_reference(good);
  EXPECT_EQ(a.update().status, PlannerStatus::kOk);
}

// A planner reset with a non-finite state or start time is refused and changes nothing.
TEST(CentroidalPlanner, ResetRefusesANonFiniteState) {
  CentroidalPlanner planner;
  const Vector3d com(0.1, 0.0, 0.95);
  ASSERT_TRUE(planner.reset(standing(com), 2.0));
  EXPECT_FALSE(planner.reset(standing(com), std::numeric_limits<double>::quiet_NaN()));
  EXPECT_FALSE(
      planner.reset(standing(Vector3d(0.0, std::numeric_limits<double>::infinity(), 1.0))));
  CentroidalPlanState s = standing(com);
  s.euler_rate.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(planner.reset(s));
  EXPECT_EQ(planner.time(), 2.0);
  EXPECT_EQ(planner.state().com, com);
}

// While the newest sample is a substitute (the source keeps failing) every step says so, also
// the steps that pull no sample; the first valid sample after it clears the flag.
TEST(CentroidalPlanner, InvalidReferenceIsReportedWhileTheNewestSampleIsASubstitute) {
  CentroidalPlanner planner;  // 2 ms over 5 ms: a new sample on 2 of 5 steps
  planner.reset(standing(Vector3d(0.0, 0.0, 0.95)));
  CentroidalReference bad;
  bad.com.x() = std::numeric_limits<double>::quiet_NaN();
  for (int k = 0; k < 100; ++k) {
    while (planner.needs_reference())
      planner.push_reference(bad);
    EXPECT_EQ(planner.update().status, PlannerStatus::kInvalidReference) << k;
  }
  CentroidalReference good;
  good.com = Vector3d(0.0, 0.0, 0.95);
  int ok = 0;
  for (int k = 0; k < 10; ++k) {
    while (planner.needs_reference())
      planner.push_reference(good);
    ok += planner.update().status == PlannerStatus::kOk;
  }
  // Once a valid sample is the newest, every step is ok: the first step that pulls one (within
  // ceil(5 / 2) = 3 steps) and all after it.
  EXPECT_GE(ok, 10 - 2);
}

// Issue 30, item 6: finite samples whose preview sums overflow (1e308 m, and 1e308 rad of yaw)
// gave a NaN plan with kOk, and samples a little smaller (the last ones in the window) a plan of
// 1e308 m with kOk. A sample beyond kMaxPlanMagnitude is invalid: replaced by the newest valid one
// (kInvalidReference while the newest is such a substitute), so the plan here stays where it
// started, every output finite. Just inside the bound (1e149) a sample is used and the plan
// follows it (1e143 m, a plan the controller's projection refuses), but never beyond the range
// and never to a non-finite value: a step that would leave it is held (kOutOfRange).
TEST(CentroidalPlanner, OverflowingReferencesNeverGiveANonFinitePlan) {
  auto finite = [](const PlannerOutput& o) {
    return o.planned.com.allFinite() && o.planned.com_vel.allFinite() &&
           o.planned.com_acc.allFinite() && o.planned.euler.allFinite() &&
           o.planned.euler_rate.allFinite() && o.planned.euler_acc.allFinite() &&
           o.contact_wrench.allFinite() && o.resultant_wrench.allFinite() && o.jerk.allFinite();
  };
  for (const double value : {1e308, -1e308, 1e151, 1e149}) {
    for (const int axis : {0, 2, 3, 5, 6, 8}) {
      SCOPED_TRACE(testing::Message() << "value " << value << " axis " << axis);
      CentroidalPlanner planner;
      const Vector3d c0(0.1, 0.0, 0.9);
      planner.reset(standing(c0));
      CentroidalReference huge;
      huge.com = c0;
      if (axis < 3) {
        huge.com(axis) = value;
      } else if (axis < 6) {
        huge.euler(axis - 3) = value;
      } else {
        huge.wrench(axis - 6) = value;
      }
      CentroidalReference good;
      good.com = c0;
      const int n_h = planner.params().horizon_steps;
      int invalid = 0, out_of_range = 0;
      for (int k = 0; k < 3 * n_h; ++k) {
        while (planner.needs_reference())  // huge samples until 0.25 s, then good ones
          planner.push_reference(planner.next_reference_time() < 0.25 ? huge : good);
        const PlannerOutput o = planner.update();
        ASSERT_TRUE(finite(o)) << k;
        const CentroidalPlanState& x = o.planned;
        ASSERT_LE(std::max({(x.com - c0).cwiseAbs().maxCoeff(), x.com_vel.cwiseAbs().maxCoeff(),
                            x.com_acc.cwiseAbs().maxCoeff(), x.euler.cwiseAbs().maxCoeff(),
                            x.euler_rate.cwiseAbs().maxCoeff(), x.euler_acc.cwiseAbs().maxCoeff()}),
                  mcpc::kMaxPlanMagnitude)
            << k;
        invalid += o.status == PlannerStatus::kInvalidReference;
        out_of_range += o.status == PlannerStatus::kOutOfRange;
        if (std::abs(value) > mcpc::kMaxPlanMagnitude) {
          // Every sample the plan used is c0: it stays there.
          EXPECT_LT((x.com - c0).norm(), 1e-9) << k;
          EXPECT_LT(x.euler.norm(), 1e-9) << k;
        }
      }
      if (std::abs(value) > mcpc::kMaxPlanMagnitude) {
        EXPECT_GE(invalid, 1);  // the cycle that pushed them
        EXPECT_EQ(out_of_range, 0);
      } else {
        EXPECT_EQ(invalid, 0);
      }
    }
  }
}

// The step's own range check: a state beyond kMaxPlanMagnitude set through set_state() (as the
// controller does with r^d) is not stepped from: kOutOfRange, the state held, outputs finite. And
// reset() refuses a state beyond the range.
TEST(CentroidalPlanner, AStepLeavingThePlanRangeIsNotTaken) {
  CentroidalPlanner planner;
  const Vector3d c0(0.0, 0.0, 0.9);
  planner.reset(standing(c0));
  CentroidalReference good;
  good.com = c0;
  CentroidalPlanState s = standing(c0);
  s.com_vel.x() = 0.9 * mcpc::kMaxPlanMagnitude;  // the feedback -K x leaves the range
  planner.set_state(s);
  while (planner.needs_reference())
    planner.push_reference(good);
  const PlannerOutput o = planner.update();
  EXPECT_EQ(o.status, PlannerStatus::kOutOfRange);
  EXPECT_EQ(o.planned.com_vel, s.com_vel);
  EXPECT_TRUE(o.contact_wrench.allFinite() && o.jerk.allFinite());
  EXPECT_TRUE(planner.reset(s));  // within the range: a state to start from
  s.com_vel.x() = 2.0 * mcpc::kMaxPlanMagnitude;
  EXPECT_FALSE(planner.reset(s));
  EXPECT_EQ(planner.state().com_vel.x(), 0.9 * mcpc::kMaxPlanMagnitude);  // unchanged
}

TEST(CentroidalPlanner, StarvedReferenceHoldsTheNewestSample) {
  CentroidalPlanner planner;
  planner.reset(standing(Vector3d(0.5, 0.2, 0.9)));
  // Nothing pushed: the plan holds the current state and says so.
  PlannerOutput o = planner.update();
  EXPECT_EQ(o.status, PlannerStatus::kReferenceStarved);
  EXPECT_LT((o.planned.com - Vector3d(0.5, 0.2, 0.9)).norm(), 1e-12);
  // Filled up: no more pushes accepted until the window moves.
  while (planner.needs_reference())
    EXPECT_TRUE(planner.push_reference({}));
  EXPECT_FALSE(planner.push_reference({}));
  EXPECT_EQ(planner.update().status, PlannerStatus::kOk);
}

TEST(CentroidalPlanner, SetMassRecomputesTheGains) {
  mcpc::CentroidalPlannerParams heavy;
  heavy.mass = 130.0;
  CentroidalPlanner a, b(heavy);
  a.set_mass(130.0);
  for (int axis = 0; axis < 3; ++axis) {
    // Same Riccati solve on the same matrices: the same numbers.
    EXPECT_EQ(a.axis_controller(axis).feedback_gain(), b.axis_controller(axis).feedback_gain());
    EXPECT_EQ(a.axis_controller(axis).preview_gains(), b.axis_controller(axis).preview_gains());
  }
  EXPECT_THROW(a.set_mass(0.0), std::invalid_argument);
  EXPECT_EQ(a.params().mass, 130.0);
}

namespace {
// The jerks of `steps` cycles from rest at (0, 0, 0.95) under a reference that moves every axis
// and has a wrench part (so the wrench gains count too).
// `steps` more cycles from where the planner is (no reset).
std::vector<mcpc::Vector6d> more_jerks(CentroidalPlanner& planner, int steps) {
  const RefFn ref = [](double t) {
    CentroidalReference r;
    r.com = Vector3d(0.1 * (t > 0.3013), 0.05 * std::sin(4 * t), 0.95 - 0.02 * (t > 0.5517));
    r.euler = Vector3d(0.02 * std::sin(3 * t), -0.03 * (t > 0.4003), 0.1 * t);
    r.wrench << 5.0 * std::cos(t), 0, -2.0, 0.3 * t, 0, 0.1;
    return r;
  };
  std::vector<mcpc::Vector6d> out;
  for (int k = 0; k < steps; ++k) {
    while (planner.needs_reference())
      planner.push_reference(ref(planner.next_reference_time()));
    out.push_back(planner.update().jerk);
  }
  return out;
}
std::vector<mcpc::Vector6d> jerks_of(CentroidalPlanner& planner, int steps) {
  planner.reset(standing(Vector3d(0.0, 0.0, 0.95)));
  return more_jerks(planner, steps);
}
}  // namespace

// A retune in the middle of a horizon interval, when the feed-forward sums of the current
// window (and of the next) are already formed with the old gains: from the next cycle on, the
// planner that reuses sums must plan as the one that forms them afresh every cycle. Both run
// the same operations on the same data except the summation points, so the jerks agree to
// rounding: 1e-9 relative to the jerk (the sums are ~1e3 terms of double precision). A planner
// that carried an old sum on would be off by the change of the gains, which the second check
// shows is many orders larger.
TEST(CentroidalPlanner, RetuneInsideAHorizonIntervalDropsTheSumsOfTheOldGains) {
  for (const bool mass : {true, false}) {
    mcpc::CentroidalPlannerParams reuse, fresh;
    fresh.reuse_feedforward = false;
    CentroidalPlanner a(reuse), b(fresh), old_gains(reuse);
    // 7 cycles of 2 ms: grid index 2 at fraction 0.8, both sums of that window formed.
    jerks_of(a, 7);
    jerks_of(b, 7);
    jerks_of(old_gains, 7);
    if (mass) {
      a.set_mass(130.0);
      b.set_mass(130.0);
    } else {
      a.set_inertia(Vector3d(18.0, 16.0, 4.5));
      b.set_inertia(Vector3d(18.0, 16.0, 4.5));
    }
    const auto ja = more_jerks(a, 300), jb = more_jerks(b, 300), jo = more_jerks(old_gains, 300);
    double effect = 0.0;
    for (size_t k = 0; k < ja.size(); ++k) {
      ASSERT_LT((ja[k] - jb[k]).norm(), 1e-9 * std::max(1.0, jb[k].norm()))
          << (mass ? "set_mass" : "set_inertia") << ", cycle " << k;
      mcpc::test::keep_max(effect, (jb[k] - jo[k]).norm());
    }
    EXPECT_GT(effect, 1e-3) << (mass ? "set_mass" : "set_inertia");
  }
}

// set_mass() and set_inertia() must re-tune what update() runs on, not only the axis controllers:
// update() reads its own copies of K and F. After the call the planner must plan exactly as one
// built with the new values: the same gains and references go through the same operations, so
// the jerks are equal to the last bit. Checked with and without reused feed-forward sums, mass
// and inertia separately.
TEST(CentroidalPlanner, SetMassAndSetInertiaRetuneWhatStepUses) {
  for (const bool tables : {true, false}) {
    mcpc::CentroidalPlannerParams base;
    base.reuse_feedforward = tables;
    mcpc::CentroidalPlannerParams heavy = base, stiff = base;
    heavy.mass = 130.0;
    stiff.inertia = Vector3d(18.0, 16.0, 4.5);
    CentroidalPlanner retuned_mass(base), built_mass(heavy);
    CentroidalPlanner retuned_inertia(base), built_inertia(stiff), untouched(base);
    retuned_mass.set_mass(heavy.mass);
    retuned_inertia.set_inertia(stiff.inertia);
    const auto a = jerks_of(retuned_mass, 300), b = jerks_of(built_mass, 300);
    const auto c = jerks_of(retuned_inertia, 300), d = jerks_of(built_inertia, 300);
    const auto e = jerks_of(untouched, 300);
    double mass_effect = 0.0, inertia_effect = 0.0;
    for (size_t k = 0; k < a.size(); ++k) {
      ASSERT_EQ(a[k], b[k]) << "set_mass, tables " << tables << ", step " << k;
      ASSERT_EQ(c[k], d[k]) << "set_inertia, tables " << tables << ", step " << k;
      mcpc::test::keep_max(mass_effect, (b[k] - e[k]).head<3>().norm());
      mcpc::test::keep_max(inertia_effect, (d[k] - e[k]).tail<3>().norm());
    }
    // The comparison discriminates: the new values change the plan of their axes.
    EXPECT_GT(mass_effect, 1e-3);
    EXPECT_GT(inertia_effect, 1e-3);
  }
  CentroidalPlanner p;
  EXPECT_THROW(p.set_inertia(Vector3d(1.0, 0.0, 1.0)), std::invalid_argument);
  EXPECT_EQ(p.params().inertia, mcpc::CentroidalPlannerParams{}.inertia);
}

// A ring filled only part of the way (the caller fell behind in the middle of the horizon):
// update() fills the rest with the newest sample pushed, and says so. Its jerk is then exactly
// that of a planner whose caller pushed that sample for every missing position.
TEST(CentroidalPlanner, PartFilledRingHoldsTheNewestSample) {
  CentroidalPlanner starved, fed;
  const Vector3d c0(0.0, 0.0, 0.95);
  starved.reset(standing(c0));
  fed.reset(standing(c0));
  const RefFn ramp = [&](double t) {
    CentroidalReference r;
    r.com = c0 + Vector3d(0.2 * t, -0.1 * t, 0.0);
    r.euler = Vector3d(0.0, 0.1 * t, 0.0);
    return r;
  };
  CentroidalReference newest;
  for (int i = 0; i < 150; ++i) {  // 150 of the 402 samples the first step looks at
    newest = ramp(starved.next_reference_time());
    starved.push_reference(newest);
    fed.push_reference(newest);
  }
  while (fed.needs_reference())
    fed.push_reference(newest);
  const PlannerOutput s = starved.update(), f = fed.update();
  EXPECT_EQ(s.status, PlannerStatus::kReferenceStarved);
  EXPECT_EQ(f.status, PlannerStatus::kOk);
  EXPECT_EQ(s.jerk, f.jerk);
  // Holding the current plan instead (c0, alpha = 0) is a different plan: the held samples
  // 151..401 would sit 0.15 m (x) and 0.075 m (y) from the newest, under position gains whose
  // sum over those samples is a sizeable part of K_p ~ 1.2e3 (Table I): tens of m/s^3 of jerk.
  CentroidalPlanner held;
  held.reset(standing(c0));
  for (int i = 0; i < 150; ++i)
    held.push_reference(ramp(held.next_reference_time()));
  while (held.needs_reference())
    held.push_reference(CentroidalReference{c0, Vector3d::Zero(), mcpc::Vector6d::Zero()});
  EXPECT_GT((held.update().jerk - f.jerk).norm(), 1.0);
}

TEST(CentroidalPlanner, StepAndPushAllocateNothing) {
  CentroidalPlanner planner;
  planner.reset(standing(Vector3d(0, 0, 0.95)));
  CentroidalReference r;
  r.com = Vector3d(0.1, 0, 0.95);
  r.wrench(0) = 1.0;  // exercise the wrench rows too
  double sink = 0.0;
  mcpc::test::AllocationScope scope;
  for (int k = 0; k < 2000; ++k) {
    while (planner.needs_reference())
      planner.push_reference(r);
    sink += planner.update().planned.com.x();
  }
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_TRUE(std::isfinite(sink));
}
