// The one format of every parameter check (include/mcpc/config/params.hpp):
//
//   "<Params>.<field> = <value>: must be <rule> [<unit>]"
//
// First the helper itself, message by message (value round trip, unit, no unit, NaN, infinity,
// vector element, integer), and that a passing check allocates nothing; then, for a sample of
// Params structs, the exact message their users throw for one bad field.
#include <gtest/gtest.h>

#include <cstdlib>
#include <functional>
#include <limits>
#include <random>
#include <string>

#include "common/alloc_counter.hpp"
#include "controller/synthetic_humanoid.hpp"
#include "mcpc/config/params.hpp"
#include "mcpc/contact/contact.hpp"
#include "mcpc/contact/nnls.hpp"
#include "mcpc/contact/wrench_distribution.hpp"
#include "mcpc/control/controller.hpp"
#include "mcpc/control/whole_body_controller.hpp"
#include "mcpc/motion/swing_trajectory.hpp"
#include "mcpc/mpc/centroidal_mpc.hpp"
#include "mcpc/robot/state_estimator.hpp"
#include "mcpc/sim/centroidal_plant.hpp"
#include "mcpc/sim/sensor_noise.hpp"
#include "robot/humanoid.hpp"

namespace mcpc {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// The message of the std::invalid_argument `f` throws ("" if none, "other exception" otherwise).
std::string message(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  } catch (...) {
    return "other exception";
  }
  return "";
}

TEST(ParamsFormat, OneMessageFormat) {
  using namespace param;
  EXPECT_EQ(message([] { positive("P", "tau", 0.0, "s"); }),
            "P.tau = 0: must be finite and > 0 [s]");
  EXPECT_EQ(message([] { non_negative("P", "w", -0.5); }), "P.w = -0.5: must be finite and >= 0");
  EXPECT_EQ(message([] { in_open_closed("P", "f", 1.5, 0.0, 1.0); }),
            "P.f = 1.5: must be in (0, 1]");
  EXPECT_EQ(message([] { in_open("P", "f", 0.0, 0.0, 1.0); }), "P.f = 0: must be in (0, 1)");
  EXPECT_EQ(message([] { in_closed("P", "h", 0.3, 0.0, 0.2, "m"); }),
            "P.h = 0.3: must be in [0, 0.2] [m]");
  EXPECT_EQ(message([] { in_closed_open("P", "s", 1.0, 0.0, 1.0); }), "P.s = 1: must be in [0, 1)");
  EXPECT_EQ(message([] { in_open_closed("P", "rate", 2e4, 0.0, 1e4, "Hz"); }),
            "P.rate = 20000: must be in (0, 10000] [Hz]");
  EXPECT_EQ(message([] { int_in("P", "n", 0, 1, 250); }), "P.n = 0: must be in [1, 250]");
  EXPECT_EQ(message([] { int_at_least("P", "n", -1, 0); }), "P.n = -1: must be >= 0");
  EXPECT_EQ(message([] { above_zero("P", "limit", -1.0, "m"); }), "P.limit = -1: must be > 0 [m]");
  EXPECT_EQ(message([] { at_least_zero("P", "depth", -1e-3, "m"); }),
            "P.depth = -0.001: must be >= 0 [m]");
  EXPECT_EQ(message([] { fail("P", "x", 2.0, "odd", "m/s"); }), "P.x = 2: must be odd [m/s]");
  EXPECT_EQ(message([] { fail("P", "x", 2.0, "odd", ""); }), "P.x = 2: must be odd");
  // NaN (either sign) and infinity by name; NaN fails every check, infinity the finite ones.
  EXPECT_EQ(message([] { finite("P", "x", kNaN, "m"); }), "P.x = nan: must be finite [m]");
  EXPECT_EQ(message([] { finite("P", "x", -kNaN); }), "P.x = nan: must be finite");
  EXPECT_EQ(message([] { positive("P", "x", kInf, "s"); }),
            "P.x = inf: must be finite and > 0 [s]");
  EXPECT_EQ(message([] { non_negative("P", "x", -kInf); }), "P.x = -inf: must be finite and >= 0");
  EXPECT_EQ(message([] { in_closed("P", "x", kNaN, 0.0, 1.0); }), "P.x = nan: must be in [0, 1]");
  EXPECT_EQ(message([] { above_zero("P", "x", kNaN); }), "P.x = nan: must be > 0");
  EXPECT_EQ(message([] { above_zero("P", "x", kInf); }), "");  // a limit infinity turns off
  // A vector names its first bad element.
  const Vector3d v(1.0, kNaN, -1.0);
  EXPECT_EQ(message([&] { all_finite("P", "v", v, "N"); }), "P.v[1] = nan: must be finite [N]");
  const Vector3d w(1.0, 2.0, -3.0);
  EXPECT_EQ(message([&] { all_non_negative("P", "w", w); }),
            "P.w[2] = -3: must be finite and >= 0");
  EXPECT_EQ(message([&] { all_positive("P", "w", w); }), "P.w[2] = -3: must be finite and > 0");
  EXPECT_EQ(message([] { fail_text("P", "name", "''", "a frame name"); }),
            "P.name = '': must be a frame name");
}

// The value reads back to the same double: the shortest text that does (0.1, not
// 0.10000000000000001), all digits when they are needed.
TEST(ParamsFormat, ValueRoundTrips) {
  EXPECT_EQ(param::format_value(0.1), "0.1");
  EXPECT_EQ(param::format_value(0.1 + 0.2), "0.30000000000000004");
  EXPECT_EQ(param::format_value(1e-6), "1e-06");
  EXPECT_EQ(param::format_value(-0.0), "-0");
  EXPECT_EQ(param::format_value(5e-324), "5e-324");
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-300, 300);
  for (int k = 0; k < 2000; ++k) {
    const double x = std::ldexp(mantissa(rng), exponent(rng));
    const std::string m = message([x] { param::fail("P", "x", x, "other"); });
    const std::string prefix = "P.x = ", suffix = ": must be other";
    ASSERT_EQ(m.rfind(prefix, 0), 0u) << m;
    ASSERT_EQ(m.substr(m.size() - suffix.size()), suffix) << m;
    const std::string text = m.substr(prefix.size(), m.size() - prefix.size() - suffix.size());
    EXPECT_EQ(std::strtod(text.c_str(), nullptr), x) << text;
  }
}

// A check that passes builds no message: nothing allocated.
TEST(ParamsFormat, PassingChecksDoNotAllocate) {
  const Vector6d w = Vector6d::Ones();
  const test::AllocationScope scope;
  param::positive("P", "x", 1.0, "s");
  param::non_negative("P", "x", 0.0);
  param::in_open_closed("P", "x", 1.0, 0.0, 1.0);
  param::int_in("P", "n", 3, 1, 250);
  param::all_positive("P", "w", w);
  param::require(true, "P", "x", 1.0, "a rule with a literal");
  EXPECT_EQ(scope.count(), 0u);
}

// A sample of Params structs: the user's constructor throws the one format, naming the struct,
// the field and the value.
TEST(ParamsFormat, ParamsStructsNameStructFieldAndValue) {
  {
    WholeBodyControllerParams p;
    p.foothold_time_constant = 0.0;
    EXPECT_EQ(message([&] { WholeBodyController c(test::humanoid(), test::humanoid_layout(), p); }),
              "WholeBodyControllerParams.foothold_time_constant = 0: must be finite and > 0 [s]");
  }
  {
    ControllerParams p;
    p.planner.mass = -2.5;
    EXPECT_EQ(message([&] { Controller c(p); }),
              "ControllerParams.planner: CentroidalPlannerParams.mass = -2.5: must be finite and "
              "> 0 [kg]");
  }
  {
    ControllerParams p;
    p.max_projection_residual = 1.25;
    EXPECT_EQ(message([&] { Controller c(p); }),
              "ControllerParams.max_projection_residual = 1.25: must be in (0, 1]");
  }
  {
    CentroidalMpcParams p;
    p.horizon_dt = kNaN;
    EXPECT_EQ(message([&] { CentroidalMpc mpc(p); }),
              "CentroidalMpcParams.horizon_dt = nan: must be finite and > 0 [s]");
  }
  {
    contact::NnlsParams p;
    p.max_rows = 257;
    EXPECT_EQ(message([&] { contact::NnlsSolver s(p); }),
              "NnlsParams.max_rows = 257: must be in [1, 256]");
  }
  {
    contact::ContactWrenchSolverParams p;
    p.wrench_weight(4) = kInf;
    EXPECT_EQ(message([&] { contact::ContactWrenchSolver s(p); }),
              "ContactWrenchSolverParams.wrench_weight[4] = inf: must be finite and > 0");
  }
  {
    contact::SurfaceContactParams p;
    p.vertices = {Vector3d::Zero()};
    p.friction = -0.1;
    EXPECT_EQ(message([&] { (void)contact::Contact::surface(p); }),
              "SurfaceContactParams.friction = -0.1: must be finite and >= 0");
  }
  {
    robot::StateEstimatorParams p;
    p.velocity_cutoff = -1.0;
    EXPECT_EQ(message([&] { robot::KinematicStateEstimator e(test::humanoid(), p); }),
              "StateEstimatorParams.velocity_cutoff = -1: must be finite and >= 0 [Hz]");
  }
  {
    robot::WholeBodyIkParams p;
    p.stall_ratio = 1.0;
    EXPECT_EQ(message([&] { robot::WholeBodyIk ik(test::humanoid(), p); }),
              "WholeBodyIkParams.stall_ratio = 1: must be in [0, 1)");
  }
  {
    motion::SwingParams p;
    p.height = -0.05;
    EXPECT_EQ(message([&] { p.validate(); }),
              "SwingParams.height = -0.05: must be finite and >= 0 [m]");
  }
  {
    CentroidalPlantParams p;
    p.mass_error = -1.0;
    EXPECT_EQ(message([&] { CentroidalPlant plant(p); }),
              "CentroidalPlantParams.mass_error = -1: must be finite and > -1");
  }
  {
    sim::ImuNoise p;
    p.gyro_std(1) = -1.0;
    EXPECT_EQ(message([&] { p.validate(); }),
              "ImuNoise.gyro_std[1] = -1: must be finite and >= 0 [rad/s]");
  }
}

}  // namespace
}  // namespace mcpc
