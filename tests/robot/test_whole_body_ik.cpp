// Whole-body IK: reachable targets are met to 1e-6 (checked by an independent FK at the result),
// unreachable ones are reported, limits hold, the posture acts only where tasks leave freedom,
// and solve() allocates nothing.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "common/alloc_counter.hpp"
#include "humanoid.hpp"
#include "mcpc/robot/whole_body_ik.hpp"

namespace mcpc::robot {
namespace {

using test::humanoid;

constexpr double kReach = 1e-6;  // [m], [rad]: the bound for reachable targets

Vector6d w6(double p, double r) { return (Vector6d() << p, p, p, r, r, r).finished(); }

using mcpc::test::crouch;

struct IkSetup {
  explicit IkSetup(const WholeBodyIkParams& p = {}) : ik(humanoid(), p) {
    const RobotModel& m = humanoid();
    com = ik.add_com_task(Vector3d(10.0, 10.0, 10.0));
    base = ik.add_base_orientation_task(Vector3d(10.0, 10.0, 10.0));
    for (const char* f : {"l_sole", "r_sole", "l_palm", "r_palm"}) {
      limbs.push_back(ik.add_frame_task(m.frame_index(f), w6(100.0, 100.0)));
    }
  }
  void targets_from(const Configuration& q) {
    ik.set_posture(q.joints);
    Kinematics kin(humanoid());
    kin.update(q);
    ik.set_target_position(com, kin.com());
    ik.set_target_rotation(base, q.base_rotation);
    const char* frames[] = {"l_sole", "r_sole", "l_palm", "r_palm"};
    for (std::size_t i = 0; i < limbs.size(); ++i) {
      ik.set_target(limbs[i], kin.frame_pose(humanoid().frame_index(frames[i])));
    }
  }
  WholeBodyIk ik;
  int com = -1, base = -1;
  std::vector<int> limbs;
};

void expect_within_limits(const RobotModel& m, const Configuration& q) {
  for (int j = 0; j < m.num_joints(); ++j) {
    EXPECT_GE(q.joints(j), m.joint(j).lower - 1e-12) << m.joint(j).name;
    EXPECT_LE(q.joints(j), m.joint(j).upper + 1e-12) << m.joint(j).name;
  }
}

// simd: the AVX2 + FMA forms of the kinematics, the assembly and the tree solver, or the portable
// ones (WholeBodyIkParams::simd); the tests below that check results against independent
// references run both.
void reaches_reachable_targets(bool simd) {
  const RobotModel& m = humanoid();
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0.0, 1.0);
  WholeBodyIkParams params;
  params.simd = simd;
  IkSetup s(params);
  Kinematics check(m);
  const char* frames[] = {"l_sole", "r_sole", "l_palm", "r_palm"};
  for (int trial = 0; trial < 20; ++trial) {
    // A random, feasible goal configuration; start 0.15 rad (per joint) and 5 cm away from it.
    const Configuration goal = test::random_configuration(m, rng, 0.2);
    s.targets_from(goal);
    Configuration q = goal;
    for (int j = 0; j < m.num_joints(); ++j) {
      q.joints(j) =
          std::min(m.joint(j).upper, std::max(m.joint(j).lower, q.joints(j) + 0.15 * n(rng)));
    }
    q.base_position += 0.05 * Vector3d(n(rng), n(rng), n(rng));
    q.base_rotation = so3::exp(0.1 * Vector3d(n(rng), n(rng), n(rng))) * q.base_rotation;
    const IkResult r = s.ik.solve(q);
    EXPECT_EQ(r.status, IkStatus::kConverged)
        << "trial " << trial << " it " << r.iterations << " pos " << r.max_position_error;
    // Independent check of the result by forward kinematics.
    check.update(q);
    Kinematics kg(m);
    kg.update(goal);
    EXPECT_LT((check.com() - kg.com()).norm(), kReach);
    EXPECT_LT(so3::log(q.base_rotation * goal.base_rotation.transpose()).norm(), kReach);
    for (const char* f : frames) {
      const Pose a = check.frame_pose(m.frame_index(f)), b = kg.frame_pose(m.frame_index(f));
      EXPECT_LT((a.position - b.position).norm(), kReach) << f;
      EXPECT_LT(so3::log(a.rotation * b.rotation.transpose()).norm(), kReach) << f;
    }
    expect_within_limits(m, q);
  }
}

TEST(WholeBodyIk, ReachesReachableTargetsToOneMicron) {
  reaches_reachable_targets(true);
  reaches_reachable_targets(false);
}

// One step against the damped Gauss-Newton step formed here from Kinematics' Jacobians as dense
// normal equations: (sum J^T W J + lambda 1) dq = sum J^T W e, lambda = E + damping, for every
// task type with unequal weights (a zero axis too) and targets rotated off the start. The IK
// builds the frame tasks' Jacobians itself on their supports and solves with the tree solver.
void one_step_is_the_damped_gauss_newton_step(bool simd) {
  const RobotModel& m = humanoid();
  const int nv = m.num_velocities();
  WholeBodyIkParams p;
  p.max_iterations = 1;
  p.posture_gain = 0.0;
  p.simd = simd;
  WholeBodyIk ik(m, p);
  const Vector3d w_com(10.0, 20.0, 5.0), w_base(3.0, 7.0, 11.0);
  ik.add_com_task(w_com);
  ik.add_base_orientation_task(w_base);
  const char* frames[] = {"l_sole", "r_sole", "l_palm", "r_palm"};
  Vector6d w[4];
  w[0] << 100.0, 90.0, 80.0, 70.0, 60.0, 50.0;
  w[1] << 50.0, 100.0, 0.0, 30.0, 20.0, 10.0;
  w[2] << 40.0, 30.0, 20.0, 10.0, 5.0, 1.0;
  w[3] << 1.0, 2.0, 3.0, 4.0, 5.0, 6.0;
  for (int i = 0; i < 4; ++i)
    ik.add_frame_task(m.frame_index(frames[i]), w[i]);
  std::mt19937 rng(33);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const auto rnd = [&u, &rng](double s) { return Vector3d(s * u(rng), s * u(rng), s * u(rng)); };
  const Configuration q0 = crouch(m);
  Kinematics kin(m);
  kin.update(q0);
  const Vector3d com_t = kin.com() + rnd(0.01);
  const Matrix3d base_t = so3::exp(rnd(0.05)) * q0.base_rotation;
  ik.set_target_position(0, com_t);
  ik.set_target_rotation(1, base_t);
  Pose target[4];
  for (int i = 0; i < 4; ++i) {
    target[i] = kin.frame_pose(m.frame_index(frames[i]));
    target[i].position += rnd(0.02);
    target[i].rotation = so3::exp(rnd(0.1)) * target[i].rotation;
    ik.set_target(2 + i, target[i]);
  }
  // Dense normal equations.
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(nv, nv);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(nv);
  double e_half = 0.0;
  const auto add = [&](const Eigen::MatrixXd& jac, const Eigen::VectorXd& e,
                       const Eigen::VectorXd& wt) {
    h += jac.transpose() * wt.asDiagonal() * jac;
    g += jac.transpose() * wt.asDiagonal() * e;
    e_half += 0.5 * e.dot(wt.asDiagonal() * e);
  };
  Matrix3Xd jc(3, nv);
  kin.com_jacobian(jc);
  add(jc, com_t - kin.com(), w_com);
  Eigen::MatrixXd jb = Eigen::MatrixXd::Zero(3, nv);
  jb.middleCols<3>(3).setIdentity();
  add(jb, so3::log(base_t * q0.base_rotation.transpose()), w_base);
  Matrix6Xd jf(6, nv);
  for (int i = 0; i < 4; ++i) {
    const Pose x = kin.frame_pose(m.frame_index(frames[i]));
    kin.frame_jacobian(m.frame_index(frames[i]), jf);
    const Matrix3d rt = target[i].rotation.transpose();
    Eigen::MatrixXd jt(6, nv);
    jt.topRows<3>() = rt * jf.topRows<3>();
    jt.bottomRows<3>() = rt * jf.bottomRows<3>();
    Vector6d e;
    e.head<3>() = rt * (target[i].position - x.position);
    e.tail<3>() = rt * so3::log(target[i].rotation * x.rotation.transpose());
    add(jt, e, w[i]);
  }
  h.diagonal().array() += e_half + p.damping;
  const Eigen::VectorXd dq = h.ldlt().solve(g);
  Configuration q = q0;
  const IkResult r = ik.solve(q);
  ASSERT_EQ(r.iterations, 1);
  EXPECT_FALSE(r.limits_active);
  EXPECT_LT((q.base_position - (q0.base_position + dq.head<3>())).cwiseAbs().maxCoeff(), 1e-9);
  const Matrix3d rb = so3::exp(dq.segment<3>(3)) * q0.base_rotation;
  EXPECT_LT((q.base_rotation - rb).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((q.joints - (q0.joints + dq.tail(m.num_joints()))).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GT(dq.cwiseAbs().maxCoeff(), 1e-3);  // a real step
}

TEST(WholeBodyIk, OneStepIsTheDampedGaussNewtonStep) {
  one_step_is_the_damped_gauss_newton_step(true);
  one_step_is_the_damped_gauss_newton_step(false);
}

TEST(WholeBodyIk, CrouchMovesCoMAndHandsFromTheNominalPosture) {
  // The control use: from the crouch, shift the CoM 5 cm forward and 3 cm down, raise the hands.
  const RobotModel& m = humanoid();
  IkSetup s;
  const Configuration q0 = crouch(m);
  s.targets_from(q0);
  Kinematics kin(m);
  kin.update(q0);
  const Vector3d c_target = kin.com() + Vector3d(0.05, 0.0, -0.03);
  s.ik.set_target_position(s.com, c_target);
  Pose lh = kin.frame_pose(m.frame_index("l_palm"));
  lh.position += Vector3d(0.1, 0.0, 0.15);
  s.ik.set_target(s.limbs[2], lh);
  Configuration q = q0;
  const IkResult r = s.ik.solve(q);
  EXPECT_EQ(r.status, IkStatus::kConverged);
  kin.update(q);
  EXPECT_LT((kin.com() - c_target).norm(), kReach);
  EXPECT_LT((kin.frame_pose(m.frame_index("l_palm")).position - lh.position).norm(), kReach);
  EXPECT_LT(r.iterations, 15);
}

TEST(WholeBodyIk, SelectedAxesOnly) {
  // Left palm pressed on a wall in front: only the normal (z of the target frame) position and
  // the two tilts are constrained; the in-plane position and the spin stay free.
  const RobotModel& m = humanoid();
  IkSetup s;
  const Configuration q0 = crouch(m);
  s.targets_from(q0);
  s.ik.set_enabled(s.limbs[3], false);
  Pose wall;
  wall.rotation =
      so3::from_euler_zyx(Vector3d(0.0, -M_PI / 2, 0.0));  // z toward -x (into the hand)
  wall.position = Vector3d(0.45, 0.3, 1.1);
  s.ik.set_weight(s.limbs[2], (Vector6d() << 0, 0, 100, 100, 100, 0).finished());
  s.ik.set_target(s.limbs[2], wall);
  Configuration q = q0;
  const IkResult r = s.ik.solve(q);
  ASSERT_EQ(r.status, IkStatus::kConverged);
  Kinematics kin(m);
  kin.update(q);
  const Pose palm = kin.frame_pose(m.frame_index("l_palm"));
  const Vector3d dp = wall.rotation.transpose() * (palm.position - wall.position);
  EXPECT_LT(std::abs(dp.z()), kReach);                                      // on the wall plane
  EXPECT_LT((palm.rotation.col(2) - wall.rotation.col(2)).norm(), kReach);  // flat on it
  EXPECT_GT(dp.head<2>().norm(), 1e-3);  // the free axes did not go to the target point
}

TEST(WholeBodyIk, ReportsUnreachableCoMHeight) {
  // Feet on the floor, CoM asked 0.4 m above its crouch height: beyond the straight legs.
  const RobotModel& m = humanoid();
  WholeBodyIkParams p;
  p.max_iterations = 200;
  IkSetup s(p);
  const Configuration q0 = crouch(m);
  s.targets_from(q0);
  s.ik.set_enabled(s.limbs[2], false);
  s.ik.set_enabled(s.limbs[3], false);
  s.ik.set_weight(s.com, (Vector6d() << 1, 1, 1, 0, 0, 0).finished());
  Kinematics kin(m);
  kin.update(q0);
  s.ik.set_target_position(s.com, kin.com() + Vector3d(0.0, 0.0, 0.4));
  Configuration q = q0;
  const IkResult r = s.ik.solve(q);
  EXPECT_EQ(r.status, IkStatus::kUnreachable);
  EXPECT_EQ(r.worst_task, s.com);
  EXPECT_GT(s.ik.task_error(s.com).z(), 0.05);  // the kinematic-reach error of the paper's Fig. 6
  // The CoM went up as far as the legs allow: straightening them from the crouch raises the
  // CoM by about 5.6 cm (0.949 -> 1.005 m), and nothing lets it rise 0.4 m.
  const double c0 = kin.com().z();
  kin.update(q);
  EXPECT_GT(kin.com().z() - c0, 0.04);
  EXPECT_LT(kin.com().z() - c0, 0.2);
  expect_within_limits(m, q);
  EXPECT_LT(s.ik.task_error(s.limbs[0]).head<3>().norm(), 0.01);
}

TEST(WholeBodyIk, VelocityLimitsBoundTheChangePerSolve) {
  const RobotModel& m = humanoid();
  WholeBodyIkParams p;
  p.dt = 0.005;
  IkSetup s(p);
  const Configuration q0 = crouch(m);
  s.targets_from(q0);
  Kinematics kin(m);
  kin.update(q0);
  Pose lh = kin.frame_pose(m.frame_index("l_palm"));
  lh.position += Vector3d(0.3, 0.0, 0.4);  // far: needs many control cycles
  s.ik.set_target(s.limbs[2], lh);
  Configuration q = q0;
  const IkResult r = s.ik.solve(q);
  EXPECT_NE(r.status, IkStatus::kConverged);
  EXPECT_TRUE(r.limits_active);
  for (int j = 0; j < m.num_joints(); ++j) {
    EXPECT_LE(std::abs(q.joints(j) - q0.joints(j)), m.joint(j).velocity * p.dt + 1e-12);
  }
  // Repeated solves (one per control cycle) get there.
  IkResult last;
  for (int cycle = 0; cycle < 400 && last.status != IkStatus::kConverged; ++cycle) {
    const Configuration prev = q;
    last = s.ik.solve(q);
    for (int j = 0; j < m.num_joints(); ++j) {
      ASSERT_LE(std::abs(q.joints(j) - prev.joints(j)), m.joint(j).velocity * p.dt + 1e-12);
    }
  }
  EXPECT_EQ(last.status, IkStatus::kConverged);
  expect_within_limits(m, q);
}

// With joints at their velocity limits each step is the box-constrained damped least-squares
// step: the KKT conditions of min 1/2 dq^T H dq - g^T dq over the joint bounds of the solve hold
// at it, H and g formed here densely from Kinematics' Jacobians at the step's start (as in
// OneStepIsTheDampedGaussNewtonStep). Free variables have a zero gradient, a joint at its upper
// bound a gradient <= 0 (f would rise inside), at its lower bound >= 0. Checked for the first
// step (from the crouch) and the second (which starts with the joints the first left at their
// bounds fixed, and must release those that now move inward). The step before 0.2 (fix every
// joint that left its bound at the unconstrained step, re-solve, clip) ended with wrong-sign
// multipliers and, with many joints at their limits, far from this optimum (the ladder's E rose
// 10^4-fold in one step).
struct BoxStepCase {
  IkSetup s;
  Pose target[4];
  Vector3d com_t;
  explicit BoxStepCase(const WholeBodyIkParams& p, const Vector3d& hand_move) : s(p) {
    const RobotModel& m = humanoid();
    const Configuration q0 = crouch(m);
    s.targets_from(q0);
    Kinematics kin(m);
    kin.update(q0);
    const char* frames[] = {"l_sole", "r_sole", "l_palm", "r_palm"};
    for (int i = 0; i < 4; ++i)
      target[i] = kin.frame_pose(m.frame_index(frames[i]));
    target[2].position += hand_move;
    target[3].position += Vector3d(hand_move.x(), -hand_move.y(), hand_move.z());
    s.ik.set_target(s.limbs[2], target[2]);
    s.ik.set_target(s.limbs[3], target[3]);
    com_t = kin.com() + Vector3d(0.02, 0.0, -0.03);
    s.ik.set_target_position(s.com, com_t);
  }
};

// KKT of the step qa -> qb; the solve started at q0 (its bounds). Returns the joints at a bound.
int expect_box_optimal_step(const BoxStepCase& c, const WholeBodyIkParams& p,
                            const Configuration& q0, const Configuration& qa,
                            const Configuration& qb) {
  const RobotModel& m = humanoid();
  const int nv = m.num_velocities(), nj = m.num_joints();
  Kinematics kin(m);
  kin.update(qa);
  const char* frames[] = {"l_sole", "r_sole", "l_palm", "r_palm"};
  // Dense normal equations (weights of IkSetup: CoM and base 10, limbs 100).
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(nv, nv);
  Eigen::VectorXd g = Eigen::VectorXd::Zero(nv);
  double e_half = 0.0;
  const auto add = [&](const Eigen::MatrixXd& jac, const Eigen::VectorXd& e, double wt) {
    h += wt * jac.transpose() * jac;
    g += wt * jac.transpose() * e;
    e_half += 0.5 * wt * e.squaredNorm();
  };
  Matrix3Xd jc(3, nv);
  kin.com_jacobian(jc);
  add(jc, c.com_t - kin.com(), 10.0);
  Eigen::MatrixXd jb = Eigen::MatrixXd::Zero(3, nv);
  jb.middleCols<3>(3).setIdentity();
  add(jb, so3::log(q0.base_rotation * qa.base_rotation.transpose()), 10.0);
  Matrix6Xd jf(6, nv);
  for (int i = 0; i < 4; ++i) {
    const Pose x = kin.frame_pose(m.frame_index(frames[i]));
    kin.frame_jacobian(m.frame_index(frames[i]), jf);
    const Matrix3d rt = c.target[i].rotation.transpose();
    Eigen::MatrixXd jt(6, nv);
    jt.topRows<3>() = rt * jf.topRows<3>();
    jt.bottomRows<3>() = rt * jf.bottomRows<3>();
    Vector6d e;
    e.head<3>() = rt * (c.target[i].position - x.position);
    e.tail<3>() = rt * so3::log(c.target[i].rotation * x.rotation.transpose());
    add(jt, e, 100.0);
  }
  h.diagonal().array() += e_half + p.damping;
  Eigen::VectorXd dq(nv);
  dq.head<3>() = qb.base_position - qa.base_position;
  dq.segment<3>(3) = so3::log(qb.base_rotation * qa.base_rotation.transpose());
  dq.tail(nj) = qb.joints - qa.joints;
  const Eigen::VectorXd grad = h * dq - g;
  // The rounding of grad: its terms' magnitudes times a few thousand ulps (the tree solver's
  // refined Woodbury solve reaches about 1e-12 relative).
  const Eigen::VectorXd scale = h.cwiseAbs() * dq.cwiseAbs() + g.cwiseAbs();
  const double tol = 1e-9 * scale.maxCoeff();
  int active = 0;
  for (int i = 0; i < nv; ++i) {
    if (i < 6) {
      EXPECT_LE(std::abs(grad(i)), tol) << "base " << i;
      continue;
    }
    const int j = i - 6;
    const Joint& jt = m.joint(j);
    const double hi = std::min(jt.upper, q0.joints(j) + jt.velocity * p.dt) - qa.joints(j);
    const double lo = std::max(jt.lower, q0.joints(j) - jt.velocity * p.dt) - qa.joints(j);
    EXPECT_LE(dq(i), hi + 1e-15) << jt.name;
    EXPECT_GE(dq(i), lo - 1e-15) << jt.name;
    if (dq(i) >= hi - 1e-15) {
      ++active;
      EXPECT_LE(grad(i), tol) << jt.name << " at its upper bound";
    } else if (dq(i) <= lo + 1e-15) {
      ++active;
      EXPECT_GE(grad(i), -tol) << jt.name << " at its lower bound";
    } else {
      EXPECT_LE(std::abs(grad(i)), tol) << jt.name << " free";
    }
  }
  return active;
}

void bounded_steps_are_box_constrained_optima(const Vector3d& hand_move) {
  const RobotModel& m = humanoid();
  WholeBodyIkParams p;
  p.posture_gain = 0.0;
  p.dt = 0.002;
  p.max_limit_passes = 100;  // enough to finish the active set
  p.max_iterations = 1;
  const Configuration q0 = crouch(m);
  Configuration q1 = q0, q2 = q0;
  BoxStepCase one(p, hand_move);
  const IkResult r1 = one.s.ik.solve(q1);
  ASSERT_EQ(r1.iterations, 1);
  const int active1 = expect_box_optimal_step(one, p, q0, q0, q1);
  EXPECT_GE(active1, 4);  // the case is what it claims: several joints at their limits
  EXPECT_EQ(r1.limits_active, active1 > 0);
  EXPECT_GE(r1.solves, 1 + active1);  // one solve, and one per joint that blocked
  p.max_iterations = 2;
  BoxStepCase two(p, hand_move);
  const IkResult r2 = two.s.ik.solve(q2);
  ASSERT_EQ(r2.iterations, 2);
  EXPECT_GE(expect_box_optimal_step(two, p, q0, q1, q2), 1);
}

TEST(WholeBodyIk, BoundedStepIsTheBoxConstrainedOptimum) {
  bounded_steps_are_box_constrained_optima(Vector3d(0.3, 0.1, 0.4));
  bounded_steps_are_box_constrained_optima(Vector3d(-0.2, 0.2, -0.1));
}

// WholeBodyIkParams::max_solves bounds the linear solves of one solve() (the work of a control
// cycle): at the cap the solve stops at its last iterate with kIterationLimit, not "converged",
// and the limits hold; without it the same solve takes more. The next solves go on from there.
TEST(WholeBodyIk, SolvesPerCallAreCapped) {
  const RobotModel& m = humanoid();
  const auto run = [&m](int max_solves, Configuration& q) {
    WholeBodyIkParams p;
    p.dt = 0.005;
    p.max_solves = max_solves;
    IkSetup s(p);
    const Configuration q0 = crouch(m);
    s.targets_from(q0);
    Kinematics kin(m);
    kin.update(q0);
    Pose lh = kin.frame_pose(m.frame_index("l_palm"));
    lh.position += Vector3d(0.3, 0.0, 0.4);
    s.ik.set_target(s.limbs[2], lh);
    q = q0;
    return s.ik.solve(q);
  };
  Configuration q;
  const IkResult free = run(0, q);
  ASSERT_GT(free.solves, 4);  // the uncapped solve does more than the caps below allow
  EXPECT_GE(free.solves, free.iterations);
  for (const int cap : {1, 2, 3, 4}) {
    const IkResult r = run(cap, q);
    EXPECT_LE(r.solves, cap);
    EXPECT_GE(r.iterations, 1);
    EXPECT_LE(r.iterations, cap);
    EXPECT_EQ(r.status, IkStatus::kIterationLimit) << "cap " << cap;
    EXPECT_GT(r.max_position_error, 1e-3);
    const Configuration q0 = crouch(m);
    for (int j = 0; j < m.num_joints(); ++j) {
      EXPECT_LE(std::abs(q.joints(j) - q0.joints(j)), m.joint(j).velocity * 0.005 + 1e-12);
    }
    expect_within_limits(m, q);
  }
}

TEST(WholeBodyIk, PostureRelaxesFreeLimbsWithoutDisturbingTasks) {
  const RobotModel& m = humanoid();
  IkSetup s;
  Configuration q = crouch(m);
  s.targets_from(q);
  s.ik.set_enabled(s.limbs[2], false);  // left hand free
  const int sp = m.joint_index("l_shoulder_p"), el = m.joint_index("l_elbow_p");
  q.joints(sp) = -1.0;
  q.joints(el) = -1.2;
  Eigen::VectorXd nominal = q.joints;
  nominal(sp) = 0.0;
  nominal(el) = -0.3;
  s.ik.set_posture(nominal);
  double prev = (q.joints - nominal).norm();
  for (int cycle = 0; cycle < 50; ++cycle) {
    const IkResult r = s.ik.solve(q);
    ASSERT_EQ(r.status, IkStatus::kConverged);
    const double d = (q.joints - nominal).norm();
    EXPECT_LE(d, prev + 1e-12);
    prev = d;
  }
  // A solve that needs no step leaves the posture error unchanged (tasks already met); the
  // posture only advances during steps, so perturb the CoM target each cycle as a controller
  // would and check that the free arm got closer to the nominal posture.
  Kinematics kin(m);
  for (int cycle = 0; cycle < 100; ++cycle) {
    kin.update(q);
    s.ik.set_target_position(s.com, kin.com() + Vector3d(0.0, 0.0, cycle % 2 ? 1e-4 : -1e-4));
    ASSERT_EQ(s.ik.solve(q).status, IkStatus::kConverged);
  }
  // Coupled to the CoM task, the arm's posture step is its projection onto what the other tasks
  // leave free, which has no closed form; the rate itself is asserted where no task acts
  // (PostureConvergesAtTheGeometricRateWhereNoTaskActs). Here: it got closer.
  EXPECT_LT(std::abs(q.joints(sp) - nominal(sp)), 1.0);
  EXPECT_LT(std::abs(q.joints(el) - nominal(el)), 0.9);
}

// The posture's low stiffness (header: one posture step of posture_gain * (q_nominal - q) per
// solve(), taken in the first iteration only). For joints no enabled task depends on (the left
// arm, with the CoM task and the left hand task off) the normal equations have the diagonal row
// lambda dq_j = lambda z_j, so each solve moves them by exactly posture_gain of their posture
// error: after n solves the error is (1 - gain)^n of the initial one, to rounding.
TEST(WholeBodyIk, PostureConvergesAtTheGeometricRateWhereNoTaskActs) {
  const RobotModel& m = humanoid();
  IkSetup s;
  Configuration q = crouch(m);
  s.targets_from(q);
  s.ik.set_enabled(s.com, false);
  s.ik.set_enabled(s.limbs[2], false);  // left palm
  const int sp = m.joint_index("l_shoulder_p"), el = m.joint_index("l_elbow_p");
  Eigen::VectorXd nominal = q.joints;
  nominal(sp) = 0.0;
  nominal(el) = -0.3;
  s.ik.set_posture(nominal);
  q.joints(sp) = -1.0;
  q.joints(el) = -1.2;
  const double gain = s.ik.params().posture_gain;
  for (int n = 1; n <= 60; ++n) {
    const IkResult r = s.ik.solve(q);
    ASSERT_EQ(r.status, IkStatus::kConverged) << n;
    const double rate = std::pow(1.0 - gain, n);
    EXPECT_NEAR(q.joints(sp) - nominal(sp), rate * -1.0, 1e-12) << n;
    EXPECT_NEAR(q.joints(el) - nominal(el), rate * -0.9, 1e-12) << n;
  }
}

// The iteration cap: a solve still making progress when it reaches max_iterations ends with
// kIterationLimit after exactly that many steps. From the crouch a hand target 18 cm away takes
// several damped Gauss-Newton steps (CrouchMovesCoMAndHandsFromTheNominalPosture: < 15), so two
// cannot meet 1e-7, but each lowers the error.
TEST(WholeBodyIk, IterationCapEndsWithMaxIterations) {
  const RobotModel& m = humanoid();
  WholeBodyIkParams p;
  p.max_iterations = 2;
  IkSetup s(p);
  const Configuration q0 = crouch(m);
  s.targets_from(q0);
  Kinematics kin(m);
  kin.update(q0);
  Pose lh = kin.frame_pose(m.frame_index("l_palm"));
  lh.position += Vector3d(0.1, 0.0, 0.15);
  s.ik.set_target(s.limbs[2], lh);
  Configuration q = q0;
  const IkResult r = s.ik.solve(q);
  EXPECT_EQ(r.status, IkStatus::kIterationLimit);
  EXPECT_EQ(r.iterations, 2);
  EXPECT_GT(r.max_position_error, p.position_tolerance);
  EXPECT_LT(r.max_position_error, 0.18);
}

// Out of limit passes (max_limit_passes = 1 with many joints at their velocity bounds) the step
// is clipped to the bounds: the limits hold even when the active set was not resolved.
TEST(WholeBodyIk, LimitsHoldWhenTheLimitPassesRunOut) {
  const RobotModel& m = humanoid();
  WholeBodyIkParams p;
  p.dt = 0.005;
  p.max_limit_passes = 1;
  IkSetup s(p);
  const Configuration q0 = crouch(m);
  s.targets_from(q0);
  Kinematics kin(m);
  kin.update(q0);
  Pose lh = kin.frame_pose(m.frame_index("l_palm"));
  lh.position += Vector3d(0.3, 0.0, 0.4);
  s.ik.set_target(s.limbs[2], lh);
  Configuration q = q0;
  const IkResult r = s.ik.solve(q);
  EXPECT_TRUE(r.limits_active);
  for (int j = 0; j < m.num_joints(); ++j) {
    EXPECT_LE(std::abs(q.joints(j) - q0.joints(j)), m.joint(j).velocity * p.dt + 1e-12)
        << m.joint(j).name;
  }
  expect_within_limits(m, q);
}

// solve() allocates nothing, also when joints sit at their (velocity) limits, which re-solves
// the step with the bounded joints fixed.
TEST(WholeBodyIk, SolveWithActiveLimitsAllocatesNothing) {
  const RobotModel& m = humanoid();
  WholeBodyIkParams p;
  p.dt = 0.005;
  IkSetup s(p);
  const Configuration q0 = crouch(m);
  s.targets_from(q0);
  Kinematics kin(m);
  kin.update(q0);
  Pose lh = kin.frame_pose(m.frame_index("l_palm"));
  lh.position += Vector3d(0.3, 0.0, 0.4);
  s.ik.set_target(s.limbs[2], lh);
  Configuration q = q0;
  IkResult r;
  test::AllocationScope scope;
  for (int cycle = 0; cycle < 5; ++cycle)
    r = s.ik.solve(q);
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_TRUE(r.limits_active);
}

TEST(WholeBodyIk, SolveAllocatesNothing) {
  const RobotModel& m = humanoid();
  IkSetup s;
  const Configuration q0 = crouch(m);
  s.targets_from(q0);
  Kinematics kin(m);
  kin.update(q0);
  s.ik.set_target_position(s.com, kin.com() + Vector3d(0.02, 0.01, -0.02));
  Configuration q = q0;
  test::AllocationScope scope;
  const IkResult r = s.ik.solve(q);
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_EQ(r.status, IkStatus::kConverged);
}

TEST(WholeBodyIk, InvalidInputLeavesTheConfigurationUnchanged) {
  const RobotModel& m = humanoid();
  IkSetup s;
  const Configuration q0 = crouch(m);
  s.targets_from(q0);
  Configuration q = q0;
  s.ik.set_target_position(s.com, Vector3d(std::nan(""), 0.0, 1.0));
  EXPECT_EQ(s.ik.solve(q).status, IkStatus::kInvalidInput);
  EXPECT_EQ(q.joints, q0.joints);
  EXPECT_EQ(q.base_position, q0.base_position);
  s.targets_from(q0);
  Configuration short_q(3);
  EXPECT_EQ(s.ik.solve(short_q).status, IkStatus::kInvalidInput);
  EXPECT_EQ(s.ik.solve(q).status, IkStatus::kConverged);
}

// Issue 30, item 6: a weight that is NaN, infinite or negative is refused by set_weight()
// (false), and solve() reports kInvalidInput with q unchanged while that task is enabled (a NaN
// weight used to become 0, and the solve "converged" 0.1 m from the target); a valid weight set
// afterwards makes the task count again.
TEST(WholeBodyIk, RejectsAnInvalidWeight) {
  const RobotModel& m = humanoid();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const double bad : {nan, inf, -inf, -1.0}) {
    IkSetup s;
    const Configuration q0 = crouch(m);
    s.targets_from(q0);
    Kinematics kin(m);
    kin.update(q0);
    Pose lh = kin.frame_pose(m.frame_index("l_palm"));
    lh.position.x() += 0.1;
    s.ik.set_target(s.limbs[2], lh);
    Vector6d w = w6(100.0, 100.0);
    w(0) = bad;  // the axis of the 0.1 m error
    EXPECT_FALSE(s.ik.set_weight(s.limbs[2], w)) << bad;
    Configuration q = q0;
    EXPECT_EQ(s.ik.solve(q).status, IkStatus::kInvalidInput) << bad;
    EXPECT_EQ(q.joints, q0.joints);
    EXPECT_EQ(q.base_position, q0.base_position);
    // Disabled, the task and its weight do not matter; enabled with a valid weight, it is met.
    s.ik.set_enabled(s.limbs[2], false);
    EXPECT_EQ(s.ik.solve(q).status, IkStatus::kConverged) << bad;
    s.ik.set_enabled(s.limbs[2], true);
    EXPECT_EQ(s.ik.solve(q).status, IkStatus::kInvalidInput) << bad;
    EXPECT_TRUE(s.ik.set_weight(s.limbs[2], w6(100.0, 100.0)));
    EXPECT_EQ(s.ik.solve(q).status, IkStatus::kConverged) << bad;
    kin.update(q);
    EXPECT_LT((kin.frame_pose(m.frame_index("l_palm")).position - lh.position).norm(), kReach);
    // The CoM task's three weights likewise.
    EXPECT_FALSE(s.ik.set_weight(s.com, (Vector6d() << 10, bad, 10, 0, 0, 0).finished()));
    EXPECT_EQ(s.ik.solve(q).status, IkStatus::kInvalidInput) << bad;
  }
}

// Issue 30, item 6: the runtime calls check the task index (noexcept, so no precondition): an
// index add_*_task() did not return changes nothing and returns false; the getters give a NaN
// error and IkTaskType::kNone. The solve is then what it was.
TEST(WholeBodyIk, ChecksTheTaskIndex) {
  const RobotModel& m = humanoid();
  IkSetup s;
  const Configuration q0 = crouch(m);
  s.targets_from(q0);
  const int n = s.ik.num_tasks();
  for (const int bad :
       {-1, n, n + 1, std::numeric_limits<int>::max(), std::numeric_limits<int>::min()}) {
    Pose far;
    far.position = Vector3d(5.0, 0.0, 0.0);
    EXPECT_FALSE(s.ik.set_target(bad, far)) << bad;
    EXPECT_FALSE(s.ik.set_target_position(bad, far.position)) << bad;
    EXPECT_FALSE(s.ik.set_target_rotation(bad, Matrix3d::Zero())) << bad;
    EXPECT_FALSE(s.ik.set_weight(bad, Vector6d::Ones())) << bad;
    EXPECT_FALSE(s.ik.set_enabled(bad, false)) << bad;
    EXPECT_FALSE(s.ik.set_angular_momentum_target(bad, Vector3d::Ones())) << bad;
    EXPECT_TRUE(s.ik.task_error(bad).array().isNaN().all()) << bad;
    EXPECT_EQ(s.ik.task_type(bad), IkTaskType::kNone) << bad;
    EXPECT_EQ(s.ik.reach_bound(bad, 0), std::numeric_limits<double>::infinity()) << bad;
  }
  EXPECT_EQ(s.ik.num_tasks(), n);
  EXPECT_TRUE(s.ik.set_enabled(s.com, true));
  Configuration q = q0;
  EXPECT_EQ(s.ik.solve(q).status, IkStatus::kConverged);
  EXPECT_LT((q.joints - q0.joints).norm(), 1e-9);
}

// reach_bound() is a bound: over random configurations (joints anywhere in their limits, the
// base anywhere) no two task points are farther apart than it says, by an independent forward
// kinematics; and it is not vacuous: a sole and a palm of the 1.6 m humanoid at most about its
// arm span plus a leg apart (under 3 m), the CoM within 1.5 m of a sole.
TEST(WholeBodyIk, ReachBoundHoldsInEveryConfiguration) {
  const RobotModel& m = humanoid();
  IkSetup s;
  std::mt19937 rng(3);
  Kinematics kin(m);
  const char* frames[] = {"l_sole", "r_sole", "l_palm", "r_palm"};
  double closest = std::numeric_limits<double>::infinity();  // smallest margin seen [m]
  for (int trial = 0; trial < 2000; ++trial) {
    kin.update(test::random_configuration(m, rng));
    std::vector<Vector3d> points = {kin.com()};
    for (const char* f : frames)
      points.push_back(kin.frame_pose(m.frame_index(f)).position);
    const std::vector<int> tasks = {s.com, s.limbs[0], s.limbs[1], s.limbs[2], s.limbs[3]};
    for (std::size_t a = 0; a < tasks.size(); ++a) {
      for (std::size_t b = a + 1; b < tasks.size(); ++b) {
        const double d = (points[a] - points[b]).norm();
        const double bound = s.ik.reach_bound(tasks[a], tasks[b]);
        ASSERT_LE(d, bound) << a << " " << b;
        closest = std::min(closest, bound - d);
      }
    }
  }
  EXPECT_LT(s.ik.reach_bound(s.limbs[0], s.limbs[2]), 3.0);
  EXPECT_LT(s.ik.reach_bound(s.com, s.limbs[0]), 1.5);
  EXPECT_EQ(s.ik.reach_bound(s.com, s.base), std::numeric_limits<double>::infinity());
  EXPECT_GT(closest, 0.0);
}

// Issue 30, item 6: targets farther apart than the robot can ever hold its points (a hand 5 m
// from the feet, the CoM 5 m away) end the solve as kUnreachable, with or without the iteration
// cap of the loop (8), not as kIterationLimit (the damped steps still make progress toward the
// least-squares compromise, so the stall test alone ended at the cap); a far but reachable
// target under the cap stays kIterationLimit (IterationCapEndsWithMaxIterations).
TEST(WholeBodyIk, TargetsBeyondTheRobotsReachAreUnreachable) {
  const RobotModel& m = humanoid();
  for (const int cap : {30, 8, 2}) {
    for (const Vector3d& d : {Vector3d(5, 0, 0), Vector3d(0, -5, 0), Vector3d(0, 0, 5),
                              Vector3d(3, 3, 3), Vector3d(1e6, 0, 0)}) {
      WholeBodyIkParams p;
      p.max_iterations = cap;
      IkSetup s(p);
      const Configuration q0 = crouch(m);
      s.targets_from(q0);
      Kinematics kin(m);
      kin.update(q0);
      Pose lh = kin.frame_pose(m.frame_index("l_palm"));
      lh.position += d;
      s.ik.set_target(s.limbs[2], lh);
      Configuration q = q0;
      EXPECT_EQ(s.ik.solve(q).status, IkStatus::kUnreachable) << cap << " hand " << d.transpose();
      s.targets_from(q0);
      s.ik.set_target_position(s.com, kin.com() + d);
      q = q0;
      EXPECT_EQ(s.ik.solve(q).status, IkStatus::kUnreachable) << cap << " CoM " << d.transpose();
      EXPECT_TRUE(q.joints.allFinite());
    }
  }
}

TEST(WholeBodyIk, RejectsInvalidParams) {
  WholeBodyIkParams p;
  p.max_iterations = 0;
  EXPECT_THROW(WholeBodyIk(humanoid(), p), std::invalid_argument);
  p = {};
  p.damping = 0.0;
  EXPECT_THROW(WholeBodyIk(humanoid(), p), std::invalid_argument);
  p = {};
  p.posture_gain = 2.0;
  EXPECT_THROW(WholeBodyIk(humanoid(), p), std::invalid_argument);
  p = {};
  p.max_tasks = 1;
  WholeBodyIk ik(humanoid(), p);
  ik.add_com_task(Vector3d::Ones());
  EXPECT_THROW(ik.add_com_task(Vector3d::Ones()), std::invalid_argument);
  EXPECT_THROW(WholeBodyIk(humanoid()).add_frame_task(-1, Vector6d::Ones()), std::invalid_argument);
  EXPECT_THROW(WholeBodyIk(humanoid()).add_com_task(Vector3d(-1, 0, 0)), std::invalid_argument);
}

// ---- angular momentum task (paper Sec. V-F) ---------------------------------------------------

// |(I_all dv - I_model omega) / dt| of the step q0 -> q1, with I_all from an independent
// Kinematics at q1 (dv = q1 (-) q0 in the velocity convention of configuration.hpp).
double momentum_deviation(const Configuration& q0, const Configuration& q1, const Vector3d& inertia,
                          double dt) {
  const RobotModel& m = humanoid();
  Eigen::VectorXd dv(m.num_velocities());
  dv.head<3>() = q1.base_position - q0.base_position;
  dv.segment<3>(3) = so3::log(q1.base_rotation * q0.base_rotation.transpose());
  dv.tail(m.num_joints()) = q1.joints - q0.joints;
  Kinematics kin(m);
  kin.update(q1);
  const Vector3d l = kin.centroidal_momentum(dv).tail<3>() - inertia.cwiseProduct(dv.segment<3>(3));
  return l.norm() / dt;
}

// A 1 m/s forward swing of the left foot with the other tasks fixed and the hands free, over 20
// control cycles: returns the mean momentum deviation and checks the limb tasks at every cycle.
double swing_deviation(double weight, bool* tasks_met) {
  const RobotModel& m = humanoid();
  WholeBodyIkParams p;
  p.dt = 0.002;
  p.posture_gain = 0.0;
  IkSetup s(p);
  const Vector3d inertia(15.0, 13.0, 3.5);
  if (weight > 0.0) s.ik.add_angular_momentum_task(Vector3d::Constant(weight), inertia);
  Configuration q = crouch(m);
  s.targets_from(q);
  s.ik.set_enabled(s.limbs[2], false);
  s.ik.set_enabled(s.limbs[3], false);
  Kinematics kin(m);
  kin.update(q);
  Pose foot = kin.frame_pose(m.frame_index("l_sole"));
  foot.position.z() += 0.05;  // lifted
  Configuration q_lift = q;
  s.ik.set_target(s.limbs[0], foot);
  for (int i = 0; i < 40; ++i)
    s.ik.solve(q_lift);
  q = q_lift;
  double sum = 0.0;
  *tasks_met = true;
  constexpr int kCycles = 20;
  for (int c = 0; c < kCycles; ++c) {
    foot.position.x() += 1.0 * p.dt;
    s.ik.set_target(s.limbs[0], foot);
    const Configuration before = q;
    const IkResult r = s.ik.solve(q);
    *tasks_met = *tasks_met && r.status == IkStatus::kConverged;
    sum += momentum_deviation(before, q, inertia, p.dt);
  }
  return sum / kCycles;
}

TEST(WholeBodyIk, AngularMomentumTaskCancelsTheSwingLegsMomentumWithTheFreeArms) {
  bool met_without = false, met_with = false;
  const double without = swing_deviation(0.0, &met_without);
  const double with = swing_deviation(1e-3, &met_with);
  EXPECT_TRUE(met_without);
  EXPECT_TRUE(met_with);  // a soft task: the CoM, base and feet are still met to 1e-7
  // The swing leg (about 13 kg at 1 m/s, 0.3-0.5 m from the CoM) carries a few kg m^2/s.
  EXPECT_GT(without, 0.5);
  // The arms and the waist have far more than the 3 free directions the task needs, so it is
  // met up to its first-order model: I_all is taken at the iterate, the step changes it by
  // O(|dq|) ~ 1e-2 rad per cycle, i.e. a residual of about 1 % of what is cancelled.
  EXPECT_LT(with, 0.02 * without) << "without " << without << " with " << with;
}

TEST(WholeBodyIk, AngularMomentumTaskAllocatesNothingAndNeedsAControlPeriod) {
  const RobotModel& m = humanoid();
  WholeBodyIk no_dt(m, WholeBodyIkParams{});
  EXPECT_THROW(no_dt.add_angular_momentum_task(Vector3d::Ones(), Vector3d::Ones()),
               std::invalid_argument);
  WholeBodyIkParams p;
  p.dt = 0.002;
  IkSetup s(p);
  EXPECT_THROW(s.ik.add_angular_momentum_task(Vector3d::Ones(), Vector3d(1.0, -1.0, 1.0)),
               std::invalid_argument);
  const int t = s.ik.add_angular_momentum_task(Vector3d::Constant(1e-3), Vector3d(15, 13, 3.5));
  const Configuration q0 = crouch(m);
  s.targets_from(q0);
  Kinematics kin(m);
  kin.update(q0);
  s.ik.set_target_position(s.com, kin.com() + Vector3d(2e-4, 0.0, 0.0));  // 0.1 m/s
  s.ik.set_angular_momentum_target(t, Vector3d(0.0, 0.0, 0.1));
  Configuration q = q0;
  test::AllocationScope scope;
  const IkResult r = s.ik.solve(q);
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_EQ(r.status, IkStatus::kConverged);
  EXPECT_EQ(s.ik.task_type(t), IkTaskType::kAngularMomentum);
}

}  // namespace
}  // namespace mcpc::robot
