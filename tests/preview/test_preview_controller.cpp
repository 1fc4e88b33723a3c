#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "common/alloc_counter.hpp"
#include "common/fixture_reader.hpp"
#include "mcpc/preview/preview_controller.hpp"

using Controller = mcpc::PreviewController<3, 1, 2>;

namespace {
Controller::Params table1_linear(int horizon = 400, bool terminal = true) {
  Controller::Params p;
  p.q = Eigen::Vector2d(2e2, 5e-4).asDiagonal();
  p.r << 1e-8;
  p.dt = 0.005;
  p.horizon = horizon;
  p.terminal = terminal;
  return p;
}
}  // namespace

TEST(PreviewController, ClosedLoopIsStable) {
  for (double m : {40.0, 105.0, 150.0}) {
    const Controller c(mcpc::triple_integrator(m), table1_linear());
    EXPECT_LT(mcpc::spectral_radius(c.closed_loop()), 1.0) << m;
    EXPECT_TRUE(c.riccati().ok());
  }
}

// With the terminal term, the position preview gains sum to K's position gain: a constant
// reference is then an equilibrium of u = -K x + sum F_i y_ref (zero steady-state error). The
// identity is exact in exact arithmetic. In floating point, P is accurate to its residual
// (~1e-14 after the Newton refinement), the tail's (I - A_c')^-1 amplifies rounding by
// cond(I - A_c) ~ 1.6e3 and 400 additions add ~400 eps: ~1e-12 in all, 1e-11 leaves a margin.
TEST(PreviewController, PositionGainsSumToFeedbackGain) {
  for (int horizon : {10, 100, 400}) {
    const Controller c(mcpc::triple_integrator(105.0), table1_linear(horizon));
    double sum = 0.0;
    for (int i = 1; i <= horizon; ++i)
      sum += c.preview_gain(i)(0, 0);
    EXPECT_NEAR(sum, c.feedback_gain()(0, 0), 1e-11 * c.feedback_gain()(0, 0)) << horizon;
  }
  // Without it, a short horizon loses a visible share of the gain, which the test would catch.
  const Controller c(mcpc::triple_integrator(105.0), table1_linear(40, false));
  double sum = 0.0;
  for (int i = 1; i <= 40; ++i)
    sum += c.preview_gain(i)(0, 0);
  EXPECT_GT(std::abs(sum - c.feedback_gain()(0, 0)), 1e-3 * c.feedback_gain()(0, 0));
}

// The terminal term is the tail sum_{i >= N} F_i of the infinite-horizon law: compare it with the
// explicit sum of a 20x longer horizon (whose own remainder decays like rho(A_c)^8000 ~ 1e-30).
// Gains before N are untouched by it.
TEST(PreviewController, TerminalTermIsTheTailOfTheInfiniteHorizon) {
  const Controller with(mcpc::triple_integrator(105.0), table1_linear(400, true));
  const Controller longer(mcpc::triple_integrator(105.0), table1_linear(8000, false));
  Controller::PreviewGain tail = Controller::PreviewGain::Zero();
  for (int i = 400; i <= 8000; ++i)
    tail += longer.preview_gain(i);
  EXPECT_LT((with.preview_gain(400) - tail).norm(), 1e-9 * tail.norm());
  // The slow closed-loop modes (|lambda| = 0.9914 for Table I) leave a tail that matters at 2 s.
  EXPECT_GT((with.preview_gain(400) - longer.preview_gain(400)).norm(),
            10.0 * longer.preview_gain(400).norm());
  for (int i : {1, 57, 399})
    EXPECT_EQ(with.preview_gain(i), longer.preview_gain(i)) << i;
}

TEST(PreviewController, ConstantReferenceIsAnEquilibrium) {
  const Controller c(mcpc::triple_integrator(105.0), table1_linear());
  Controller::References refs(2, 400);
  refs.row(0).setConstant(0.37);
  refs.row(1).setZero();
  const Eigen::Vector3d x(0.37, 0.0, 0.0);
  EXPECT_NEAR(c.control(x, refs)(0), 0.0, 1e-9 * c.feedback_gain()(0, 0));
}

TEST(PreviewController, RejectsInvalidParameters) {
  auto p = table1_linear();
  p.dt = 0.0;
  EXPECT_THROW(Controller(mcpc::triple_integrator(105.0), p), std::invalid_argument);
  p = table1_linear();
  p.horizon = 0;
  EXPECT_THROW(Controller(mcpc::triple_integrator(105.0), p), std::invalid_argument);
  p = table1_linear();
  p.r << -1.0;
  try {
    Controller c(mcpc::triple_integrator(105.0), p);
    FAIL() << "negative R accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("R is not positive definite"), std::string::npos)
        << e.what();
  }
}

// The horizon sizes the gain matrix (Nu x Ny horizon): INT_MAX overflowed Ny * horizon. It is
// bounded, and the bound itself still fits.
TEST(PreviewController, HorizonIsBounded) {
  auto p = table1_linear();
  p.horizon = std::numeric_limits<int>::max();
  try {
    Controller c(mcpc::triple_integrator(105.0), p);
    FAIL() << "horizon = INT_MAX accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("horizon = 2147483647"), std::string::npos) << e.what();
  }
  p.horizon = Controller::kMaxHorizon + 1;
  EXPECT_THROW(Controller(mcpc::triple_integrator(105.0), p), std::invalid_argument);
}

TEST(PreviewController, ControlAllocatesNothing) {
  const Controller c(mcpc::triple_integrator(105.0), table1_linear());
  Controller::References refs = Controller::References::Random(2, 400);
  const Eigen::Vector3d x(0.1, 0.2, 0.3);
  double acc = 0.0;
  mcpc::test::AllocationScope scope;
  for (int i = 0; i < 10; ++i)
    acc += c.control(x, refs)(0);
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_TRUE(std::isfinite(acc));
}

// K and the preview gains F_i of Table I's axes against an independent solution (60-digit
// Newton on the Riccati equation and the F_i recursion in mpmath, the tail folded into F_N:
// scripts/preview_gains_reference.py). Both columns of F_i: the position gains and the wrench
// (m c'', I alpha'') gains, which no other test compares with anything outside mcpc.
// Tolerances: K inherits P's 2e-14 (test_dare). F_i = S^-1 B' (A_c')^(i-1) C'Q is a product of
// i - 1 matrices with an error of ~2e-14 relative in A_c each, so F_i is good to about
// i * 2e-14 of the size of the gains, 8e-12 at i = 400; F_N's tail (I - A_c')^-1 multiplies that
// by cond(I - A_c) ~ 1.6e3. Errors are taken relative to the largest gain of the column
// (individual F_i cross zero).
TEST(PreviewController, GainsMatchAnIndependentHighPrecisionSolution) {
  const auto cases =
      mcpc::test::read_fixture(MCPC_SOURCE_DIR "/tests/fixtures/preview/preview_gains.txt");
  ASSERT_EQ(cases.size(), 3u);
  for (const auto& c : cases) {
    const auto& w = c.at("W");  // inertia, q_position, q_wrench, r, dt
    Controller::Params p;
    p.q = Eigen::Vector2d(w.at(1), w.at(2)).asDiagonal();
    p.r << w.at(3);
    p.dt = w.at(4);
    p.horizon = c.dims.at(0);
    const Controller ctl(mcpc::triple_integrator(w.at(0)), p);
    const auto& k = c.at("K");
    const Eigen::Vector3d k_ref(k.at(0), k.at(1), k.at(2));
    EXPECT_LT((ctl.feedback_gain().transpose() - k_ref).norm(), 2e-14 * k_ref.norm()) << c.name;
    double scale[2] = {0.0, 0.0};
    for (int i = 1; i <= p.horizon; ++i) {
      for (int col = 0; col < 2; ++col)
        scale[col] = std::max(scale[col], std::abs(ctl.preview_gain(i)(0, col)));
    }
    int checked = 0;
    for (const auto& [key, value] : c.values) {
      if (key[0] != 'F') continue;
      const int i = std::stoi(key.substr(1));
      const double tol = i == p.horizon ? 1.6e3 * i * 2e-14 : i * 2e-14;
      for (int col = 0; col < 2; ++col) {
        EXPECT_LT(std::abs(ctl.preview_gain(i)(0, col) - value.at(static_cast<size_t>(col))),
                  tol * scale[col])
            << c.name << " F_" << i << (col == 0 ? " position" : " wrench");
      }
      ++checked;
    }
    EXPECT_EQ(checked, 10) << c.name;
  }
}
