// Kinematics without MuJoCo: Jacobians against central finite differences of the forward
// kinematics, the CoM Jacobian likewise, the centroidal momentum matrix against the direct sum
// over bodies, and allocation-freedom of every runtime call.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "common/alloc_counter.hpp"
#include "humanoid.hpp"
#include "mcpc/robot/kinematics.hpp"

namespace mcpc::robot {
namespace {

using test::humanoid;

// Central differences with step h: truncation O(h^2 |x'''|) ~ 1e-12, round-off
// O(eps |x| / h) ~ 1e-10 for h = 1e-6 and |x| ~ 1 m, so 1e-8 bounds the error with margin.
constexpr double kH = 1e-6;
constexpr double kFdTol = 1e-8;

Configuration displaced(const Configuration& q, int i, double h) {
  Eigen::VectorXd v = Eigen::VectorXd::Zero(kBaseDof + q.joints.size());
  v(i) = 1.0;
  Configuration out = q;
  integrate(out, v, h);
  return out;
}

TEST(Kinematics, FrameJacobiansMatchFiniteDifferences) {
  const RobotModel& m = humanoid();
  Kinematics kin(m), kp(m), km(m);
  std::mt19937 rng(11);
  Matrix6Xd jac(6, m.num_velocities());
  for (int s = 0; s < 5; ++s) {
    const Configuration q = test::random_configuration(m, rng);
    kin.update(q);
    for (int i = 0; i < m.num_velocities(); ++i) {
      kp.update(displaced(q, i, kH));
      km.update(displaced(q, i, -kH));
      for (int f = 0; f < m.num_frames(); ++f) {
        kin.frame_jacobian(f, jac);
        const Pose a = kp.frame_pose(f), b = km.frame_pose(f);
        const Vector3d dv = (a.position - b.position) / (2.0 * kH);
        const Vector3d dw = so3::log(a.rotation * b.rotation.transpose()) / (2.0 * kH);
        EXPECT_LT((jac.col(i).head<3>() - dv).norm(), kFdTol) << m.frame(f).name << " col " << i;
        EXPECT_LT((jac.col(i).tail<3>() - dw).norm(), kFdTol) << m.frame(f).name << " col " << i;
      }
    }
  }
}

TEST(Kinematics, ComJacobianMatchesFiniteDifferences) {
  const RobotModel& m = humanoid();
  Kinematics kin(m), kp(m), km(m);
  std::mt19937 rng(12);
  Matrix3Xd jac(3, m.num_velocities());
  for (int s = 0; s < 10; ++s) {
    const Configuration q = test::random_configuration(m, rng);
    kin.update(q);
    kin.com_jacobian(jac);
    for (int i = 0; i < m.num_velocities(); ++i) {
      kp.update(displaced(q, i, kH));
      km.update(displaced(q, i, -kH));
      EXPECT_LT((jac.col(i) - (kp.com() - km.com()) / (2.0 * kH)).norm(), kFdTol) << i;
    }
  }
}

TEST(Kinematics, CentroidalMomentumMatrixMatchesBodySums) {
  const RobotModel& m = humanoid();
  Kinematics kin(m);
  std::mt19937 rng(13);
  std::normal_distribution<double> n(0.0, 1.0);
  Matrix6Xd cmm(6, m.num_velocities()), jac(6, m.num_velocities());
  Matrix3Xd jc(3, m.num_velocities());
  for (int s = 0; s < 10; ++s) {
    const Configuration q = test::random_configuration(m, rng);
    kin.update(q);
    kin.centroidal_momentum_matrix(cmm);
    kin.com_jacobian(jc);
    // Linear rows: total mass times the CoM Jacobian.
    EXPECT_LT((cmm.topRows<3>() - m.total_mass() * jc).cwiseAbs().maxCoeff(), 1e-10);
    // Angular rows: sum over bodies of m (c_i - c) x J_ci + I_i^w J_wi, with J from the
    // point Jacobians of the body CoMs.
    Eigen::MatrixXd ref = Eigen::MatrixXd::Zero(3, m.num_velocities());
    for (int b = 0; b < m.num_bodies(); ++b) {
      const Body& body = m.body(b);
      const Pose& x = kin.body_pose(b);
      const Vector3d c = x.act(body.com);
      kin.point_jacobian(b, c, jac);
      const Matrix3d iw = x.rotation * body.inertia * x.rotation.transpose();
      ref += body.mass * so3::hat(c - kin.com()) * jac.topRows<3>() + iw * jac.bottomRows<3>();
    }
    EXPECT_LT((cmm.bottomRows<3>() - ref).cwiseAbs().maxCoeff(), 1e-10);
    // I_base block = composite inertia about the CoM, symmetric positive definite.
    const Matrix3d ig = kin.composite_inertia_com();
    EXPECT_LT((cmm.block<3, 3>(3, 3) - ig).cwiseAbs().maxCoeff(), 1e-10);
    EXPECT_LT((ig - ig.transpose()).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix3d>(ig).eigenvalues().minCoeff(), 0.0);
    Eigen::VectorXd v(m.num_velocities());
    for (Eigen::Index i = 0; i < v.size(); ++i)
      v(i) = n(rng);
    EXPECT_LT((kin.centroidal_momentum(v) - cmm * v).cwiseAbs().maxCoeff(), 1e-9);
  }
}

// The angular rows of the centroidal momentum matrix against finite differences of the forward
// kinematics alone (no Jacobian of mcpc involved): L_G = sum_b m_b (c_b - c) x c-dot_b +
// R_b I_b R_b^T omega_b, with c-dot_b and omega_b the central differences of each body's CoM and
// rotation along velocity direction i. Each difference is good to kFdTol (see above), so the sum
// is good to kFdTol sum_b (m_b |c_b - c| + ||I_b||).
TEST(Kinematics, CentroidalMomentumAngularRowsMatchFiniteDifferences) {
  const RobotModel& m = humanoid();
  Kinematics kin(m), kp(m), km(m);
  std::mt19937 rng(17);
  Matrix6Xd cmm(6, m.num_velocities());
  for (int s = 0; s < 4; ++s) {
    const Configuration q = test::random_configuration(m, rng);
    kin.update(q);
    kin.centroidal_momentum_matrix(cmm);
    double tol = 0.0;
    for (int b = 0; b < m.num_bodies(); ++b) {
      const Vector3d c = kin.body_pose(b).act(m.body(b).com);
      tol += kFdTol * (m.body(b).mass * (c - kin.com()).norm() + m.body(b).inertia.norm());
    }
    for (int i = 0; i < m.num_velocities(); ++i) {
      kp.update(displaced(q, i, kH));
      km.update(displaced(q, i, -kH));
      Vector3d l = Vector3d::Zero();
      for (int b = 0; b < m.num_bodies(); ++b) {
        const Body& body = m.body(b);
        const Pose& x = kin.body_pose(b);
        const Vector3d c = x.act(body.com);
        const Vector3d c_dot =
            (kp.body_pose(b).act(body.com) - km.body_pose(b).act(body.com)) / (2.0 * kH);
        const Vector3d omega =
            so3::log(kp.body_pose(b).rotation * km.body_pose(b).rotation.transpose()) / (2.0 * kH);
        l += body.mass * (c - kin.com()).cross(c_dot) +
             x.rotation * body.inertia * x.rotation.transpose() * omega;
      }
      EXPECT_LT((cmm.col(i).tail<3>() - l).norm(), tol) << "column " << i;
    }
  }
}

TEST(Kinematics, PrismaticAndContinuousJointsMatchFiniteDifferences) {
  // The fixture with its revolute shoulder made prismatic, then continuous (no limits).
  std::ifstream in(test::robot_fixture("two_link.urdf"));
  std::stringstream buf;
  buf << in.rdbuf();
  const std::string xml = buf.str();
  const std::string from = R"(name="shoulder" type="revolute")";
  for (const char* type : {"prismatic", "continuous"}) {
    std::string s = xml;
    s.replace(s.find(from), from.size(), std::string(R"(name="shoulder" type=")") + type + "\"");
    const RobotModel m = RobotModel::from_urdf_string(s);
    EXPECT_EQ(m.body(1).type,
              std::string(type) == "prismatic" ? JointType::kPrismatic : JointType::kRevolute);
    if (std::string(type) == "continuous") {
      EXPECT_TRUE(std::isinf(m.joint(0).upper));
    }
    Kinematics kin(m), kp(m), km(m);
    Matrix6Xd jac(6, m.num_velocities()), cmm(6, m.num_velocities());
    Matrix3Xd jc(3, m.num_velocities());
    Configuration q(1);
    q.base_position = Vector3d(0.3, -0.2, 0.9);
    q.base_rotation = so3::exp(Vector3d(0.4, -0.3, 1.2));
    q.joints(0) = 0.37;
    kin.update(q);
    kin.com_jacobian(jc);
    kin.centroidal_momentum_matrix(cmm);
    EXPECT_LT((cmm.topRows<3>() - m.total_mass() * jc).cwiseAbs().maxCoeff(), 1e-12) << type;
    for (int i = 0; i < m.num_velocities(); ++i) {
      kp.update(displaced(q, i, kH));
      km.update(displaced(q, i, -kH));
      EXPECT_LT((jc.col(i) - (kp.com() - km.com()) / (2.0 * kH)).norm(), kFdTol) << type << i;
      for (int f = 0; f < m.num_frames(); ++f) {
        kin.frame_jacobian(f, jac);
        const Pose a = kp.frame_pose(f), b = km.frame_pose(f);
        EXPECT_LT((jac.col(i).head<3>() - (a.position - b.position) / (2.0 * kH)).norm(), kFdTol);
        EXPECT_LT(
            (jac.col(i).tail<3>() - so3::log(a.rotation * b.rotation.transpose()) / (2.0 * kH))
                .norm(),
            kFdTol);
      }
    }
    // Angular momentum from the matrix equals the body sum for a random velocity.
    const Eigen::VectorXd v =
        (Eigen::VectorXd(7) << 0.1, -0.2, 0.3, 0.5, -0.4, 0.7, 1.3).finished();
    EXPECT_LT((kin.centroidal_momentum(v) - cmm * v).cwiseAbs().maxCoeff(), 1e-12) << type;
  }
}

// update() rotates two columns of the parent's rotation for a joint about a coordinate axis of
// an unrotated placement, and multiplies matrices otherwise: every kind against the plain
// composition parent * placement * exp(axis q) (the humanoid: x, y and z axes; the fixture with
// its shoulder's placement rotated and its axis skewed or on x or z).
// Both forms of update(): the AVX2 + FMA one (batched sin and cos, when the CPU has them) and the
// portable one, each against the composition of the placements and so3::exp joint rotations.
TEST(Kinematics, ForwardKinematicsEqualsPoseComposition) {
  const auto check_form = [](const RobotModel& m, const Configuration& q, const std::string& name,
                             bool simd) {
    Kinematics kin(m, simd);
    kin.update(q);
    std::vector<Pose> x(static_cast<std::size_t>(m.num_bodies()));
    x[0].rotation = q.base_rotation;
    x[0].position = q.base_position;
    Vector3d mc = m.body(0).mass * x[0].act(m.body(0).com);
    for (int b = 1; b < m.num_bodies(); ++b) {
      const Body& body = m.body(b);
      Pose joint;
      if (body.type == JointType::kRevolute) {
        joint.rotation = so3::exp(q.joints(b - 1) * body.axis);
      } else {
        joint.position = q.joints(b - 1) * body.axis;
      }
      x[static_cast<std::size_t>(b)] =
          x[static_cast<std::size_t>(body.parent)] * body.placement * joint;
      const Pose& xb = x[static_cast<std::size_t>(b)];
      const Pose& got = kin.body_pose(b);
      EXPECT_LT((got.rotation - xb.rotation).cwiseAbs().maxCoeff(), 1e-12) << name << " body " << b;
      EXPECT_LT((got.position - xb.position).cwiseAbs().maxCoeff(), 1e-12) << name << " body " << b;
      mc += body.mass * xb.act(body.com);
    }
    EXPECT_LT((kin.com() - mc / m.total_mass()).cwiseAbs().maxCoeff(), 1e-12) << name;
  };
  const auto check = [&check_form](const RobotModel& m, const Configuration& q,
                                   const std::string& name) {
    check_form(m, q, name + " (AVX2 form)", true);
    check_form(m, q, name + " (portable form)", false);
  };
  std::mt19937 rng(21);
  for (int k = 0; k < 3; ++k)
    check(humanoid(), test::random_configuration(humanoid(), rng), "humanoid");
  // Joint angles beyond the AVX2 reduction's range (continuous joints turned many times) go
  // through the C library: the same poses.
  Configuration far = test::random_configuration(humanoid(), rng);
  far.joints(0) += 2.0e6;
  far.joints(humanoid().num_joints() - 1) -= 5.0e6;
  check(humanoid(), far, "humanoid, angles of 1e6 rad");
  std::ifstream in(test::robot_fixture("two_link.urdf"));
  std::stringstream buf;
  buf << in.rdbuf();
  const std::string xml = buf.str();
  const std::string origin = R"(<origin xyz="0 0.2 0" rpy="0 0 0"/>)";
  const std::string axis = R"(<axis xyz="0 1 0"/>)";
  const char* variants[][2] = {{"0.3 -0.2 0.5", "0 0.6 0.8"},
                               {"0 0 0", "0 0.6 0.8"},
                               {"0.3 -0.2 0.5", "1 0 0"},
                               {"0 0 0", "1 0 0"},
                               {"0 0 0", "0 0 1"}};
  for (const auto& v : variants) {
    std::string s = xml;
    s.replace(s.find(origin), origin.size(),
              std::string(R"(<origin xyz="0 0.2 0" rpy=")") + v[0] + "\"/>");
    s.replace(s.find(axis), axis.size(), std::string(R"(<axis xyz=")") + v[1] + "\"/>");
    const RobotModel m = RobotModel::from_urdf_string(s);
    Configuration q(1);
    q.base_position = Vector3d(0.3, -0.2, 0.9);
    q.base_rotation = so3::exp(Vector3d(0.4, -0.3, 1.2));
    q.joints(0) = 0.37;
    check(m, q, std::string("rpy ") + v[0] + ", axis " + v[1]);
  }
}

TEST(Kinematics, RuntimeCallsAllocateNothing) {
  const RobotModel& m = humanoid();
  Kinematics kin(m);
  std::mt19937 rng(14);
  const Configuration q = test::random_configuration(m, rng);
  Matrix6Xd jac(6, m.num_velocities()), cmm(6, m.num_velocities());
  Matrix3Xd jc(3, m.num_velocities());
  const Eigen::VectorXd v = Eigen::VectorXd::Ones(m.num_velocities());
  Vector6d h;
  Matrix3d ig;
  test::AllocationScope scope;
  kin.update(q);
  for (int f = 0; f < m.num_frames(); ++f) {
    const Pose x = kin.frame_pose(f);
    kin.frame_jacobian(f, jac);
    (void)x;
  }
  kin.com_jacobian(jc);
  kin.centroidal_momentum_matrix(cmm);
  h = kin.centroidal_momentum(v);
  ig = kin.composite_inertia_com();
  EXPECT_EQ(scope.count(), 0u);
  EXPECT_TRUE(h.allFinite() && ig.allFinite());
}

TEST(Kinematics, HumanoidCompositeInertiaIsPlausible) {
  // In the nominal crouch the whole-body inertia about the CoM of a 105 kg, 1.8 m humanoid is
  // of order m h^2 / 12 about the horizontal axes (~ 15-25 kg m^2) and much smaller about z.
  const RobotModel& m = humanoid();
  Kinematics kin(m);
  Configuration q = m.neutral_configuration();
  kin.update(q);
  const Matrix3d ig = kin.composite_inertia_com();
  EXPECT_GT(ig(0, 0), 8.0);
  EXPECT_LT(ig(0, 0), 30.0);
  EXPECT_GT(ig(1, 1), 8.0);
  EXPECT_LT(ig(1, 1), 30.0);
  EXPECT_LT(ig(2, 2), 0.3 * ig(0, 0));
}

}  // namespace
}  // namespace mcpc::robot
