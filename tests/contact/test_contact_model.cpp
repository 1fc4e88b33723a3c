// Contact model: friction pyramids, eq. (8) generators, inner margins, grasps, validation,
// cone membership and the fixed-capacity contact set.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "common/alloc_counter.hpp"
#include "mcpc/contact/contact.hpp"
#include "mcpc/contact/contact_set.hpp"
#include "mcpc/contact/nnls.hpp"
#include "mcpc/math/so3.hpp"
#include "paper_contact_sets.hpp"

namespace {

using namespace mcpc;
using namespace mcpc::contact;
using scenes::rectangle;

SurfaceContactParams foot_params(double margin = 0.0) {
  SurfaceContactParams p;
  p.vertices = rectangle(-0.1, 0.1, -0.05, 0.05);
  p.inner_margin = margin;
  return p;
}

// Expects the constructor to throw std::invalid_argument whose message names `field`.
template <typename F>
void expect_rejected(F&& make, const std::string& field) {
  try {
    make();
    ADD_FAILURE() << "accepted invalid " << field;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
  }
}

// Every ridge carries a unit normal force per unit lambda (lambda = normal force [N] at any mu,
// so the solvers' regularization means the same at every mu) and lies on the cone.
TEST(FrictionPyramid, RidgesHaveUnitNormalComponentAndLieOnTheCone) {
  for (const double mu : {0.0, 0.3, 0.6, 1.5, 1e3, 1e6}) {
    for (int k = 3; k <= 8; ++k) {
      const auto rho = friction_pyramid(mu, k);
      ASSERT_EQ(rho.cols(), k);
      for (int j = 0; j < k; ++j) {
        EXPECT_EQ(rho(2, j), 1.0);
        // |f_t| = mu f_n, to rounding of cos and sin (relative 1e-15 of mu)
        EXPECT_NEAR(rho.col(j).head<2>().norm(), mu, 1e-15 * std::max(1.0, mu));
      }
    }
  }
}

TEST(Contact, GeneratorsFollowEq8InWorld) {
  SurfaceContactParams p = foot_params();
  p.ridges = 5;
  Contact c = Contact::surface(p);
  ASSERT_EQ(c.num_generators(), 20);
  const Matrix3d rot = so3::from_euler_zyx(Vector3d(0.2, -0.4, 1.1));
  const Vector3d pos(1.3, -0.7, 0.25);
  ASSERT_TRUE(c.set_pose(rot, pos));
  const Vector3d point(0.9, 0.1, 1.0);
  Eigen::MatrixXd g(6, c.num_generators());
  c.world_generators(point, g);
  const auto rho = friction_pyramid(p.friction, p.ridges);
  for (int j = 0; j < 4; ++j) {
    const Vector3d vertex_world = pos + rot * p.vertices[static_cast<std::size_t>(j)];
    for (int k = 0; k < p.ridges; ++k) {
      const Vector3d r = rot * rho.col(k);
      const int col = j * p.ridges + k;
      EXPECT_LE((g.col(col).head<3>() - r).norm(), 1e-15);
      EXPECT_LE((g.col(col).tail<3>() - (vertex_world - point).cross(r)).norm(), 1e-14);
    }
  }
}

TEST(Contact, LocalAndWorldWrenchOfLambda) {
  Contact c = Contact::surface(foot_params());
  const Matrix3d rot = so3::from_euler_zyx(Vector3d(0.3, 0.1, -0.5));
  const Vector3d pos(0.2, 0.4, 0.1);
  c.set_pose(rot, pos);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.0, 50.0);
  Eigen::VectorXd lambda(c.num_generators());
  for (int j = 0; j < lambda.size(); ++j)
    lambda(j) = u(rng);
  Eigen::MatrixXd g(6, c.num_generators());
  c.world_generators(pos, g);  // moments about the contact origin
  const Vector6d world = c.world_wrench(lambda);
  EXPECT_LE((world - g * lambda).norm(), 1e-12 * world.norm());
  const Vector6d local = c.local_wrench(lambda);
  EXPECT_LE((c.local_to_world(local) - world).norm(), 1e-12 * world.norm());
  EXPECT_LE((c.world_to_local(world) - local).norm(), 1e-12 * world.norm());
  // Normal force = sum of lambda for a surface contact (each ridge's normal component is 1).
  EXPECT_NEAR(local(2), lambda.sum(), 1e-10);
}

TEST(Contact, InnerMarginShrinksEveryEdge) {
  Contact c = Contact::surface(foot_params(0.01));
  for (int j = 0; j < 4; ++j) {
    EXPECT_NEAR(std::abs(c.vertex(j).x()), 0.09, 1e-15);
    EXPECT_NEAR(std::abs(c.vertex(j).y()), 0.04, 1e-15);
  }
  // Regular hexagon of circumradius 0.1 (clockwise order, to test orientation handling): the
  // shrunk polygon is the hexagon of apothem a - margin, i.e. circumradius scaled the same.
  SurfaceContactParams p;
  for (int k = 0; k < 6; ++k) {
    const double t = -k * 3.14159265358979323846 / 3.0;
    p.vertices.emplace_back(0.1 * std::cos(t), 0.1 * std::sin(t), 0.0);
  }
  p.inner_margin = 0.02;
  Contact h = Contact::surface(p);
  const double apothem = 0.1 * std::cos(3.14159265358979323846 / 6.0);
  const double expected = 0.1 * (apothem - 0.02) / apothem;
  for (int j = 0; j < 6; ++j)
    EXPECT_NEAR(h.vertex(j).norm(), expected, 1e-15);
  // Collinear vertices (a line contact) shrink along the line.
  SurfaceContactParams line;
  line.vertices = {Vector3d(-0.1, 0, 0), Vector3d(0.0, 0, 0), Vector3d(0.1, 0, 0)};
  line.inner_margin = 0.03;
  Contact l = Contact::surface(line);
  EXPECT_NEAR(l.vertex(0).x(), -0.07, 1e-15);
  EXPECT_NEAR(l.vertex(1).x(), 0.0, 1e-15);
  EXPECT_NEAR(l.vertex(2).x(), 0.07, 1e-15);
}

TEST(Contact, BadGeometryIsRejectedWithTheField) {
  expect_rejected([] { Contact::surface(SurfaceContactParams{}); }, "vertices");
  expect_rejected(
      [] {
        SurfaceContactParams p = foot_params();
        p.vertices[1].y() = std::nan("");
        Contact::surface(p);
      },
      "vertices");
  expect_rejected(
      [] {
        SurfaceContactParams p = foot_params();
        p.friction = -0.1;
        Contact::surface(p);
      },
      "friction");
  expect_rejected(
      [] {
        SurfaceContactParams p = foot_params();
        p.friction = std::numeric_limits<double>::infinity();
        Contact::surface(p);
      },
      "friction");
  expect_rejected(
      [] {
        SurfaceContactParams p = foot_params();
        p.ridges = 2;
        Contact::surface(p);
      },
      "ridges");
  expect_rejected(
      [] {
        SurfaceContactParams p = foot_params();
        p.capacity.max_ridges = 4;
        p.ridges = 6;
        Contact::surface(p);
      },
      "ridges");
  expect_rejected(
      [] {
        SurfaceContactParams p = foot_params();
        p.capacity.max_vertices = 3;
        Contact::surface(p);
      },
      "vertices");
  expect_rejected(
      [] {
        SurfaceContactParams p = foot_params();
        p.capacity.max_vertices = kMaxContactVertices + 1;
        Contact::surface(p);
      },
      "capacity.max_vertices");
  expect_rejected([] { Contact::surface(foot_params(0.05)); }, "inner_margin");  // too wide
  expect_rejected([] { Contact::surface(foot_params(-0.01)); }, "inner_margin");
  expect_rejected(
      [] {
        SurfaceContactParams p = foot_params(0.001);
        p.vertices = {Vector3d(0, 0, 0), Vector3d(0.1, 0, 0), Vector3d(0.02, 0.02, 0),
                      Vector3d(0, 0.1, 0)};  // not convex
        Contact::surface(p);
      },
      "vertices");
  expect_rejected(
      [] {
        GraspContactParams p;
        GraspVertex v;
        v.rotation = 2.0 * Matrix3d::Identity();
        p.vertices = {v};
        Contact::grasp(p);
      },
      "vertices");
  expect_rejected([] { Contact::grasp(GraspContactParams{}); }, "vertices");
  // Degenerate but valid: a point contact, collinear vertices, mu = 0.
  SurfaceContactParams point;
  point.vertices = {Vector3d::Zero()};
  EXPECT_EQ(Contact::surface(point).num_generators(), 4);
  SurfaceContactParams line;
  line.vertices = {Vector3d(-0.1, 0, 0), Vector3d(0.0, 0, 0), Vector3d(0.1, 0, 0)};
  line.friction = 0.0;
  EXPECT_EQ(Contact::surface(line).num_generators(), 12);
}

TEST(Contact, SetPoseRejectsNonFinite) {
  Contact c = Contact::surface(foot_params());
  c.set_pose(Matrix3d::Identity(), Vector3d(1, 2, 3));
  Matrix3d bad = Matrix3d::Identity();
  bad(0, 1) = std::nan("");
  EXPECT_FALSE(c.set_pose(bad, Vector3d::Zero()));
  EXPECT_FALSE(c.set_pose(Matrix3d::Identity(), Vector3d(0, std::nan(""), 0)));
  EXPECT_EQ(c.position(), Vector3d(1, 2, 3));
}

// Issue 30, item 6: a matrix that is no rotation (zero, a reflection, a scaling, a shear, a
// rotation off by 1e-3) is refused like a non-finite one, and the contact keeps its pose and its
// generators: the wrench solver still carries the weight on it. (Accepted, such a "rotation" made
// solve_wrench report converged with zero force.) Orthonormal to rounding is accepted.
TEST(Contact, SetPoseRejectsMatricesThatAreNoRotation) {
  const Matrix3d tilt = so3::exp(Vector3d(0.2, -0.1, 0.3));
  Matrix3d shear = Matrix3d::Identity();
  shear(0, 1) = 0.5;
  const Matrix3d bad[] = {Matrix3d::Zero(),
                          Vector3d(1.0, 1.0, -1.0).asDiagonal(),
                          -Matrix3d::Identity(),
                          2.0 * tilt,
                          0.5 * Matrix3d::Identity(),
                          shear,
                          tilt + 1e-3 * Matrix3d::Ones()};
  for (const Matrix3d& r : bad) {
    Contact c = Contact::surface(foot_params());
    ASSERT_TRUE(c.set_pose(tilt, Vector3d(1, 2, 3)));
    EXPECT_FALSE(c.set_pose(r, Vector3d::Zero())) << r;
    EXPECT_EQ(c.rotation(), tilt);
    EXPECT_EQ(c.position(), Vector3d(1, 2, 3));
    // The generators still those of the tilted pose: the normal force is along tilt's z.
    Eigen::MatrixXd g(6, c.num_generators());
    c.world_generators(Vector3d(1, 2, 3), g);
    for (int k = 0; k < c.num_generators(); ++k)
      EXPECT_NEAR(g.col(k).head<3>().dot(tilt.col(2)), 1.0, 1e-12) << k;
  }
  Contact c = Contact::surface(foot_params());
  Eigen::Quaterniond q(Eigen::AngleAxisd(0.7, Vector3d(1, 1, 1).normalized()));
  EXPECT_TRUE(c.set_pose(q.toRotationMatrix(), Vector3d::Zero()));
}

TEST(Contact, SurfaceCannotPullGraspCan) {
  const Contact foot = Contact::surface(foot_params());
  Vector6d push = Vector6d::Zero();
  push(2) = 300.0;
  Vector6d pull = -push;
  EXPECT_TRUE(foot.contains(push, 1e-9 * push.norm()));
  EXPECT_FALSE(foot.contains(pull, 1.0));
  // The nearest point of the cone to a pure pull is zero wrench: distance = |pull|.
  NnlsSolver ws(NnlsParams{6, kMaxContactGenerators, 0});
  EXPECT_NEAR(foot.cone_distance(pull, ws), pull.norm(), 1e-9 * pull.norm());
  // Friction beyond mu is outside, inside mu (at the centre) is inside.
  // The 4-ridge pyramid (ridges along +-x, +-y) is |f_x| + |f_y| <= mu f_z, inside the cone.
  Vector6d slide = push;
  slide(0) = 0.55 * 300.0;
  EXPECT_TRUE(foot.contains(slide, 1e-6));
  slide(0) = 0.65 * 300.0;
  EXPECT_FALSE(foot.contains(slide, 1.0));
  slide(0) = 0.35 * 300.0;
  slide(1) = 0.35 * 300.0;  // inside the Coulomb cone (0.49 < 0.6), outside the pyramid
  EXPECT_FALSE(foot.contains(slide, 1.0));
  // CoP outside the sole (x = 0.15 > 0.1) cannot be produced.
  Vector6d tilt = push;
  tilt(4) = -0.15 * 300.0;  // n_y = -x f_z
  EXPECT_FALSE(foot.contains(tilt, 1.0));
  tilt(4) = -0.08 * 300.0;
  EXPECT_TRUE(foot.contains(tilt, 1e-6));

  const Contact hand = scenes::rung_grasp(to_index(Limb::kLeftHand));
  for (int axis = 0; axis < 3; ++axis) {
    for (const double sign : {1.0, -1.0}) {
      Vector6d f = Vector6d::Zero();
      f(axis) = sign * 200.0;
      EXPECT_TRUE(hand.contains(f, 1e-9 * 200.0)) << "axis " << axis << " sign " << sign;
    }
  }
}

TEST(Contact, ConeDistanceIsZeroInsideAndExactForARay) {
  const Contact foot = Contact::surface(foot_params());
  NnlsSolver ws(NnlsParams{6, kMaxContactGenerators, 0});
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0.0, 30.0);
  for (int t = 0; t < 50; ++t) {
    Eigen::VectorXd lambda(foot.num_generators());
    for (int j = 0; j < lambda.size(); ++j)
      lambda(j) = u(rng);
    const Vector6d w = foot.local_wrench(lambda);
    EXPECT_LE(foot.cone_distance(w, ws), 1e-10 * w.norm());
  }
  // A single vertex with mu = 0 is the ray of +z force.
  SurfaceContactParams p;
  p.vertices = {Vector3d::Zero()};
  p.friction = 0.0;
  const Contact ray = Contact::surface(p);
  Vector6d w = Vector6d::Zero();
  w << 1.0, 0.0, -1.0, 0.0, 0.0, 0.0;
  EXPECT_NEAR(ray.cone_distance(w, ws), std::sqrt(2.0), 1e-14);
  w(2) = 2.0;
  EXPECT_NEAR(ray.cone_distance(w, ws), 1.0, 1e-14);
  Vector6d nan_w = w;
  nan_w(5) = std::nan("");
  EXPECT_TRUE(std::isinf(ray.cone_distance(nan_w, ws)));
  mcpc::test::AllocationScope scope;
  foot.cone_distance(w, ws);
  EXPECT_EQ(scope.count(), 0u);
}

TEST(ContactSet, AddRemoveReposeWithoutAllocation) {
  const Contact lf = scenes::sole(to_index(Limb::kLeftFoot));
  const Contact rf = scenes::sole(to_index(Limb::kRightFoot));
  const Contact lh = scenes::rung_grasp(to_index(Limb::kLeftHand));
  ContactSet set(3);
  {
    mcpc::test::AllocationScope scope;
    EXPECT_TRUE(set.add(lf));
    EXPECT_TRUE(set.add(rf));
    EXPECT_FALSE(set.add(rf));  // one contact per limb
    EXPECT_TRUE(set.add(lh));
    EXPECT_TRUE(
        set.set_pose(to_index(Limb::kRightFoot), Matrix3d::Identity(), Vector3d(0, -0.1, 0.02)));
    EXPECT_FALSE(set.set_pose(7, Matrix3d::Identity(), Vector3d::Zero()));
    EXPECT_TRUE(set.remove(to_index(Limb::kLeftFoot)));
    EXPECT_FALSE(set.remove(to_index(Limb::kLeftFoot)));
    EXPECT_TRUE(set.set(lf));
    EXPECT_EQ(scope.count(), 0u);
  }
  EXPECT_EQ(set.size(), 3);
  EXPECT_FALSE(set.add(scenes::palm(to_index(Limb::kRightHand))));  // full
  EXPECT_EQ(set[0].limb(), to_index(Limb::kRightFoot));             // order of the others kept
  EXPECT_EQ(set[1].limb(), to_index(Limb::kLeftHand));
  EXPECT_EQ(set[2].limb(), to_index(Limb::kLeftFoot));
  ASSERT_NE(set.find(to_index(Limb::kRightFoot)), nullptr);
  EXPECT_NEAR(set.find(to_index(Limb::kRightFoot))->position().z(), 0.02, 0.0);
  EXPECT_EQ(set.find(to_index(Limb::kRightHand)), nullptr);
  EXPECT_EQ(set.num_generators(), 16 + 16 + 32);
  set.clear();
  EXPECT_TRUE(set.empty());
  EXPECT_THROW(ContactSet(0), std::invalid_argument);
}

}  // namespace
