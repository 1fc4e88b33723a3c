// Damping control of the limb ends, eq. (15)-(16).
#include <gtest/gtest.h>

#include "common/vectors.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include "common/alloc_counter.hpp"
#include "mcpc/math/so3.hpp"
#include "mcpc/stabilizer/damping_control.hpp"

using mcpc::DampingControl;
using mcpc::DampingControlParams;
using mcpc::DampingGains;
using mcpc::DampingInput;
using mcpc::DampingOutput;
using mcpc::Limb;
using mcpc::Matrix3d;
using mcpc::Vector3d;
using mcpc::Vector6d;
namespace so3 = mcpc::so3;

namespace {
using mcpc::test::v6;
constexpr int kLF = mcpc::to_index(Limb::kLeftFoot);
constexpr int kRF = mcpc::to_index(Limb::kRightFoot);
constexpr int kLH = mcpc::to_index(Limb::kLeftHand);
}  // namespace

TEST(DampingControl, DefaultsAreTableII) {
  const DampingGains c = DampingGains::contact_phase();
  EXPECT_EQ(c.kd, v6(10000, 10000, 10000, 100, 100, 100));
  EXPECT_EQ(c.ks, v6(0, 0, 0, 0, 0, 2000));
  EXPECT_EQ(c.kf, v6(1, 1, 1, 1, 1, 0));
  const DampingGains n = DampingGains::non_contact_phase();
  EXPECT_EQ(n.kd, v6(300, 300, 300, 40, 40, 40));
  EXPECT_EQ(n.ks, v6(2250, 2250, 2250, 400, 400, 400));
  EXPECT_EQ(n.kf, Vector6d::Zero());
  const DampingControlParams p;
  for (int i = 0; i < p.num_limbs; ++i) {
    EXPECT_EQ(p.limbs[static_cast<std::size_t>(i)].contact.kd, c.kd);
    EXPECT_EQ(p.limbs[static_cast<std::size_t>(i)].non_contact.ks, n.ks);
  }
  // Per-limb overrides of the hands' contact linear K_d (Sec. V).
  const auto wall = DampingControlParams::wall_walking();
  const auto ladder = DampingControlParams::ladder();
  EXPECT_EQ(wall.limbs[kLH].contact.kd, v6(1000, 1000, 1000, 100, 100, 100));
  EXPECT_EQ(ladder.limbs[mcpc::to_index(Limb::kRightHand)].contact.kd,
            v6(50000, 50000, 50000, 100, 100, 100));
  EXPECT_EQ(ladder.limbs[kLF].contact.kd, c.kd);  // feet unchanged
}

TEST(DampingControl, SingleContactRule) {
  const DampingControl dc;
  const DampingGains c = DampingGains::contact_phase();
  const DampingGains n = DampingGains::non_contact_phase();
  // One limb in contact: its linear elements take the non-contact values.
  const DampingGains one = dc.effective_gains(kLF, true, 1);
  EXPECT_EQ(one.kd, v6(300, 300, 300, 100, 100, 100));
  EXPECT_EQ(one.ks, v6(2250, 2250, 2250, 0, 0, 2000));
  EXPECT_EQ(one.kf, v6(0, 0, 0, 1, 1, 0));
  // Two limbs in contact: contact values.
  const DampingGains two = dc.effective_gains(kLF, true, 2);
  EXPECT_EQ(two.kd, c.kd);
  EXPECT_EQ(two.kf, c.kf);
  // Non-contact limb: non-contact values whatever the count.
  EXPECT_EQ(dc.effective_gains(kRF, false, 1).ks, n.ks);
  // The rule can be disabled.
  DampingControlParams p;
  p.single_contact_rule = false;
  EXPECT_EQ(DampingControl(p).effective_gains(kLF, true, 1).kd, c.kd);
  // And update() applies it: the count is taken from the inputs.
  DampingControl d2;
  DampingInput in;
  in.dt = 0.002;
  in.limbs[kLF].in_contact = true;
  const DampingOutput& out = d2.output();
  ASSERT_EQ(d2.update(in).status, mcpc::DampingStatus::kOk);
  EXPECT_EQ(out.num_contacts, 1);
  EXPECT_EQ(out.limbs[kLF].gains.kd, one.kd);
}

// K_f = 0 (non-contact): dr[k+1] = dr[k] - dt K_s/K_d dr[k] = (1 - dt K_s/K_d) dr[k], so
// dr[k] = (1 - dt K_s/K_d)^k dr[0]: 1 - 0.002 * 7.5 = 0.985 (linear), 1 - 0.002 * 10 = 0.98
// (angular). For the angular part the increment is parallel to dr (equal ratios on the three
// axes), so the SO(3) composition of (16b) reduces to the same scalar recursion.
TEST(DampingControl, ConvergesAtTheDiscreteRateWhenKfIsZero) {
  DampingControl dc;
  const Vector6d dr0 = v6(0.01, -0.02, 0.03, 0.05, -0.04, 0.02);
  dc.set_displacement(kLH, dr0);
  DampingInput in;
  in.dt = 0.002;
  in.limbs[kLH].desired_rotation = so3::from_euler_zyx(Vector3d(0.3, 0.2, -1.0));
  in.limbs[kLH].measured_wrench = v6(50, 50, 50, 5, 5, 5);  // ignored: K_f = 0
  const DampingOutput& out = dc.output();
  for (int k = 1; k <= 300; ++k) {
    ASSERT_EQ(dc.update(in).status, mcpc::DampingStatus::kOk);
    const double lin = std::pow(0.985, k), ang = std::pow(0.98, k);
    const Vector6d expected = (Vector6d() << lin * dr0.head<3>(), ang * dr0.tail<3>()).finished();
    ASSERT_LT((out.limbs[kLH].displacement - expected).norm(), 1e-14 * (1 + k)) << "k = " << k;
  }
  // After 0.6 s the linear part is at 0.985^300 = 1.07 % of the start; continuous time would give
  // exp(-7.5 * 0.6) = 1.11 %: the discrete rate is the Euler approximation of exp(-K_s/K_d t).
  EXPECT_NEAR(out.limbs[kLH].displacement.head<3>().norm() / dr0.head<3>().norm(),
              std::exp(-7.5 * 0.6), 0.001);
}

// Constant wrench error e: the fixed point of (16a) is K_s dr = K_f e, and of (16b) exp(dt
// dr-dot) = I, i.e. dr-dot = 0, the same condition. So dr -> K_f e / K_s.
TEST(DampingControl, SteadyStateDisplacementUnderConstantWrenchError) {
  DampingControlParams p;
  DampingGains g;
  g.kd = v6(300, 300, 300, 40, 40, 40);
  g.ks = v6(2250, 2250, 2250, 400, 400, 400);
  g.kf = v6(1, 1, 1, 0.5, 0.5, 0.5);
  p.limbs[kRF].contact = g;
  p.single_contact_rule = false;
  DampingControl dc(p);
  DampingInput in;
  in.dt = 0.002;
  in.limbs[kRF].in_contact = true;
  in.limbs[kRF].desired_rotation = so3::from_euler_zyx(Vector3d(-0.2, 0.1, 0.4));
  in.limbs[kRF].measured_wrench = v6(130, -15, 545, 14, -2, 31);
  in.limbs[kRF].desired_wrench = v6(100, 0, 500, 10, 0, 30);
  const DampingOutput& out = dc.output();
  for (int k = 0; k < 5000; ++k)
    dc.update(in);  // 10 s, ~ 75 time constants
  const Vector6d e = in.limbs[kRF].measured_wrench - in.limbs[kRF].desired_wrench;
  const Vector6d expected = g.kf.cwiseProduct(e).cwiseQuotient(g.ks);
  EXPECT_LT((out.limbs[kRF].displacement - expected).norm(), 1e-12);
  // Table II contact phase: yaw has K_f = 0 and K_s = 2000, so it returns to zero (at the rate
  // 1 - dt 2000/100 = 0.96 per step). Roll/pitch moments are matched here: with K_s = 0 a
  // roll/pitch error would integrate without bound and, through the non-commuting composition
  // (16b), leak into yaw.
  DampingControl paper;
  paper.set_displacement(kRF, v6(0, 0, 0, 0, 0, 0.1));
  in.limbs[kLF].in_contact = true;  // two contacts: no single-contact rule
  in.limbs[kRF].measured_wrench.segment<2>(3) = in.limbs[kRF].desired_wrench.segment<2>(3);
  for (int k = 0; k < 2000; ++k)
    paper.update(in);
  EXPECT_LT(std::abs(paper.output().limbs[kRF].displacement[5]), 1e-12);
}

// (16b): the increment composes on the left. In world terms R^c[k+1] = exp(dt R^d dr-dot_A) R^c[k]
// (exp(R a) = R exp(a) R^T); check against that, computed independently of the implementation.
TEST(DampingControl, AngularUpdateIsTheSo3CompositionOf16b) {
  DampingControl dc;
  const Vector6d dr0 = v6(0.0, 0.0, 0.0, 0.3, -0.2, 0.1);
  dc.set_displacement(kLF, dr0);
  DampingInput in;
  in.dt = 0.002;
  in.limbs[kLF].in_contact = true;
  in.limbs[kRF].in_contact = true;
  const Matrix3d rd = so3::from_euler_zyx(Vector3d(0.2, -0.1, 0.5));
  const Vector3d pd(0.1, 0.2, 0.0);
  in.limbs[kLF].desired_rotation = rd;
  in.limbs[kLF].desired_position = pd;
  in.limbs[kLF].measured_wrench = v6(0, 0, 600, 20, -30, 5);
  in.limbs[kLF].desired_wrench = v6(0, 0, 500, -10, 0, 0);
  const DampingOutput& out = dc.output();
  ASSERT_EQ(dc.update(in).status, mcpc::DampingStatus::kOk);
  // Contact phase, two contacts: dr-dot_A = (K_f e - K_s dr) / K_d with K_d = 100,
  // K_f = (1, 1, 0), K_s = (0, 0, 2000): ((30 - 0)/100, (-30 - 0)/100, (0 - 2000*0.1)/100).
  const Vector3d rate(0.3, -0.3, -2.0);
  const Matrix3d rc0 = rd * so3::exp(dr0.tail<3>());
  const Matrix3d rc1_expected = so3::exp(in.dt * (rd * rate)) * rc0;
  EXPECT_LT((out.limbs[kLF].compliance_rotation - rc1_expected).norm(), 1e-14);
  // Linear: K_f/K_d * (0, 0, 100) = (0, 0, 0.01) m/s in the limb frame, for one step of 2 ms.
  const Vector3d pc_expected = pd + rd * Vector3d(0.0, 0.0, 0.01 * in.dt);
  EXPECT_LT((out.limbs[kLF].compliance_position - pc_expected).norm(), 1e-15);
  // The world displacement is the paper's [p^c - p^d; log(R^c R^d^T)].
  EXPECT_LT((out.limbs[kLF].displacement_world.tail<3>() -
             so3::log(out.limbs[kLF].compliance_rotation * rd.transpose()))
                .norm(),
            1e-13);
  // The test discriminates: an additive update dr_A + dt dr-dot_A is off by far more than 1e-14.
  const Vector3d additive = dr0.tail<3>() + in.dt * rate;
  EXPECT_GT((out.limbs[kLF].displacement.tail<3>() - additive).norm(), 1e-6);
}

// Random cases: one update equals the paper's world-frame (16) with the limb-frame rates rotated
// to world, dr_w[k+1] = log(exp(dt R^d dr-dot) exp(dr_w[k])), and the reported poses agree with
// the reported displacement.
TEST(DampingControl, RandomCasesMatchTheWorldFrameForm) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto rv = [&](double s) { return Vector3d(s * u(rng), s * u(rng), s * u(rng)); };
  for (int trial = 0; trial < 500; ++trial) {
    DampingControl dc;
    const int limb = trial % 4;
    Vector6d dr0;
    dr0 << rv(0.05), rv(0.5);
    dc.set_displacement(limb, dr0);
    DampingInput in;
    in.dt = 0.002;
    for (int i = 0; i < 4; ++i)
      in.limbs[static_cast<std::size_t>(i)].in_contact = (trial / 4) % 2;
    auto& li = in.limbs[static_cast<std::size_t>(limb)];
    li.desired_position = rv(1.0);
    li.desired_rotation = so3::exp(rv(2.0));
    li.measured_wrench << rv(300.0), rv(30.0);
    li.desired_wrench << rv(300.0), rv(30.0);
    const DampingOutput& out = dc.output();
    ASSERT_EQ(dc.update(in).status, mcpc::DampingStatus::kOk);
    const auto& lo = out.limbs[static_cast<std::size_t>(limb)];
    const DampingGains& g = lo.gains;
    const Vector6d rate =
        (g.kf.cwiseProduct(li.measured_wrench - li.desired_wrench) - g.ks.cwiseProduct(dr0))
            .cwiseQuotient(g.kd);
    const Matrix3d& rd = li.desired_rotation;
    const Vector3d lin_w = rd * (dr0.head<3>() + in.dt * rate.head<3>());
    const Vector3d ang_w =
        so3::log(so3::exp(in.dt * (rd * rate.tail<3>())) * so3::exp(rd * dr0.tail<3>()));
    EXPECT_LT((lo.displacement_world.head<3>() - lin_w).norm(), 1e-14);
    EXPECT_LT((lo.displacement_world.tail<3>() - ang_w).norm(), 1e-12);
    EXPECT_LT((lo.compliance_position - li.desired_position - lin_w).norm(), 1e-14);
    EXPECT_LT((lo.compliance_rotation - so3::exp(ang_w) * rd).norm(), 1e-12);
  }
}

// A measured normal force above the desired one moves the limb end back along its own z axis
// (out of the surface), here for a hand on a wall whose contact normal points along world -x.
TEST(DampingControl, ExcessForceRetractsAlongTheContactNormal) {
  DampingControl dc(DampingControlParams::wall_walking());
  DampingInput in;
  in.dt = 0.002;
  in.limbs[kLF].in_contact = true;
  in.limbs[kLH].in_contact = true;
  const Matrix3d rd = so3::exp(Vector3d(0.0, -M_PI / 2, 0.0));  // limb z = world -x
  in.limbs[kLH].desired_rotation = rd;
  in.limbs[kLH].desired_wrench = v6(0, 0, 30, 0, 0, 0);
  in.limbs[kLH].measured_wrench = v6(0, 0, 40, 0, 0, 0);
  const DampingOutput& out = dc.output();
  dc.update(in);
  // K_f/K_d = 1/1000 (wall walking hands): 10 N -> 0.01 m/s -> 2e-5 m along world -x.
  EXPECT_LT((out.limbs[kLH].compliance_position - Vector3d(-2e-5, 0, 0)).norm(), 1e-15);
}

// Switching phase changes gains only: the compliance pose is continuous. Before the switch the
// limb accumulates a displacement under a wrench error; after it (non-contact, K_f = 0) the first
// step moves the pose by dt * K_s/K_d * |dr| only.
TEST(DampingControl, NoJumpOnPhaseChange) {
  DampingControl dc;
  DampingInput in;
  in.dt = 0.002;
  in.limbs[kLF].in_contact = true;
  in.limbs[kRF].in_contact = true;
  in.limbs[kRF].desired_rotation = so3::from_euler_zyx(Vector3d(0.1, 0.0, 0.7));
  in.limbs[kRF].measured_wrench = v6(40, -20, 900, 10, -8, 3);
  in.limbs[kRF].desired_wrench = v6(0, 0, 500, 0, 0, 0);
  // The left foot, which stays in contact, carries a wrench error too, so that the gain change
  // of the single-contact rule below acts on a displacement and a wrench error of its own.
  in.limbs[kLF].desired_rotation = so3::from_euler_zyx(Vector3d(-0.1, 0.05, 0.2));
  in.limbs[kLF].measured_wrench = v6(-30, 25, 700, -6, 4, 2);
  in.limbs[kLF].desired_wrench = v6(0, 0, 500, 0, 0, 0);
  const DampingOutput& out = dc.output();
  for (int k = 0; k < 500; ++k)
    dc.update(in);
  const DampingOutput before = out;
  const double lin = before.limbs[kRF].displacement.head<3>().norm();
  ASSERT_GT(lin, 0.01);  // a sizeable displacement exists (~0.04 m)
  // Contact -> non-contact (lift-off) of the right foot: now one contact (left foot).
  in.limbs[kRF].in_contact = false;
  in.limbs[kRF].measured_wrench.setZero();
  in.limbs[kRF].desired_wrench.setZero();
  dc.update(in);
  const Vector3d jump = out.limbs[kRF].compliance_position - before.limbs[kRF].compliance_position;
  EXPECT_NEAR(jump.norm(), in.dt * 2250.0 / 300.0 * lin, 1e-12);
  const double ang_jump = so3::log(out.limbs[kRF].compliance_rotation *
                                   before.limbs[kRF].compliance_rotation.transpose())
                              .norm();
  EXPECT_LE(ang_jump, in.dt * 10.0 * before.limbs[kRF].displacement.tail<3>().norm() + 1e-12);
  // Non-contact -> contact (touch-down): first step moves by dt * K_f/K_d |e| at most.
  in.limbs[kRF].in_contact = true;
  const DampingOutput before2 = out;
  dc.update(in);
  const Vector3d jump2 =
      out.limbs[kRF].compliance_position - before2.limbs[kRF].compliance_position;
  const Vector3d e = (in.limbs[kRF].measured_wrench - in.limbs[kRF].desired_wrench).head<3>();
  EXPECT_NEAR(jump2.norm(), in.dt * e.norm() / 10000.0, 1e-12);
  // Two contacts -> one contact for the left foot: the single-contact rule gives its linear axes
  // the non-contact gains (K_d 300, K_s 2250, K_f 0), nothing else changes. Its displacement is
  // kept, so the first step moves it by dt K_s/K_d |dr_L| = 0.015 |dr_L| exactly (K_f = 0: the
  // wrench error no longer acts), and not back to p^d.
  const DampingOutput before3 = out;
  const Vector6d dr_before = dc.displacement(kLF);
  const Vector3d dr_l = dr_before.head<3>();
  ASSERT_GT(dr_l.norm(), 0.01);  // ~0.02 m after 1 s of a 203 N error at K_f/K_d = 1e-4
  in.limbs[kRF].in_contact = false;
  dc.update(in);
  const Vector3d lf_jump =
      out.limbs[kLF].compliance_position - before3.limbs[kLF].compliance_position;
  const Matrix3d lf_rot = in.limbs[kLF].desired_rotation;
  EXPECT_LT((lf_jump - lf_rot * (-in.dt * 2250.0 / 300.0 * dr_l)).norm(), 1e-12);
  EXPECT_EQ(out.limbs[kLF].gains.kd.head<3>(), Vector3d::Constant(300.0));
  // The angular axes keep the contact gains (K_d 100, K_f (1, 1, 0), K_s (0, 0, 2000)):
  // R^c turns by exactly dt |dr-dot_A| (eq. 16b: R^c' R^c^T = R^d exp(dt dr-dot_A) R^d^T).
  const Vector6d e_lf = in.limbs[kLF].measured_wrench - in.limbs[kLF].desired_wrench;
  const Vector3d ang_rate = Vector3d(e_lf(3), e_lf(4), -2000.0 * dr_before(5)) / 100.0;
  EXPECT_NEAR(so3::log(out.limbs[kLF].compliance_rotation *
                       before3.limbs[kLF].compliance_rotation.transpose())
                  .norm(),
              in.dt * ang_rate.norm(), 1e-12);
}

TEST(DampingControl, InvalidInputHoldsState) {
  DampingControl dc;
  const Vector6d dr0 = v6(0.01, 0, 0, 0, 0, 0.02);
  dc.set_displacement(kLH, dr0);
  DampingInput in;
  in.dt = 0.0;
  const DampingOutput& out = dc.output();
  EXPECT_EQ(dc.update(in).status, mcpc::DampingStatus::kInvalidTimeStep);
  EXPECT_EQ(dc.displacement(kLH), dr0);
  EXPECT_LT((out.limbs[kLH].compliance_position - Vector3d(0.01, 0, 0)).norm(), 1e-15);
  in.dt = 0.002;
  in.limbs[kRF].measured_wrench[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(dc.update(in).status, mcpc::DampingStatus::kNonFiniteInput);
  EXPECT_EQ(out.failed_limb, kRF);
  EXPECT_EQ(dc.displacement(kLH), dr0);
}

// A finite wrench error so large that the rate overflows (1e300 N m: the angle dt * rate squared
// is inf, so exp() gives NaN) left a NaN displacement behind until reset(); a finite matrix that
// is not a rotation (1e300 I) did the same through the limb frame. Neither may change the state.
TEST(DampingControl, OverflowAndNonRotationsLeaveTheStateUnchanged) {
  DampingControl dc;
  const Vector6d dr0 = v6(0.01, 0, 0, 0, 0, 0.02);
  dc.set_displacement(kLF, dr0);
  DampingInput in;
  in.dt = 0.002;
  in.limbs[kLF].in_contact = true;
  in.limbs[kLF].measured_wrench = v6(0, 0, 0, 1e300, 0, 0);
  const DampingOutput& out = dc.output();
  EXPECT_EQ(dc.update(in).status, mcpc::DampingStatus::kNonFiniteResult);
  EXPECT_EQ(out.failed_limb, kLF);
  EXPECT_EQ(dc.displacement(kLF), dr0);
  for (int l = 0; l < mcpc::kNumStandardLimbs; ++l) {
    EXPECT_TRUE(out.limbs[static_cast<std::size_t>(l)].compliance_position.allFinite()) << l;
    EXPECT_TRUE(out.limbs[static_cast<std::size_t>(l)].compliance_rotation.allFinite()) << l;
  }
  in.limbs[kLF].measured_wrench.setZero();
  in.limbs[kLH].desired_rotation = 1e300 * Matrix3d::Identity();
  EXPECT_EQ(dc.update(in).status, mcpc::DampingStatus::kInvalidRotation);
  EXPECT_EQ(out.failed_limb, kLH);
  EXPECT_EQ(dc.displacement(kLF), dr0);
  EXPECT_TRUE(out.limbs[kLF].compliance_position.allFinite());
  // Back to valid input: the state moves on from where it was.
  in.limbs[kLH].desired_rotation.setIdentity();
  EXPECT_EQ(dc.update(in).status, mcpc::DampingStatus::kOk);
  EXPECT_TRUE(dc.displacement(kLF).allFinite());
}

TEST(DampingControl, DisplacementCap) {
  DampingControlParams p;
  p.max_linear_displacement = 0.02;
  p.max_angular_displacement = 0.1;
  DampingControl dc(p);
  DampingInput in;
  in.dt = 0.002;
  in.limbs[kLF].in_contact = true;
  in.limbs[kRF].in_contact = true;
  in.limbs[kLF].measured_wrench = v6(0, 0, 5000, 100, 0, 0);
  for (int k = 0; k < 2000; ++k)
    dc.update(in);
  EXPECT_NEAR(dc.displacement(kLF).head<3>().norm(), 0.02, 1e-12);
  EXPECT_NEAR(dc.displacement(kLF).tail<3>().norm(), 0.1, 1e-12);
}

TEST(DampingControl, InvalidParamsThrowNamingTheField) {
  DampingControlParams p;
  p.limbs[kLH].contact.kd[1] = 0.0;  // divides
  try {
    DampingControl dc(p);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("limbs[2].contact.kd[1]"), std::string::npos) << e.what();
  }
  p = DampingControlParams{};
  p.limbs[kLF].non_contact.ks[0] = -1.0;
  EXPECT_THROW(DampingControl{p}, std::invalid_argument);
  p = DampingControlParams{};
  p.limbs[kLF].contact.kf[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(DampingControl{p}, std::invalid_argument);
  p = DampingControlParams{};
  p.num_limbs = mcpc::kMaxLimbs + 1;
  EXPECT_THROW(DampingControl{p}, std::invalid_argument);
}

TEST(DampingControl, UpdateDoesNotAllocate) {
  DampingControl dc(DampingControlParams::ladder());
  DampingInput in;
  in.dt = 0.002;
  for (int i = 0; i < 4; ++i) {
    in.limbs[static_cast<std::size_t>(i)].in_contact = i != 1;
    in.limbs[static_cast<std::size_t>(i)].measured_wrench = v6(1, 2, 300, 4, 5, 6);
  }
  mcpc::test::AllocationScope scope;
  for (int k = 0; k < 100; ++k)
    dc.update(in);
  EXPECT_EQ(scope.count(), 0u);
}

TEST(WrenchFrames, WorldToLimbAndBack) {
  const Matrix3d r = so3::from_euler_zyx(Vector3d(0.0, 0.0, M_PI / 2));  // limb x = world y
  const Vector3d p(1.0, 0.0, 0.0);
  // A pure force (0, 10, 0) through p has moment p x f = (0, 0, 10) about the world origin.
  const Vector6d w_world = v6(0, 10, 0, 0, 0, 10);
  const Vector6d w_limb = mcpc::world_wrench_to_limb_frame(w_world, p, r);
  EXPECT_LT((w_limb - v6(10, 0, 0, 0, 0, 0)).norm(), 1e-14);
  EXPECT_LT((mcpc::limb_wrench_to_world_frame(w_limb, p, r) - w_world).norm(), 1e-14);
}
