// Kinematics of the flat floating-base tree: one forward pass (poses, CoMs), one backward pass
// (subtree mass moments, composite inertias), Jacobian columns from world joint axes.
#pragma once
#include "mcpc/robot/kinematics.hpp"

#include <cmath>

#include "mcpc/math/detail/sincos_kernels.hpp"
#include "mcpc/math/so3.hpp"

namespace mcpc::robot {

namespace detail {

/// Rotation by the angle t of sin s and cos c about the unit axis a (Rodrigues), specialised for
/// the coordinate axes.
inline Matrix3d axis_rotation(const Vector3d& a, double s, double c) noexcept {
  if (a.x() == 1.0) {
    Matrix3d r;
    r << 1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c;
    return r;
  }
  if (a.y() == 1.0) {
    Matrix3d r;
    r << c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c;
    return r;
  }
  if (a.z() == 1.0) {
    Matrix3d r;
    r << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
    return r;
  }
  const Matrix3d k = so3::hat(a);
  return Matrix3d::Identity() + s * k + (1.0 - c) * k * k;
}

}  // namespace detail
using namespace detail;

MCPC_INLINE Kinematics::Kinematics(const RobotModel& model, bool simd)
    : model_(&model),
      nb_(model.num_bodies()),
      pose_(static_cast<std::size_t>(nb_)),
      axis_world_(static_cast<std::size_t>(nb_), Vector3d::Zero()),
      com_world_(static_cast<std::size_t>(nb_), Vector3d::Zero()),
      subtree_mass_(static_cast<std::size_t>(nb_), 0.0),
      subtree_mc_(static_cast<std::size_t>(nb_), Vector3d::Zero()),
      subtree_irot_(static_cast<std::size_t>(nb_), Matrix3d::Zero()),
      joint_kind_(static_cast<std::size_t>(nb_), kGeneralJoint),
      sin_(static_cast<std::size_t>(model.num_joints()), 0.0),
      cos_(static_cast<std::size_t>(model.num_joints()), 1.0),
      simd_(simd && mcpc::detail::cpu_has_avx2_fma()) {
  for (int b = 1; b < nb_; ++b) {
    const Body& body = model.body(b);
    if (body.placement.rotation != Matrix3d::Identity()) continue;
    signed char kind = kIdentityPlacement;
    for (int k = 0; k < 3 && body.type == JointType::kRevolute; ++k) {
      if (body.axis == Vector3d::Unit(k)) kind = static_cast<signed char>(k);
    }
    joint_kind_[static_cast<std::size_t>(b)] = kind;
  }
  for (int b = nb_ - 1; b >= 0; --b) {
    const auto i = static_cast<std::size_t>(b);
    subtree_mass_[i] += model.body(b).mass;
    const int p = model.body(b).parent;
    if (p >= 0) subtree_mass_[static_cast<std::size_t>(p)] += subtree_mass_[i];
  }
  update(model.neutral_configuration());
}

MCPC_ALWAYS_INLINE void Kinematics::forward_pass(const Configuration& q) noexcept {
  base_position_ = q.base_position;
  pose_[0].rotation = q.base_rotation;
  pose_[0].position = q.base_position;
  const Body& base = model_->body(0);
  com_world_[0] = pose_[0].act(base.com);
  subtree_mc_[0] = base.mass * com_world_[0];
  // All joints' sin and cos first, in one pass (four at a time with AVX2).
  math::detail::sincos_many(q.joints.data(), nb_ - 1, sin_.data(), cos_.data(), simd_);
  for (int b = 1; b < nb_; ++b) {
    const auto i = static_cast<std::size_t>(b);
    const Body& body = model_->body(b);
    const Pose& parent = pose_[static_cast<std::size_t>(body.parent)];
    Pose& x = pose_[i];
    x.position.noalias() = parent.rotation * body.placement.position;
    x.position += parent.position;
    const double qj = q.joints(b - 1);
    const signed char kind = joint_kind_[i];
    if (kind >= 0) {
      // Joint frame = parent frame at q = 0, revolute about its coordinate axis `kind`: the axis
      // is a column of the parent's rotation and the rotation changes only the other two columns
      // (12 products instead of two 3 x 3 matrix products).
      const Matrix3d& r = parent.rotation;
      const double s = sin_[i - 1], c = cos_[i - 1];
      const int k1 = (kind + 1) % 3, k2 = (kind + 2) % 3;  // R_k(t) e_k1 = c e_k1 + s e_k2
      axis_world_[i] = r.col(kind);
      x.rotation.col(kind) = r.col(kind);
      x.rotation.col(k1) = c * r.col(k1) + s * r.col(k2);
      x.rotation.col(k2) = c * r.col(k2) - s * r.col(k1);
      com_world_[i] = x.act(body.com);
      subtree_mc_[i] = body.mass * com_world_[i];
      continue;
    }
    Matrix3d r_joint;  // joint frame at q = 0
    if (kind == kIdentityPlacement) {
      r_joint = parent.rotation;
    } else {
      r_joint.noalias() = parent.rotation * body.placement.rotation;
    }
    axis_world_[i].noalias() = r_joint * body.axis;
    if (body.type == JointType::kRevolute) {
      x.rotation.noalias() = r_joint * axis_rotation(body.axis, sin_[i - 1], cos_[i - 1]);
    } else {
      x.rotation = r_joint;
      x.position += qj * axis_world_[i];
    }
    com_world_[i] = x.act(body.com);
    subtree_mc_[i] = body.mass * com_world_[i];
  }
  for (int b = nb_ - 1; b > 0; --b) {
    subtree_mc_[static_cast<std::size_t>(model_->body(b).parent)] +=
        subtree_mc_[static_cast<std::size_t>(b)];
  }
  com_ = subtree_mc_[0] / subtree_mass_[0];
}

// MCPC_TARGET_AVX2 is empty without the dispatch (simd_ is then false and this is not called).
MCPC_TARGET_AVX2 MCPC_INLINE void Kinematics::update_avx2(const Configuration& q) noexcept {
  forward_pass(q);
}

MCPC_INLINE void Kinematics::update(const Configuration& q) noexcept {
  if (simd_) {
    update_avx2(q);
  } else {
    forward_pass(q);
  }
}

MCPC_INLINE Pose Kinematics::frame_pose(int f) const noexcept {
  const Frame& fr = model_->frame(f);
  return pose_[static_cast<std::size_t>(fr.body)] * fr.placement;
}

MCPC_INLINE void Kinematics::point_jacobian(int b, const Vector3d& x,
                                            Eigen::Ref<Matrix6Xd> jac) const noexcept {
  jac.setZero();
  jac.block<3, 3>(0, 0).setIdentity();
  jac.block<3, 3>(0, 3) = -so3::hat(x - base_position_);
  jac.block<3, 3>(3, 3).setIdentity();
  for (int k = b; k > 0; k = model_->body(k).parent) {
    const auto i = static_cast<std::size_t>(k);
    const Vector3d& a = axis_world_[i];
    const int col = kBaseDof + k - 1;
    if (model_->body(k).type == JointType::kRevolute) {
      jac.block<3, 1>(0, col) = a.cross(x - pose_[i].position);
      jac.block<3, 1>(3, col) = a;
    } else {
      jac.block<3, 1>(0, col) = a;
    }
  }
}

MCPC_INLINE void Kinematics::frame_jacobian(int f, Eigen::Ref<Matrix6Xd> jac) const noexcept {
  const Frame& fr = model_->frame(f);
  const Pose& x = pose_[static_cast<std::size_t>(fr.body)];
  Vector3d p = x.rotation * fr.placement.position;
  p += x.position;
  point_jacobian(fr.body, p, jac);
}

MCPC_INLINE void Kinematics::com_jacobian(Eigen::Ref<Matrix3Xd> jac) const noexcept {
  const double inv_m = 1.0 / subtree_mass_[0];
  jac.block<3, 3>(0, 0).setIdentity();
  jac.block<3, 3>(0, 3) = -so3::hat(com_ - base_position_);
  for (int k = 1; k < nb_; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const Vector3d& a = axis_world_[i];
    const int col = kBaseDof + k - 1;
    if (model_->body(k).type == JointType::kRevolute) {
      // The subtree rotates about a through the joint origin: its CoM moves with
      // a x (c_sub - o) and carries the fraction m_sub / m of the mass.
      jac.col(col) = inv_m * a.cross(subtree_mc_[i] - subtree_mass_[i] * pose_[i].position);
    } else {
      jac.col(col) = (subtree_mass_[i] * inv_m) * a;
    }
  }
}

MCPC_INLINE void Kinematics::subtree_composites() noexcept {
  // Rotational part of each body's spatial inertia about the world origin, in world
  // coordinates: I^w + m (|c|^2 1 - c c^T), accumulated over subtrees.
  for (int b = 0; b < nb_; ++b) {
    const auto i = static_cast<std::size_t>(b);
    const Body& body = model_->body(b);
    const Matrix3d& r = pose_[i].rotation;
    const Vector3d& c = com_world_[i];
    Matrix3d iw;
    iw.noalias() = r * body.inertia * r.transpose();
    iw += body.mass * (c.squaredNorm() * Matrix3d::Identity() - c * c.transpose());
    subtree_irot_[i] = iw;
  }
  for (int b = nb_ - 1; b > 0; --b) {
    subtree_irot_[static_cast<std::size_t>(model_->body(b).parent)] +=
        subtree_irot_[static_cast<std::size_t>(b)];
  }
}

MCPC_INLINE void Kinematics::centroidal_momentum_matrix(Eigen::Ref<Matrix6Xd> cmm) noexcept {
  subtree_composites();
  const Vector3d& g = com_;
  // Momentum of a subtree (mass m, first moment h, rotational inertia about the origin I_O)
  // moving with the twist (v_O, omega) about the world origin:
  //   p = m v_O + omega x h,   L_O = h x v_O + I_O omega,   L_G = L_O - g x p.
  auto column = [&](std::size_t s, const Vector3d& v_o, const Vector3d& omega, int col) {
    const Vector3d p = subtree_mass_[s] * v_o + omega.cross(subtree_mc_[s]);
    const Vector3d l_o = subtree_mc_[s].cross(v_o) + subtree_irot_[s] * omega;
    cmm.block<3, 1>(0, col) = p;
    cmm.block<3, 1>(3, col) = l_o - g.cross(p);
  };
  for (int k = 0; k < 3; ++k) {
    const Vector3d e = Vector3d::Unit(k);
    column(0, e, Vector3d::Zero(), k);
    column(0, base_position_.cross(e), e, 3 + k);  // rotation about the base origin
  }
  for (int b = 1; b < nb_; ++b) {
    const auto i = static_cast<std::size_t>(b);
    const Vector3d& a = axis_world_[i];
    if (model_->body(b).type == JointType::kRevolute) {
      column(i, pose_[i].position.cross(a), a, kBaseDof + b - 1);
    } else {
      column(i, a, Vector3d::Zero(), kBaseDof + b - 1);
    }
  }
}

MCPC_INLINE Vector6d
Kinematics::centroidal_momentum(const Eigen::Ref<const Eigen::VectorXd>& v) noexcept {
  // Sum over bodies of [m v_c; m (c - g) x v_c + I^w omega], with each body's angular velocity
  // and CoM velocity accumulated along its chain to the base: O(n depth), no matrix, and
  // independent of the composite-inertia computation of centroidal_momentum_matrix().
  Vector6d h = Vector6d::Zero();
  for (int b = 0; b < nb_; ++b) {
    const auto i = static_cast<std::size_t>(b);
    Vector3d omega = v.segment<3>(3);
    const Vector3d& c = com_world_[i];
    Vector3d vc = v.head<3>() + omega.cross(c - base_position_);
    for (int k = b; k > 0; k = model_->body(k).parent) {
      const auto j = static_cast<std::size_t>(k);
      const double qd = v(kBaseDof + k - 1);
      const Vector3d& a = axis_world_[j];
      if (model_->body(k).type == JointType::kRevolute) {
        omega += qd * a;
        vc += qd * a.cross(c - pose_[j].position);
      } else {
        vc += qd * a;
      }
    }
    const Body& body = model_->body(b);
    const Matrix3d& r = pose_[i].rotation;
    h.head<3>() += body.mass * vc;
    h.tail<3>() += body.mass * (c - com_).cross(vc) + r * (body.inertia * (r.transpose() * omega));
  }
  return h;
}

MCPC_INLINE Matrix3d Kinematics::composite_inertia_com() const noexcept {
  Matrix3d out = Matrix3d::Zero();
  for (int b = 0; b < nb_; ++b) {
    const auto i = static_cast<std::size_t>(b);
    const Body& body = model_->body(b);
    const Matrix3d& r = pose_[i].rotation;
    const Vector3d d = com_world_[i] - com_;
    out.noalias() += r * body.inertia * r.transpose();
    out += body.mass * (d.squaredNorm() * Matrix3d::Identity() - d * d.transpose());
  }
  return out;
}

}  // namespace mcpc::robot
