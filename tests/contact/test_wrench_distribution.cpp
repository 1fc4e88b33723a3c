// Wrench projection / distribution over contact sets (eq. 9-10, 13-14).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>

#include "common/alloc_counter.hpp"
#include "mcpc/contact/nnls.hpp"
#include "mcpc/contact/wrench_distribution.hpp"
#include "paper_contact_sets.hpp"

namespace {

using namespace mcpc;
using namespace mcpc::contact;

ContactWrenchSolverParams unregularized() {
  ContactWrenchSolverParams p;
  p.regularization = 0.0;
  return p;
}

// The full G of a contact set about `point` (eq. 8), assembled independently of the solver.
Eigen::MatrixXd full_g(const ContactSet& set, const Vector3d& point) {
  Eigen::MatrixXd g(6, set.num_generators());
  int col = 0;
  for (int i = 0; i < set.size(); ++i) {
    const int n = set[i].num_generators();
    set[i].world_generators(point, g.block(0, col, 6, n));
    col += n;
  }
  return g;
}

Eigen::VectorXd random_lambda(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 20.0);
  Eigen::VectorXd l(n);
  for (int j = 0; j < n; ++j)
    l(j) = u(rng);
  return l;
}

// Moment of `w` (about `from`) re-expressed about `to`.
Vector6d shift_moment(const Vector6d& w, const Vector3d& from, const Vector3d& to) {
  Vector6d out = w;
  out.tail<3>() += (from - to).cross(w.head<3>());
  return out;
}

void expect_consistent(const ContactSet& set, const WrenchResult& sol) {
  // Per-contact wrenches sum to the resultant, local = R^T world, and each lies in its cone.
  Vector6d sum = Vector6d::Zero();
  for (int i = 0; i < sol.num_contacts; ++i) {
    const ContactWrench& cw = sol.contacts[static_cast<std::size_t>(i)];
    const Contact* c = set.find(cw.limb);
    ASSERT_NE(c, nullptr);
    EXPECT_LE((c->world_to_local(cw.world) - cw.local).norm(), 1e-10 * (1.0 + cw.world.norm()));
    EXPECT_LE((c->local_wrench(sol.lambda_of(cw)) - cw.local).norm(),
              1e-10 * (1.0 + cw.local.norm()));
    EXPECT_TRUE(c->contains(cw.local, 1e-9 * (1.0 + cw.local.norm()))) << "limb " << cw.limb;
    sum += shift_moment(cw.world, c->position(), sol.moment_point);
  }
  EXPECT_LE((sum - sol.resultant).norm(), 1e-10 * (1.0 + sum.norm()));
  EXPECT_LE((sol.desired - sol.resultant - sol.residual).norm(),
            1e-10 * (1.0 + sol.desired.norm()));
  EXPECT_GE(sol.lambda.head(sol.num_columns).minCoeff(), 0.0);
}

TEST(WrenchDistribution, FeasibleWrenchIsReproduced) {
  std::mt19937 rng(2);
  for (const auto& make : {scenes::scene_a, scenes::scene_b, scenes::scene_c}) {
    scenes::PaperScene s = make();
    const Eigen::MatrixXd g = full_g(s.contacts, s.com);
    for (int t = 0; t < 20; ++t) {
      const Eigen::VectorXd l0 = random_lambda(static_cast<int>(g.cols()), rng);
      const Vector6d w = g * l0;
      ContactWrenchSolver exact(unregularized());
      const WrenchResult& se = exact.solve(s.contacts, w, s.com);
      ASSERT_EQ(se.status, WrenchStatus::kConverged);
      EXPECT_LE(se.residual.norm(), 1e-10 * w.norm());
      expect_consistent(s.contacts, se);
      // Regularized: ||r||^2 + eps ||lambda||^2 <= eps ||l0||^2 since l0 is feasible.
      ContactWrenchSolver reg;
      const WrenchResult& sr = reg.solve(s.contacts, w, s.com);
      ASSERT_EQ(sr.status, WrenchStatus::kConverged);
      EXPECT_LE(sr.residual.norm(), std::sqrt(reg.params().regularization) * l0.norm());
      EXPECT_LE(sr.lambda.head(sr.num_columns).norm(), l0.norm() * (1.0 + 1e-12));
      expect_consistent(s.contacts, sr);
    }
  }
}

TEST(WrenchDistribution, SurfaceContactsCannotPullGraspsCan) {
  scenes::PaperScene c = scenes::scene_c();
  Vector6d pull = Vector6d::Zero();
  pull(2) = -400.0;  // the environment pulling the robot down
  // Feet only (surface contacts): the best they can do is no force at all.
  ContactSet feet(8);
  feet.add(*c.contacts.find(to_index(Limb::kLeftFoot)));
  feet.add(*c.contacts.find(to_index(Limb::kRightFoot)));
  for (const double eps : {0.0, 1e-6}) {
    ContactWrenchSolverParams p;
    p.regularization = eps;
    ContactWrenchSolver solver(p);
    const WrenchResult& sf = solver.solve(feet, pull, c.com);
    ASSERT_EQ(sf.status, WrenchStatus::kConverged);
    EXPECT_GE(sf.resultant(2), -1e-9);
    EXPECT_GT(sf.residual.norm(), 0.9 * pull.norm());
    // None of the pull can be produced: the relative residual is |residual| / |w| (W = I).
    EXPECT_NEAR(sf.relative_residual, sf.residual.norm() / pull.norm(), 1e-12);
    EXPECT_GT(sf.relative_residual, 0.9);
    EXPECT_LE(sf.relative_residual, 1.0);
    // Hands grasping rungs pull the robot down exactly.
    ContactSet hands(8);
    hands.add(*c.contacts.find(to_index(Limb::kLeftHand)));
    hands.add(*c.contacts.find(to_index(Limb::kRightHand)));
    const WrenchResult& sh = solver.solve(hands, pull, c.com);
    ASSERT_EQ(sh.status, WrenchStatus::kConverged);
    EXPECT_LE(sh.residual.norm(), eps == 0.0 ? 1e-10 * pull.norm() : 1e-3 * pull.norm());
    EXPECT_LE(sh.relative_residual, eps == 0.0 ? 1e-10 : 1e-3);
    expect_consistent(hands, sh);
  }
}

TEST(WrenchDistribution, InvariantToTranslationAndMomentPointForFeasibleWrenches) {
  std::mt19937 rng(8);
  scenes::PaperScene s = scenes::scene_c();
  const Eigen::MatrixXd g = full_g(s.contacts, s.com);
  const Vector6d w = g * random_lambda(static_cast<int>(g.cols()), rng);
  ContactWrenchSolver solver;
  const WrenchResult base = solver.solve(s.contacts, w, s.com);
  ASSERT_EQ(base.status, WrenchStatus::kConverged);

  // Translate the whole scene far away: identical lambda (numerics do not depend on where the
  // robot stands because moments are formed relative to the moment point).
  const Vector3d offset(370.0, -120.0, 50.0);
  ContactSet moved = s.contacts;
  for (int i = 0; i < moved.size(); ++i) {
    moved[i].set_pose(moved[i].rotation(), moved[i].position() + offset);
  }
  ContactWrenchSolver solver2;
  const WrenchResult& far = solver2.solve(moved, w, s.com + offset);
  ASSERT_EQ(far.status, WrenchStatus::kConverged);
  EXPECT_LE((far.lambda.head(far.num_columns) - base.lambda.head(base.num_columns)).norm(),
            1e-9 * base.lambda.head(base.num_columns).norm());

  // The same physical wrench about another point is reproduced, for the unregularized problem
  // exactly and with the same resultant.
  for (const Vector3d& point : {Vector3d(0.0, 0.0, 0.0), Vector3d(0.5, -0.3, 1.8)}) {
    ContactWrenchSolver e1(unregularized()), e2(unregularized());
    const WrenchResult& a = e1.solve(s.contacts, w, s.com);
    const WrenchResult& b = e2.solve(s.contacts, shift_moment(w, s.com, point), point);
    ASSERT_EQ(a.status, WrenchStatus::kConverged);
    ASSERT_EQ(b.status, WrenchStatus::kConverged);
    EXPECT_LE((shift_moment(b.resultant, point, s.com) - a.resultant).norm(), 1e-9 * w.norm());
    // Per-limb wrenches reproduce the same physical resultant.
    Vector6d sum = Vector6d::Zero();
    for (int i = 0; i < b.num_contacts; ++i) {
      const ContactWrench& cw = b.contacts[static_cast<std::size_t>(i)];
      sum += shift_moment(cw.world, s.contacts.find(cw.limb)->position(), s.com);
    }
    EXPECT_LE((sum - w).norm(), 1e-9 * w.norm());
  }
}

TEST(WrenchDistribution, WarmAndColdAgreeOverCycles) {
  scenes::PaperScene s = scenes::scene_c();
  ContactWrenchSolver warm, cold;
  const Matrix3d r0 = s.contacts[0].rotation();
  const Vector3d p0 = s.contacts[0].position();
  int warm_iters = 0, cold_iters = 0;
  for (int k = 0; k < 400; ++k) {
    const double t = 0.002 * k;
    s.contacts.set_pose(to_index(Limb::kLeftFoot), r0,
                        p0 + Vector3d(0, 0, 0.02 * std::sin(20.0 * t)));
    // Large swings so the wrench leaves the cone and the active set changes.
    const Vector6d w = scenes::support_wrench(
        Vector3d(3.0 * std::sin(5.0 * t), 2.0 * std::cos(4.0 * t), 4.0 * std::sin(3.0 * t)),
        Vector3d(80.0 * std::sin(7.0 * t), 60.0 * std::cos(6.0 * t), 20.0 * std::sin(2.0 * t)));
    const WrenchResult& a = warm.solve(s.contacts, w, s.com);
    cold.reset_warm_start();
    const WrenchResult& b = cold.solve(s.contacts, w, s.com);
    ASSERT_EQ(a.status, WrenchStatus::kConverged);
    ASSERT_EQ(b.status, WrenchStatus::kConverged);
    if (k > 0) {
      EXPECT_TRUE(a.warm_started);
    }
    EXPECT_FALSE(b.warm_started);
    warm_iters += a.iterations;
    cold_iters += b.iterations;
    const double scale = b.lambda.head(b.num_columns).norm();
    EXPECT_LE((a.lambda.head(a.num_columns) - b.lambda.head(b.num_columns)).norm(), 1e-8 * scale)
        << k;
  }
  EXPECT_LT(warm_iters, cold_iters);
}

// Warm starting is for an unchanged layout (limbs and column counts). Two contact sets with the
// same count and the same columns per contact but another limb in the second slot (right foot
// lifted, left hand placed with a palm of the same 4 x 4 generators) must start cold; its
// solution is then the one a fresh solver finds, and the next solve on the same layout is warm.
// A contact switch keeps the warm start of the contacts that stay: here the left foot stays and
// the right foot is replaced by the left hand (same column count, so a layout compared by counts
// alone would hand the hand the foot's support). The switched solve is warm and converges to the
// lambda of a fresh cold solve (the regularized problem is strictly convex: one minimizer, to
// the KKT tolerance). (This wrench asks the hand for more than its cone gives: both need over ten
// steps, the seed saves nothing here; SwappedContactsKeepTheirOwnSupport shows what it saves.)
TEST(WrenchDistribution, SwitchKeepsTheWarmStartOfTheContactsThatStay) {
  scenes::PaperScene b = scenes::scene_b();
  ContactSet feet(4), foot_hand(4);
  feet.add(*b.contacts.find(to_index(Limb::kLeftFoot)));
  feet.add(*b.contacts.find(to_index(Limb::kRightFoot)));
  foot_hand.add(*b.contacts.find(to_index(Limb::kLeftFoot)));
  foot_hand.add(*b.contacts.find(to_index(Limb::kLeftHand)));
  ASSERT_EQ(feet[1].num_generators(), foot_hand[1].num_generators());
  const Vector6d w = scenes::support_wrench(Vector3d(5.0, 0.0, 0.0), Vector3d(0.0, 10.0, 0.0));
  ContactWrenchSolver solver, fresh;
  ASSERT_EQ(solver.solve(feet, w, b.com).status, WrenchStatus::kConverged);
  ASSERT_TRUE(solver.solve(feet, w, b.com).warm_started);  // same layout: warm
  const WrenchResult& switched = solver.solve(foot_hand, w, b.com);
  EXPECT_TRUE(switched.warm_started);
  const Eigen::VectorXd lambda = switched.lambda.head(switched.num_columns);
  const WrenchResult& reference = fresh.solve(foot_hand, w, b.com);
  ASSERT_EQ(switched.status, WrenchStatus::kConverged);
  ASSERT_FALSE(reference.warm_started);
  EXPECT_LE((lambda - reference.lambda.head(reference.num_columns)).norm(),
            1e-8 * reference.lambda.head(reference.num_columns).norm());
  EXPECT_TRUE(solver.solve(foot_hand, w, b.com).warm_started);
  // After reset_warm_start() nothing is carried over, not even across a switch.
  solver.reset_warm_start();
  EXPECT_FALSE(solver.solve(feet, w, b.com).warm_started);
}

// warm_start_from(): a solver whose last layout was another one (the ladder's two hands only)
// starts from another solver's solution on the new set (here its own projection of a nearby
// wrench): the solve is warm, one Newton step where its own mapped seed (the feet new, all their
// columns passive) and a cold start take more, and the lambda is a fresh cold solve's to the KKT
// tolerance. same_layout() tells when this is needed. A solution without columns is ignored.
TEST(WrenchDistribution, WarmStartFromAnotherSolversSolution) {
  scenes::PaperScene c = scenes::scene_c();
  ContactSet hands(4);
  hands.add(*c.contacts.find(to_index(Limb::kLeftHand)));
  hands.add(*c.contacts.find(to_index(Limb::kRightHand)));
  const Vector6d wp = scenes::support_wrench(Vector3d(3.0, 0.0, 0.0), Vector3d(0.0, 4.0, 0.0));
  const Vector6d wd = scenes::support_wrench(Vector3d(3.2, 0.1, 0.0), Vector3d(0.0, 4.1, 0.0));
  ContactWrenchSolver projector, seeded, mapped, fresh;
  const WrenchResult& proj = projector.solve(c.contacts, wp, c.com);
  ASSERT_EQ(proj.status, WrenchStatus::kConverged);
  for (ContactWrenchSolver* s : {&seeded, &mapped}) {
    s->solve(hands, scenes::support_wrench(Vector3d::Zero(), Vector3d::Zero()), c.com);
    EXPECT_TRUE(s->same_layout(hands));
    EXPECT_FALSE(s->same_layout(c.contacts));
  }
  seeded.warm_start_from(WrenchResult{});  // nothing to start from: ignored
  EXPECT_FALSE(seeded.same_layout(c.contacts));
  seeded.warm_start_from(proj);
  EXPECT_TRUE(seeded.same_layout(c.contacts));
  const WrenchResult& a = seeded.solve(c.contacts, wd, c.com);
  const WrenchResult& b = mapped.solve(c.contacts, wd, c.com);
  const WrenchResult& r = fresh.solve(c.contacts, wd, c.com);
  ASSERT_EQ(a.status, WrenchStatus::kConverged);
  ASSERT_EQ(r.status, WrenchStatus::kConverged);
  EXPECT_TRUE(a.warm_started);
  EXPECT_EQ(a.iterations, 1);
  EXPECT_GT(b.iterations, a.iterations);
  EXPECT_GT(r.iterations, a.iterations);
  EXPECT_LE((a.lambda.head(a.num_columns) - r.lambda.head(r.num_columns)).norm(),
            1e-8 * r.lambda.head(r.num_columns).norm());
}

// The same two feet listed in the other order: each keeps its own support (mapped by limb, not by
// position), so with a wrench that loads them differently the first solve after the swap is one
// Newton step, like a solve of an unchanged layout. Positional reuse would hand each foot the
// other's support and need more steps.
TEST(WrenchDistribution, SwappedContactsKeepTheirOwnSupport) {
  scenes::PaperScene b = scenes::scene_b();
  ContactSet lr(4), rl(4);
  lr.add(*b.contacts.find(to_index(Limb::kLeftFoot)));
  lr.add(*b.contacts.find(to_index(Limb::kRightFoot)));
  rl.add(*b.contacts.find(to_index(Limb::kRightFoot)));
  rl.add(*b.contacts.find(to_index(Limb::kLeftFoot)));
  // Lateral force and a roll moment: one foot's outer edge, the other's inner edge.
  const Vector6d w = scenes::support_wrench(Vector3d(0.0, 2.5, 0.0), Vector3d(40.0, 5.0, 0.0));
  ContactWrenchSolver solver, fresh;
  ASSERT_EQ(solver.solve(lr, w, b.com).status, WrenchStatus::kConverged);
  ASSERT_EQ(solver.solve(lr, w, b.com).iterations, 1);
  const WrenchResult& swapped = solver.solve(rl, w, b.com);
  ASSERT_EQ(swapped.status, WrenchStatus::kConverged);
  EXPECT_TRUE(swapped.warm_started);
  EXPECT_EQ(swapped.iterations, 1);
  const Eigen::VectorXd lambda = swapped.lambda.head(swapped.num_columns);
  const WrenchResult& reference = fresh.solve(rl, w, b.com);
  ASSERT_GT(reference.iterations, 1);  // the problem needs more than one step from cold
  EXPECT_LE((lambda - reference.lambda.head(reference.num_columns)).norm(),
            1e-8 * reference.lambda.head(reference.num_columns).norm());
}

// An NNLS iteration cap too small for the problem (1 Lawson-Hanson iteration, eps = 0, for the 96
// generators of scene C: one column enters, 0.4 of the wrench is left) gives kIterationLimit with
// a feasible, consistent answer: lambda >= 0, the contact wrenches are G_i lambda_i (eq. 14), the
// resultant is their sum about the moment point, and it is no better than the converged solve
// (which minimizes the same objective) and no worse than lambda = 0. (With the default eps = 1e-6
// the regularized solver certifies the KKT conditions after its first Newton step: no cap hit.)
TEST(WrenchDistribution, IterationLimitReturnsAFeasibleConsistentWrench) {
  scenes::PaperScene s = scenes::scene_c();
  ContactWrenchSolverParams capped = unregularized();
  capped.max_iterations = 1;
  ContactWrenchSolver limited(capped), full(unregularized());
  const Vector6d w = scenes::support_wrench(Vector3d(2.0, -1.0, 0.5), Vector3d(5.0, 3.0, -2.0));
  const WrenchResult& a = limited.solve(s.contacts, w, s.com);
  const WrenchResult& b = full.solve(s.contacts, w, s.com);
  ASSERT_EQ(a.status, WrenchStatus::kIterationLimit);
  ASSERT_EQ(b.status, WrenchStatus::kConverged);
  EXPECT_STREQ(to_string(a.status), "iteration limit");
  EXPECT_GE(a.lambda.head(a.num_columns).minCoeff(), 0.0);
  const Eigen::MatrixXd g = full_g(s.contacts, s.com);
  const Eigen::VectorXd lambda = a.lambda.head(a.num_columns);
  EXPECT_LT((g * lambda - a.resultant).norm(), 1e-9 * w.norm());
  for (int i = 0; i < s.contacts.size(); ++i) {
    const ContactWrench& cw = a.contacts[static_cast<std::size_t>(i)];
    EXPECT_LT((s.contacts[i].world_wrench(a.lambda_of(cw)) - cw.world).norm(), 1e-9 * w.norm());
  }
  EXPECT_LT((a.resultant - (w - a.residual)).norm(), 1e-9 * w.norm());
  // The fraction left over, |residual| / |w| (W = I): here a sizeable one, so that it is the
  // ratio of the norms that is reported and not, say, of their squares.
  EXPECT_GT(a.relative_residual, 0.1);
  EXPECT_NEAR(a.relative_residual, a.residual.norm() / w.norm(), 1e-12);
  const double eps = capped.regularization;
  auto objective = [&](const WrenchResult& x) {
    return x.residual.squaredNorm() + eps * x.lambda.head(x.num_columns).squaredNorm();
  };
  EXPECT_GE(objective(a), objective(b) - 1e-9 * w.squaredNorm());
  EXPECT_LE(objective(a), w.squaredNorm());
}

// Issue 30, item 7: kInaccurate is a status a solve can end with, not dead code. Two soles
// carrying the weight, with a lateral-force weight of 1e55 against 1 on the rest (W spans 55
// decades, the regularization 1e-6): the NNLS cannot certify the KKT conditions in double
// precision. What it returns is still a feasible, consistent wrench: lambda >= 0 and finite, the
// resultant G lambda.
TEST(WrenchDistribution, BadlyScaledWeightsGiveInaccurate) {
  ContactWrenchSolverParams p;
  p.simd = false;  // the portable kernels: the same rounding on every x86-64 CPU
  p.wrench_weight(1) = 1e55;
  ContactWrenchSolver solver(p);
  ContactSet feet(4);
  for (int l = 0; l < 2; ++l) {
    SurfaceContactParams sp;
    sp.limb = l;
    sp.vertices = {{0.1, 0.05, 0}, {-0.1, 0.05, 0}, {-0.1, -0.05, 0}, {0.1, -0.05, 0}};
    Contact c = Contact::surface(sp);
    c.set_pose(Matrix3d::Identity(), Vector3d(0.0, l == 0 ? 0.1 : -0.1, 0.0));
    feet.add(c);
  }
  const Vector3d point(0.0, 0.0, 0.9);
  const Vector6d w = scenes::support_wrench(Vector3d::Zero(), Vector3d::Zero());
  const WrenchResult& a = solver.solve(feet, w, point);
  ASSERT_EQ(a.status, WrenchStatus::kInaccurate) << to_string(a.status);
  EXPECT_STREQ(to_string(a.status), "inaccurate");
  EXPECT_GT(a.kkt_error, kNnlsKktTolerance);
  EXPECT_TRUE(a.lambda.head(a.num_columns).allFinite());
  EXPECT_GE(a.lambda.head(a.num_columns).minCoeff(), 0.0);
  const Eigen::MatrixXd g = full_g(feet, point);
  EXPECT_LT((g * a.lambda.head(a.num_columns) - a.resultant).norm(), 1e-9 * w.norm());
}

TEST(WrenchDistribution, RegularizationSpreadsTheForce) {
  scenes::PaperScene s = scenes::scene_b();
  ContactSet feet(4);
  feet.add(*s.contacts.find(to_index(Limb::kLeftFoot)));
  feet.add(*s.contacts.find(to_index(Limb::kRightFoot)));
  const Vector3d mid = 0.5 * (feet[0].position() + feet[1].position()) + Vector3d(0.02, 0, 0.8);
  const Vector6d w = scenes::support_wrench(Vector3d::Zero(), Vector3d::Zero());
  ContactWrenchSolver exact(unregularized());
  ContactWrenchSolver reg;
  const WrenchResult& se = exact.solve(feet, w, mid);
  const WrenchResult& sr = reg.solve(feet, w, mid);
  ASSERT_EQ(se.status, WrenchStatus::kConverged);
  ASSERT_EQ(sr.status, WrenchStatus::kConverged);
  auto loaded_vertices = [](const WrenchResult& sol, int ridges) {
    int count = 0;
    for (int v = 0; v < sol.num_columns / ridges; ++v) {
      if (sol.lambda.segment(v * ridges, ridges).sum() > 1e-3 * sol.desired.norm()) ++count;
    }
    return count;
  };
  const int total_vertices = se.num_columns / 4;
  EXPECT_LE((se.lambda.head(se.num_columns).array() > 0.0).count(), 6);  // a basic solution
  EXPECT_EQ(loaded_vertices(sr, 4), total_vertices);                     // every corner loaded
  EXPECT_LT(loaded_vertices(se, 4), total_vertices);
  EXPECT_LE(sr.residual.norm(), 1e-3 * w.norm());
}

// Per-contact weights: the same resultant, distributed with the weighted minimum norm. The
// weighted problem is exactly the plain NNLS on the stacked system [G_l / sqrt(w), G_r;
// sqrt(eps) I] with lambda_l = lambda'_l / sqrt(w) (checked to 1e-6 against Lawson-Hanson, an
// independent algorithm); the weighted foot carries less and the other foot the difference (the
// fit stays exact: the feet alone can carry the robot).
TEST(WrenchDistribution, ContactWeightsShiftTheLoadWithTheSameResultant) {
  scenes::PaperScene s = scenes::scene_b();
  ContactSet feet(4);
  feet.add(*s.contacts.find(to_index(Limb::kLeftFoot)));
  feet.add(*s.contacts.find(to_index(Limb::kRightFoot)));
  const Vector3d mid = 0.5 * (feet[0].position() + feet[1].position()) + Vector3d(0, 0, 0.8);
  const Vector6d w = scenes::support_wrench(Vector3d::Zero(), Vector3d::Zero());
  ContactWrenchSolver solver;
  const WrenchResult even = solver.solve(feet, w, mid);
  ASSERT_EQ(even.status, WrenchStatus::kConverged);
  const double fl0 = even.find(to_index(Limb::kLeftFoot))->world(2);
  const double fr0 = even.find(to_index(Limb::kRightFoot))->world(2);
  ASSERT_TRUE(feet.set_weight(to_index(Limb::kLeftFoot), 10.0));
  EXPECT_FALSE(feet.set_weight(to_index(Limb::kLeftFoot), 0.0));   // out of range: unchanged
  EXPECT_FALSE(feet.set_weight(to_index(Limb::kLeftHand), 10.0));  // no such contact
  EXPECT_EQ(feet.find(to_index(Limb::kLeftFoot))->weight(), 10.0);
  const WrenchResult& weighted = solver.solve(feet, w, mid);
  ASSERT_EQ(weighted.status, WrenchStatus::kConverged);
  expect_consistent(feet, weighted);
  EXPECT_LE(weighted.residual.norm(), 1e-3 * w.norm());
  EXPECT_LE((weighted.resultant - even.resultant).norm(), 1e-3 * w.norm());
  const double fl = weighted.find(to_index(Limb::kLeftFoot))->world(2);
  const double fr = weighted.find(to_index(Limb::kRightFoot))->world(2);
  EXPECT_LT(fl, 0.75 * fl0);  // measured: the left share drops from 48 % to 31 %
  EXPECT_NEAR(fl + fr, fl0 + fr0, 1e-3 * w.norm());
  // Against the plain NNLS on [G_l / sqrt(w), G_r; sqrt(eps) I] (lambda_l = lambda'_l / sqrt(w)).
  const int nl = feet[0].num_generators(), n = feet.num_generators();
  Eigen::MatrixXd g = full_g(feet, mid);
  g.leftCols(nl) /= std::sqrt(10.0);
  Eigen::MatrixXd a(6 + n, n);
  a << g, std::sqrt(ContactWrenchSolverParams{}.regularization) * Eigen::MatrixXd::Identity(n, n);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(6 + n);
  b.head(6) = w;
  NnlsParams np;
  np.max_rows = 6 + n;
  np.max_cols = n;
  NnlsSolver plain(np);
  ASSERT_EQ(plain.solve(a, b, 0.0).status, NnlsStatus::kConverged);
  Eigen::VectorXd lambda = plain.x();
  lambda.head(nl) /= std::sqrt(10.0);
  EXPECT_LE((lambda - weighted.lambda.head(n)).norm(), 1e-6 * (1.0 + lambda.norm()));
}

// The regularized mode with W and the footnote-1 penalty equals the plain NNLS (Lawson-Hanson,
// an independent algorithm) on the stacked system [sqrt(W) G; sqrt(S) L; sqrt(eps) I].
TEST(WrenchDistribution, WeightsAndPenaltyMatchStackedNnls) {
  scenes::PaperScene s = scenes::scene_a();
  ContactWrenchSolverParams p;
  p.regularization = 1e-4;
  p.wrench_weight << 1.0, 1.0, 1.0, 10.0, 10.0, 4.0;
  p.local_penalty << 0.0, 0.0, 0.0, 1e-2, 1e-2, 1e-3;  // local moments: CoP toward the centre
  ContactWrenchSolver solver(p);
  std::mt19937 rng(6);
  std::normal_distribution<double> nd(0.0, 1.0);
  const int n = s.contacts.num_generators();
  for (int t = 0; t < 30; ++t) {
    Vector6d w = scenes::support_wrench(Vector3d(nd(rng), nd(rng), nd(rng)),
                                        Vector3d(20 * nd(rng), 20 * nd(rng), 5 * nd(rng)));
    const WrenchResult& sol = solver.solve(s.contacts, w, s.com);
    ASSERT_EQ(sol.status, WrenchStatus::kConverged);
    const Eigen::MatrixXd g = full_g(s.contacts, s.com);
    const int q = 3;
    Eigen::MatrixXd stacked = Eigen::MatrixXd::Zero(6 + q * s.contacts.size() + n, n);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(stacked.rows());
    for (int k = 0; k < 6; ++k) {
      stacked.row(k) = std::sqrt(p.wrench_weight(k)) * g.row(k);
      rhs(k) = std::sqrt(p.wrench_weight(k)) * w(k);
    }
    int col = 0;
    for (int i = 0; i < s.contacts.size(); ++i) {
      const Contact& c = s.contacts[i];
      for (int k = 0; k < q; ++k) {
        stacked.block(6 + q * i + k, col, 1, c.num_generators()) =
            std::sqrt(p.local_penalty(3 + k)) * c.local_generators().row(3 + k);
      }
      col += c.num_generators();
    }
    stacked.bottomRows(n) = std::sqrt(p.regularization) * Eigen::MatrixXd::Identity(n, n);
    NnlsSolver ref(NnlsParams{static_cast<int>(stacked.rows()), n, 0});
    ASSERT_EQ(ref.solve(stacked, rhs, 0.0, false).status, NnlsStatus::kConverged);
    EXPECT_LE((sol.lambda.head(n) - ref.x()).norm(), 1e-8 * ref.x().norm()) << t;
    expect_consistent(s.contacts, sol);
  }
}

TEST(WrenchDistribution, PenaltyMovesLocalMomentsTowardZero) {
  scenes::PaperScene s = scenes::scene_b();
  const Eigen::MatrixXd g = full_g(s.contacts, s.com);
  std::mt19937 rng(12);
  const Vector6d w = g * random_lambda(static_cast<int>(g.cols()), rng);
  ContactWrenchSolver plain;
  ContactWrenchSolverParams p;
  p.local_penalty << 0.0, 0.0, 0.0, 1e-3, 1e-3, 1e-3;
  ContactWrenchSolver penalized(p);
  const WrenchResult a = plain.solve(s.contacts, w, s.com);
  const WrenchResult& b = penalized.solve(s.contacts, w, s.com);
  double ma = 0.0, mb = 0.0;
  for (int i = 0; i < a.num_contacts; ++i) {
    ma += a.contacts[static_cast<std::size_t>(i)].local.tail<3>().squaredNorm();
    mb += b.contacts[static_cast<std::size_t>(i)].local.tail<3>().squaredNorm();
  }
  EXPECT_LT(mb, ma);
  expect_consistent(s.contacts, b);
}

// The least-squares objective squares the wrench: a finite wrench of 1e200 N overflows it, and the
// NNLS had nothing finite to minimize (NaN lambdas came back as converged). Such a wrench is
// invalid input, and what comes back is finite.
TEST(WrenchDistribution, WrenchWhoseSquareOverflowsIsInvalidInput) {
  scenes::PaperScene s = scenes::scene_a();
  for (const double eps : {0.0, 1e-6}) {
    ContactWrenchSolverParams p;
    p.regularization = eps;
    ContactWrenchSolver solver(p);
    Vector6d w = scenes::support_wrench(Vector3d::Zero(), Vector3d::Zero());
    w(0) = -1e200;
    const WrenchResult& sol = solver.solve(s.contacts, w, s.com);
    EXPECT_EQ(sol.status, WrenchStatus::kInvalidInput) << "eps = " << eps;
    EXPECT_TRUE(sol.resultant.allFinite());
    EXPECT_TRUE(sol.lambda.head(sol.num_columns).allFinite());
    for (int i = 0; i < sol.num_contacts; ++i) {
      EXPECT_TRUE(sol.contacts[static_cast<std::size_t>(i)].world.allFinite());
    }
    // The largest wrench whose square is finite is still solved.
    w(0) = -1e150;
    EXPECT_NE(solver.solve(s.contacts, w, s.com).status, WrenchStatus::kInvalidInput);
    EXPECT_TRUE(solver.result().resultant.allFinite());
  }
}

namespace {
std::string solver_error(const ContactWrenchSolverParams& p) {
  try {
    ContactWrenchSolver solver(p);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}
}  // namespace

// 4e8 contacts with a local penalty overflowed the signed row count (6 + 6 x 4e8) and the error
// named an internal field: "NnlsParams.max_rows is invalid: -1894967290".
TEST(WrenchDistribution, ContactCountIsBoundedBeforeRowsAreCounted) {
  ContactWrenchSolverParams p;
  p.local_penalty << 0, 0, 0, 1e-3, 1e-3, 0;
  p.max_contacts = 400000000;
  const std::string e = solver_error(p);
  EXPECT_NE(e.find("ContactWrenchSolverParams.max_contacts = 400000000: must be in [1, 64]"),
            std::string::npos)
      << e;
  EXPECT_EQ(e.find("NnlsParams"), std::string::npos) << e;
  p.max_contacts = kMaxContacts;  // the bound itself is a valid configuration
  EXPECT_EQ(solver_error(p), "");
}

// max_contacts = INT_MAX or max_generators = 1e8 allocated past 6 GB before failing. The bounds
// (kMaxContacts contacts, each at most kMaxContactGenerators columns) are checked before any
// allocation.
TEST(WrenchDistribution, CapacitiesAreBoundedBeforeAllocating) {
  ContactWrenchSolverParams p;
  p.max_contacts = std::numeric_limits<int>::max();
  EXPECT_NE(solver_error(p).find("max_contacts = 2147483647: must be in [1, 64]"),
            std::string::npos);
  p = {};
  p.max_generators = 100000000;
  EXPECT_NE(solver_error(p).find("max_generators = 100000000: must be in [1, "), std::string::npos);
  p.max_generators = kMaxSolverGenerators;
  EXPECT_EQ(solver_error(p), "");
}

// A ContactSet is bounded the same way (INT_MAX slots of 12.8 KB each used to be attempted).
TEST(ContactSet, CapacityIsBounded) {
  EXPECT_THROW(ContactSet{std::numeric_limits<int>::max()}, std::invalid_argument);
  EXPECT_THROW(ContactSet{kMaxContacts + 1}, std::invalid_argument);
  EXPECT_THROW(ContactSet{0}, std::invalid_argument);
  EXPECT_EQ(ContactSet(kMaxContacts).capacity(), kMaxContacts);
}

TEST(WrenchDistribution, FlightPhaseAndBadInputGiveAStatus) {
  ContactWrenchSolver solver;
  ContactSet none(4);
  const Vector6d w = scenes::support_wrench(Vector3d::Zero(), Vector3d::Zero());
  const WrenchResult& s0 = solver.solve(none, w, Vector3d::Zero());
  EXPECT_EQ(s0.status, WrenchStatus::kNoContact);
  EXPECT_EQ(s0.resultant, Vector6d::Zero());
  EXPECT_EQ(s0.residual, w);
  EXPECT_EQ(s0.num_contacts, 0);

  scenes::PaperScene s = scenes::scene_a();
  Vector6d bad = w;
  bad(4) = std::nan("");
  const WrenchResult& s1 = solver.solve(s.contacts, bad, s.com);
  EXPECT_EQ(s1.status, WrenchStatus::kInvalidInput);
  EXPECT_EQ(s1.resultant, Vector6d::Zero());
  EXPECT_EQ(solver.solve(s.contacts, w, Vector3d(0, std::nan(""), 0)).status,
            WrenchStatus::kInvalidInput);
  EXPECT_EQ(solver.solve(s.contacts, w, s.com).status, WrenchStatus::kConverged);  // recovers

  // Capacity exceeded: more contacts than configured.
  ContactWrenchSolverParams small;
  small.max_contacts = 2;
  ContactWrenchSolver tiny(small);
  EXPECT_EQ(tiny.solve(s.contacts, w, s.com).status, WrenchStatus::kCapacityExceeded);
  EXPECT_EQ(tiny.result().resultant, Vector6d::Zero());
  EXPECT_STREQ(to_string(WrenchStatus::kCapacityExceeded), "capacity exceeded");

  // Degenerate geometry: collinear vertices and mu = 0 still solve (dependent columns).
  ContactSet degenerate(4);
  SurfaceContactParams line;
  line.limb = to_index(Limb::kLeftFoot);
  line.vertices = {Vector3d(-0.1, 0, 0), Vector3d(0, 0, 0), Vector3d(0.1, 0, 0)};
  line.friction = 0.0;
  degenerate.add(Contact::surface(line));
  SurfaceContactParams pt;
  pt.limb = to_index(Limb::kRightFoot);
  pt.vertices = {Vector3d::Zero()};
  Contact point = Contact::surface(pt);
  point.set_pose(Matrix3d::Identity(), Vector3d(0, -0.2, 0));
  degenerate.add(point);
  for (const double eps : {0.0, 1e-6}) {
    ContactWrenchSolverParams p;
    p.regularization = eps;
    ContactWrenchSolver d(p);
    const WrenchResult& sd = d.solve(degenerate, w, Vector3d(0, -0.05, 0.8));
    EXPECT_EQ(sd.status, WrenchStatus::kConverged);
    EXPECT_LE(sd.residual.norm(), 1e-3 * w.norm());  // weight carried on the line + point
    expect_consistent(degenerate, sd);
  }

  EXPECT_THROW(ContactWrenchSolver([] {
                 ContactWrenchSolverParams p;
                 p.regularization = -1.0;
                 return p;
               }()),
               std::invalid_argument);
  EXPECT_THROW(ContactWrenchSolver([] {
                 ContactWrenchSolverParams p;
                 p.wrench_weight(3) = 0.0;
                 return p;
               }()),
               std::invalid_argument);
  EXPECT_THROW(ContactWrenchSolver([] {
                 ContactWrenchSolverParams p;
                 p.max_contacts = 0;
                 return p;
               }()),
               std::invalid_argument);
}

TEST(WrenchDistribution, ControlCycleAllocatesNothing) {
  scenes::PaperScene s = scenes::scene_c();
  ContactWrenchSolver projector, distributor;
  ContactWrenchSolverParams pen;
  pen.local_penalty << 0, 0, 0, 1e-3, 1e-3, 1e-4;
  ContactWrenchSolver penalized(pen);
  ContactWrenchSolver exact(unregularized());
  const Contact spare = *s.contacts.find(to_index(Limb::kRightHand));
  projector.solve(s.contacts, scenes::support_wrench(Vector3d::Zero(), Vector3d::Zero()), s.com);
  mcpc::test::AllocationScope scope;
  for (int k = 0; k < 50; ++k) {
    s.contacts.set_pose(to_index(Limb::kLeftFoot), Matrix3d::Identity(),
                        Vector3d(0.0, 0.12, 0.4 + 0.001 * k));
    if (k == 20) s.contacts.remove(to_index(Limb::kRightHand));  // contact switch
    if (k == 30) s.contacts.add(spare);
    const Vector6d wp = scenes::support_wrench(Vector3d(0.1 * k, 0, 0), Vector3d(0, 1.0, 0));
    const WrenchResult& p = projector.solve(s.contacts, wp, s.com);
    const Vector6d wd = p.resultant + Vector6d::Constant(0.5);
    const WrenchResult& d = distributor.solve(s.contacts, wd, s.com + Vector3d(0.01, 0, 0));
    penalized.solve(s.contacts, wd, s.com);
    exact.solve(s.contacts, wd, s.com);
    ASSERT_NE(d.find(to_index(Limb::kLeftFoot)), nullptr);
  }
  EXPECT_EQ(scope.count(), 0u);
}

}  // namespace
