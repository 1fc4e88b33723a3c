// Kinematics of the humanoid against MuJoCo's own computation on the MJCF generated from the same
// description: FK of every body and site, Jacobians (mj_jacBody, mj_jacSite), CoM (subtree_com),
// CoM Jacobian (mj_jacSubtreeCom) and centroidal momentum (mj_subtreeVel) at random
// configurations and velocities. Both sides are double precision computations of the same
// quantities, so they agree to round-off; 1e-9 (m, rad, kg m/s) is the bound of the issue.
#include <gtest/gtest.h>

#include <random>

#include "humanoid.hpp"
#include "mcpc/robot/kinematics.hpp"
#include "mujoco_model.hpp"

namespace mcpc::robot {
namespace {

using test::humanoid;

constexpr double kTol = 1e-9;
constexpr int kSamples = 50;

class KinematicsVsMujoco : public ::testing::Test {
 protected:
  KinematicsVsMujoco() : mj_(test::humanoid_mjcf_path(), humanoid()), kin_(humanoid()) {}
  test::MujocoModel mj_;
  Kinematics kin_;
  std::mt19937 rng_{20260613};
};

TEST_F(KinematicsVsMujoco, ForwardKinematicsOfAllBodiesAndSites) {
  const RobotModel& model = humanoid();
  int bodies = 0, sites = 0;
  for (int s = 0; s < kSamples; ++s) {
    const Configuration q = test::random_configuration(model, rng_);
    kin_.update(q);
    mj_.set(q);
    for (int f = 0; f < model.num_frames(); ++f) {
      const Pose x = kin_.frame_pose(f);
      const std::string& name = model.frame(f).name;
      const mjtNum* pos = nullptr;
      const mjtNum* mat = nullptr;
      if (const int b = mj_name2id(mj_.m(), mjOBJ_BODY, name.c_str()); b >= 0) {
        pos = mj_.d()->xpos + 3 * b;
        mat = mj_.d()->xmat + 9 * b;
        ++bodies;
      } else if (const int site = mj_name2id(mj_.m(), mjOBJ_SITE, name.c_str()); site >= 0) {
        pos = mj_.d()->site_xpos + 3 * site;
        mat = mj_.d()->site_xmat + 9 * site;
        ++sites;
      }
      ASSERT_NE(pos, nullptr) << "frame " << name << " is neither a body nor a site in the MJCF";
      for (int r = 0; r < 3; ++r) {
        EXPECT_NEAR(x.position(r), pos[r], kTol) << name;
        for (int c = 0; c < 3; ++c)
          EXPECT_NEAR(x.rotation(r, c), mat[3 * r + c], kTol) << name;
      }
    }
  }
  EXPECT_EQ(bodies, kSamples * (model.num_bodies() + 4));  // + 2 soles, 2 hands (fixed bodies)
  EXPECT_GT(sites, 0);
}

TEST_F(KinematicsVsMujoco, FrameJacobians) {
  const RobotModel& model = humanoid();
  const int nv_mj = mj_.m()->nv;
  std::vector<mjtNum> jp(static_cast<std::size_t>(3 * nv_mj)), jr(jp.size());
  std::vector<mjtNum> j6(static_cast<std::size_t>(6 * nv_mj));
  Matrix6Xd jac(6, model.num_velocities());
  for (int s = 0; s < kSamples; ++s) {
    const Configuration q = test::random_configuration(model, rng_);
    kin_.update(q);
    mj_.set(q);
    for (int f = 0; f < model.num_frames(); ++f) {
      const std::string& name = model.frame(f).name;
      if (const int b = mj_name2id(mj_.m(), mjOBJ_BODY, name.c_str()); b >= 0) {
        mj_jacBody(mj_.m(), mj_.d(), jp.data(), jr.data(), b);
      } else {
        const int site = mj_name2id(mj_.m(), mjOBJ_SITE, name.c_str());
        ASSERT_GE(site, 0) << name;
        mj_jacSite(mj_.m(), mj_.d(), jp.data(), jr.data(), site);
      }
      std::copy(jp.begin(), jp.end(), j6.begin());
      std::copy(jr.begin(), jr.end(), j6.begin() + 3 * nv_mj);
      const Eigen::MatrixXd ref = mj_.to_mcpc(j6, 6, q);
      kin_.frame_jacobian(f, jac);
      EXPECT_LT((jac - ref).cwiseAbs().maxCoeff(), kTol) << name;
    }
  }
}

TEST_F(KinematicsVsMujoco, ComAndComJacobian) {
  const RobotModel& model = humanoid();
  const int nv_mj = mj_.m()->nv;
  std::vector<mjtNum> jp(static_cast<std::size_t>(3 * nv_mj));
  Matrix3Xd jac(3, model.num_velocities());
  EXPECT_NEAR(model.total_mass(), mj_.m()->body_subtreemass[1], 1e-12);
  for (int s = 0; s < kSamples; ++s) {
    const Configuration q = test::random_configuration(model, rng_);
    kin_.update(q);
    mj_.set(q);
    for (int r = 0; r < 3; ++r)
      EXPECT_NEAR(kin_.com()(r), mj_.d()->subtree_com[3 + r], kTol);
    mj_jacSubtreeCom(mj_.m(), mj_.d(), jp.data(), 1);
    const Eigen::MatrixXd ref = mj_.to_mcpc(jp, 3, q);
    kin_.com_jacobian(jac);
    EXPECT_LT((jac - ref).cwiseAbs().maxCoeff(), kTol);
  }
}

TEST_F(KinematicsVsMujoco, CentroidalMomentum) {
  const RobotModel& model = humanoid();
  Matrix6Xd cmm(6, model.num_velocities());
  std::normal_distribution<double> n(0.0, 1.0);
  for (int s = 0; s < kSamples; ++s) {
    const Configuration q = test::random_configuration(model, rng_);
    Eigen::VectorXd v(model.num_velocities());
    for (Eigen::Index i = 0; i < v.size(); ++i)
      v(i) = n(rng_);
    kin_.update(q);
    mj_.set(q, &v);
    mj_subtreeVel(mj_.m(), mj_.d());
    Vector6d ref;
    for (int r = 0; r < 3; ++r) {
      ref(r) = model.total_mass() * mj_.d()->subtree_linvel[3 + r];
      ref(3 + r) = mj_.d()->subtree_angmom[3 + r];
    }
    kin_.centroidal_momentum_matrix(cmm);
    const Vector6d h = cmm * v;
    const Vector6d h2 = kin_.centroidal_momentum(v);
    // Momenta reach ~100 kg m/s here; compare relative to their size.
    const double scale = std::max(1.0, ref.norm());
    EXPECT_LT((h - ref).cwiseAbs().maxCoeff(), kTol * scale) << (h - ref).transpose();
    EXPECT_LT((h2 - ref).cwiseAbs().maxCoeff(), kTol * scale) << (h2 - ref).transpose();
  }
}

TEST_F(KinematicsVsMujoco, CompositeInertiaIsTheBaseBlockAndMatchesMujocoMomentum) {
  // With only the base rotating (joints locked), L_G = I_base omega: check against MuJoCo.
  const RobotModel& model = humanoid();
  Matrix6Xd cmm(6, model.num_velocities());
  for (int s = 0; s < 10; ++s) {
    const Configuration q = test::random_configuration(model, rng_);
    Eigen::VectorXd v = Eigen::VectorXd::Zero(model.num_velocities());
    v.segment<3>(3) = Vector3d(0.3, -0.7, 1.1);
    kin_.update(q);
    mj_.set(q, &v);
    mj_subtreeVel(mj_.m(), mj_.d());
    const Matrix3d ig = kin_.composite_inertia_com();
    const Vector3d l = ig * v.segment<3>(3);
    for (int r = 0; r < 3; ++r)
      EXPECT_NEAR(l(r), mj_.d()->subtree_angmom[3 + r], kTol);
    kin_.centroidal_momentum_matrix(cmm);
    EXPECT_LT((cmm.block<3, 3>(3, 3) - ig).cwiseAbs().maxCoeff(), kTol);
  }
}

}  // namespace
}  // namespace mcpc::robot
