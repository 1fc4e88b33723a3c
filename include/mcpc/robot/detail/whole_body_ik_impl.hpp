// Whole-body IK: bounded, Levenberg-Marquardt-damped weighted least squares (see the header).
#pragma once
#include "mcpc/robot/whole_body_ik.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "mcpc/config/params.hpp"
#include "mcpc/config/simd.hpp"
#include "mcpc/math/so3.hpp"

namespace mcpc::robot {

MCPC_COLD MCPC_INLINE void WholeBodyIkParams::validate() const {
  constexpr const char* kOwner = "WholeBodyIkParams";
  param::int_at_least(kOwner, "max_iterations", max_iterations, 1);
  // An infinite tolerance would make every solve converged without moving.
  param::positive(kOwner, "position_tolerance", position_tolerance, "m");
  param::positive(kOwner, "orientation_tolerance", orientation_tolerance, "rad");
  param::positive(kOwner, "damping", damping);
  param::in_closed(kOwner, "posture_gain", posture_gain, 0.0, 1.0);
  param::non_negative(kOwner, "dt", dt, "s");
  param::int_at_least(kOwner, "max_limit_passes", max_limit_passes, 1);
  param::int_at_least(kOwner, "max_solves", max_solves, 0);
  param::in_closed_open(kOwner, "stall_ratio", stall_ratio, 0.0, 1.0);
  // Bounded before the task list is reserved from it (INT_MAX reserved ~100 GB).
  param::int_in(kOwner, "max_tasks", max_tasks, 1, kMaxIkTasks);
}

namespace detail {

MCPC_INLINE void check_weight(const Vector6d& w, int n) {
  for (int i = 0; i < n; ++i) {
    if (!(w(i) >= 0.0) || !std::isfinite(w(i))) {
      std::ostringstream s;
      s << "WholeBodyIk: task weight " << w.head(n).transpose() << " must be finite and >= 0";
      throw std::invalid_argument(s.str());
    }
  }
}

}  // namespace detail
using namespace detail;

MCPC_INLINE std::vector<int> velocity_parents(const RobotModel& m) {
  std::vector<int> parent(static_cast<std::size_t>(m.num_velocities()));
  for (int i = 0; i < kBaseDof; ++i)
    parent[static_cast<std::size_t>(i)] = i - 1;
  for (int b = 1; b < m.num_bodies(); ++b) {
    const int p = m.body(b).parent;
    parent[static_cast<std::size_t>(kBaseDof + b - 1)] = p == 0 ? kBaseDof - 1 : kBaseDof + p - 1;
  }
  return parent;
}

MCPC_INLINE WholeBodyIk::WholeBodyIk(const RobotModel& model, const WholeBodyIkParams& params)
    : model_(&model),
      params_((params.validate(), params)),
      kin_(model, params.simd),
      nv_(model.num_velocities()),
      jr_(6, model.num_velocities()),
      j3_(3, model.num_velocities()),
      cmm_(6, model.num_velocities()),
      dv_(Eigen::VectorXd::Zero(model.num_velocities())),
      q_start_(model.num_joints()),
      tree_(velocity_parents(model), 0, params.simd),
      h_(tree_.nonzeros()),
      u_(nv_, 0),
      rhs_(nv_),
      dq_(nv_),
      x_(nv_),
      g_(nv_),
      gabs_(nv_),
      z_(nv_),
      lo_(nv_),
      hi_(nv_),
      q_nominal_(model.neutral_joints()),
      q_lo_(model.num_joints()),
      q_hi_(model.num_joints()),
      fixed_(static_cast<std::size_t>(nv_), 0),
      side_(static_cast<std::size_t>(nv_), 0),
      simd_(params.simd && mcpc::detail::cpu_has_avx2_fma()) {
  tasks_.reserve(static_cast<std::size_t>(params_.max_tasks));
  reach_.setConstant(params_.max_tasks, params_.max_tasks, std::numeric_limits<double>::infinity());
}

MCPC_INLINE double WholeBodyIk::point_bound(int bp, const Vector3d& p, int bq,
                                            const Vector3d& q) const {
  // Each point as a ball (centre, radius) in the frame of the body it is carried to: through
  // the joint of body b a point x of b moves on a circle about the axis a (revolute: the ball
  // about (a.x) a of radius |x - (a.x) a| holds it) or along a over the joint's range
  // (prismatic), then b's placement maps it into the parent's frame. Up to the two points'
  // common ancestor body, where both balls are fixed: the distance of the centres plus the radii.
  Vector3d cp = p, cq = q;
  double rp = 0.0, rq = 0.0;
  auto up = [this](int& b, Vector3d& c, double& r) {
    const Body& body = model_->body(b);
    if (body.type == JointType::kRevolute) {
      const Vector3d on_axis = body.axis.dot(c) * body.axis;
      r += (c - on_axis).norm();
      c = on_axis;
    } else {
      const Joint& j = model_->joint(b - 1);
      r += 0.5 * (j.upper - j.lower);  // +inf without limits: no bound
      c += 0.5 * (j.upper + j.lower) * body.axis;
    }
    c = body.placement.act(c);
    b = body.parent;
  };
  while (bp != bq) {  // parents have lower indices than their children
    if (bp > bq) {
      up(bp, cp, rp);
    } else {
      up(bq, cq, rq);
    }
  }
  const double d = (cp - cq).norm() + rp + rq;
  return std::isnan(d) ? std::numeric_limits<double>::infinity() : d;
}

MCPC_INLINE double WholeBodyIk::task_bound(const Task& a, const Task& b) const {
  const bool a_com = a.type == IkTaskType::kCom, b_com = b.type == IkTaskType::kCom;
  if ((!a_com && a.type != IkTaskType::kFrame) || (!b_com && b.type != IkTaskType::kFrame)) {
    return std::numeric_limits<double>::infinity();
  }
  if (a_com && b_com) return 0.0;  // the same point
  if (a_com || b_com) {
    // |c - p| <= sum_i (m_i / M) |c_i - p| for the CoM c = sum_i m_i c_i / M.
    const Frame& f = model_->frame(a_com ? b.frame : a.frame);
    double sum = 0.0;
    for (int i = 0; i < model_->num_bodies(); ++i) {
      const Body& body = model_->body(i);
      sum += body.mass * point_bound(i, body.com, f.body, f.placement.position);
    }
    return sum / model_->total_mass();
  }
  const Frame& fa = model_->frame(a.frame);
  const Frame& fb = model_->frame(b.frame);
  return point_bound(fa.body, fa.placement.position, fb.body, fb.placement.position);
}

MCPC_INLINE double WholeBodyIk::reach_bound(int task_a, int task_b) const noexcept {
  if (!valid(task_a) || !valid(task_b)) return std::numeric_limits<double>::infinity();
  return reach_(task_a, task_b);
}

MCPC_INLINE bool WholeBodyIk::pins_point(const Task& t) const noexcept {
  if (!t.enabled || (t.type != IkTaskType::kCom && t.type != IkTaskType::kFrame)) return false;
  return t.weight(0) > 0.0 && t.weight(1) > 0.0 && t.weight(2) > 0.0;
}

MCPC_INLINE int WholeBodyIk::add_task(Task t) {
  if (num_tasks() >= params_.max_tasks) {
    std::ostringstream s;
    s << "WholeBodyIk: more than max_tasks = " << params_.max_tasks << " tasks";
    throw std::invalid_argument(s.str());
  }
  if (t.type == IkTaskType::kCom || t.type == IkTaskType::kAngularMomentum) {
    for (int i = 0; i < nv_; ++i)
      t.support.push_back(i);
  } else if (t.type == IkTaskType::kBaseOrientation) {
    t.support = {3, 4, 5};
  } else {
    // Base, then the joints of the frame's body and its ancestors in increasing index order.
    for (int i = 0; i < kBaseDof; ++i)
      t.support.push_back(i);
    std::vector<int> chain;
    for (int b = model_->frame(t.frame).body; b > 0; b = model_->body(b).parent) {
      chain.push_back(kBaseDof + b - 1);
    }
    t.support.insert(t.support.end(), chain.rbegin(), chain.rend());
  }
  const bool dense = t.type == IkTaskType::kCom || t.type == IkTaskType::kAngularMomentum;
  for (std::size_t a = 1; a < t.support.size() && !dense; ++a) {  // assemble() relies on it
    if (tree_.depth(t.support[a]) != tree_.depth(t.support[a - 1]) + 1 ||
        !tree_.in_pattern(t.support[a], t.support[a - 1])) {
      throw std::logic_error("WholeBodyIk: a task support is not a chain of the velocity tree");
    }
  }
  if (dense) {
    // Three more columns of u_ (and of the solver's workspaces).
    const Eigen::Index rank = u_.cols() + 3;
    tree_ = TreeLowRankSolver(velocity_parents(*model_), static_cast<int>(rank), params_.simd);
    u_.resize(nv_, rank);
  }
  tasks_.push_back(std::move(t));
  const int id = num_tasks() - 1;
  for (int k = 0; k <= id; ++k) {
    reach_(id, k) = reach_(k, id) =
        task_bound(tasks_[static_cast<std::size_t>(id)], tasks_[static_cast<std::size_t>(k)]);
  }
  return id;
}

MCPC_INLINE int WholeBodyIk::add_com_task(const Vector3d& weight) {
  Task t;
  t.type = IkTaskType::kCom;
  t.rows = 3;
  t.weight.head<3>() = weight;
  check_weight(t.weight, 3);
  t.target.position = kin_.com();
  return add_task(t);
}

MCPC_INLINE int WholeBodyIk::add_base_orientation_task(const Vector3d& weight) {
  Task t;
  t.type = IkTaskType::kBaseOrientation;
  t.rows = 3;
  t.weight.head<3>() = weight;
  check_weight(t.weight, 3);
  return add_task(t);
}

MCPC_INLINE int WholeBodyIk::add_frame_task(int frame, const Vector6d& weight) {
  if (frame < 0 || frame >= model_->num_frames()) {
    throw std::invalid_argument("WholeBodyIk: frame index " + std::to_string(frame) +
                                " out of range");
  }
  Task t;
  t.type = IkTaskType::kFrame;
  t.frame = frame;
  t.rows = 6;
  t.weight = weight;
  check_weight(t.weight, 6);
  t.target = kin_.frame_pose(frame);
  return add_task(t);
}

MCPC_INLINE int WholeBodyIk::add_angular_momentum_task(const Vector3d& weight,
                                                       const Vector3d& base_inertia) {
  if (!(params_.dt > 0.0)) {
    throw std::invalid_argument(
        "WholeBodyIk: an angular momentum task needs WholeBodyIkParams::dt > 0 (the control "
        "period over which a solve's step is the robot's motion)");
  }
  if (!base_inertia.allFinite() || (base_inertia.array() < 0.0).any()) {
    std::ostringstream s;
    s << "WholeBodyIk: angular momentum task base_inertia " << base_inertia.transpose()
      << " must be finite and >= 0";
    throw std::invalid_argument(s.str());
  }
  Task t;
  t.type = IkTaskType::kAngularMomentum;
  t.rows = 3;
  t.weight.head<3>() = weight;
  check_weight(t.weight, 3);
  t.target.position.setZero();
  t.inertia = base_inertia;
  const int id = add_task(t);
  has_momentum_task_ = true;
  return id;
}

MCPC_INLINE bool WholeBodyIk::set_angular_momentum_target(int task, const Vector3d& l) noexcept {
  if (!valid(task)) return false;
  tasks_[static_cast<std::size_t>(task)].target.position = l;
  return true;
}

MCPC_INLINE bool WholeBodyIk::set_target(int task, const Pose& target) noexcept {
  if (!valid(task)) return false;
  tasks_[static_cast<std::size_t>(task)].target = target;
  return true;
}
MCPC_INLINE bool WholeBodyIk::set_target_position(int task, const Vector3d& p) noexcept {
  if (!valid(task)) return false;
  tasks_[static_cast<std::size_t>(task)].target.position = p;
  return true;
}
MCPC_INLINE bool WholeBodyIk::set_target_rotation(int task, const Matrix3d& r) noexcept {
  if (!valid(task)) return false;
  tasks_[static_cast<std::size_t>(task)].target.rotation = r;
  return true;
}
MCPC_INLINE bool WholeBodyIk::set_weight(int task, const Vector6d& weight) noexcept {
  if (!valid(task)) return false;
  Task& t = tasks_[static_cast<std::size_t>(task)];
  bool ok = true;
  for (int i = 0; i < t.rows; ++i) {
    const bool good = weight(i) >= 0.0 && std::isfinite(weight(i));
    t.weight(i) = good ? weight(i) : std::numeric_limits<double>::quiet_NaN();
    ok = ok && good;
  }
  return ok;
}
MCPC_INLINE bool WholeBodyIk::set_enabled(int task, bool enabled) noexcept {
  if (!valid(task)) return false;
  tasks_[static_cast<std::size_t>(task)].enabled = enabled;
  return true;
}
MCPC_INLINE void WholeBodyIk::set_posture(
    const Eigen::Ref<const Eigen::VectorXd>& q_nominal) noexcept {
  if (q_nominal.size() != q_nominal_.size() || !q_nominal.allFinite()) return;
  q_nominal_ = q_nominal;
}
MCPC_INLINE void WholeBodyIk::set_posture_gain(double gain) noexcept {
  params_.posture_gain = std::min(1.0, std::max(0.0, gain));
}

MCPC_INLINE double WholeBodyIk::errors(IkResult& res) noexcept {
  res.max_position_error = 0.0;
  res.max_orientation_error = 0.0;
  res.worst_task = -1;
  double worst = 0.0;
  double e_sq = 0.0;
  const double ptol = params_.position_tolerance, rtol = params_.orientation_tolerance;
  for (std::size_t k = 0; k < tasks_.size(); ++k) {
    Task& t = tasks_[k];
    Vector6d e = Vector6d::Zero();
    if (t.type == IkTaskType::kAngularMomentum) {
      // Soft task: error and weighted right-hand side only (not in E, the tolerances or the
      // worst task). (I_all dv - I_model omega) / dt at the current linearization point.
      if (!t.enabled) {
        t.rhs.setZero();
        t.error.setZero();
        continue;
      }
      if (!t.weight.head<3>().allFinite()) {  // a weight set_weight() refused: kInvalidInput
        e_sq = std::numeric_limits<double>::quiet_NaN();
      }
      const Vector3d l =
          kin_.centroidal_momentum(dv_).tail<3>() - t.inertia.cwiseProduct(dv_.segment<3>(3));
      e.head<3>() = t.target.position - l / params_.dt;
      for (int i = 0; i < 3; ++i)
        t.rhs(i) = std::sqrt(t.weight(i)) * e(i);
      t.error = e;
      continue;
    }
    if (t.type == IkTaskType::kCom) {
      e.head<3>() = t.target.position - kin_.com();
    } else if (t.type == IkTaskType::kBaseOrientation) {
      e.head<3>() = so3::log(t.target.rotation * kin_.body_pose(0).rotation.transpose());
    } else {
      const Pose x = kin_.frame_pose(t.frame);
      const Matrix3d rt = t.target.rotation.transpose();
      e.head<3>() = rt * (t.target.position - x.position);
      e.tail<3>() = rt * so3::log(t.target.rotation * x.rotation.transpose());
    }
    for (int i = 0; i < t.rows; ++i) {
      const double w = t.enabled ? t.weight(i) : 0.0;
      if (w == 0.0) e(i) = 0.0;
      t.rhs(i) = std::sqrt(w) * e(i);
      e_sq += w * e(i) * e(i);
      // CoM rows are positions; base-orientation rows and rows 3..5 of frames are rotations.
      const bool rotational = t.type == IkTaskType::kBaseOrientation || i >= 3;
      const double err = std::abs(e(i));
      if (rotational) {
        res.max_orientation_error = std::max(res.max_orientation_error, err);
      } else {
        res.max_position_error = std::max(res.max_position_error, err);
      }
      const double rel = err / (rotational ? rtol : ptol);
      if (rel > worst) {
        worst = rel;
        res.worst_task = static_cast<int>(k);
      }
    }
    t.error = e;
  }
  return 0.5 * e_sq;
}

MCPC_ALWAYS_INLINE void WholeBodyIk::assemble_body(double lambda, bool soft) noexcept {
  // h = sum_k J_k^T W_k J_k + lambda 1 (lower triangle), rhs = sum_k J_k^T W_k e_k + lambda z,
  // each sparse task contributing only on its support (limb chains touch 12-16 of the 35
  // columns), the dense tasks as columns of u_.
  h_.setZero();
  for (int i = 0; i < nv_; ++i)
    h_(tree_.diagonal(i)) = lambda;
  nu_ = 0;
  rhs_ = lambda * z_;
  for (Task& t : tasks_) {
    if (!t.enabled) continue;
    const auto ns = static_cast<Eigen::Index>(t.support.size());
    if (t.type == IkTaskType::kAngularMomentum) {
      if (!soft) continue;  // soft tasks act in the first step only, like the posture
      // Dense task: (I_all - [0 I_model 0]) / dt, three columns of u_.
      kin_.centroidal_momentum_matrix(cmm_);
      j3_ = cmm_.bottomRows<3>();
      for (int r = 0; r < 3; ++r)
        j3_(r, 3 + r) -= t.inertia(r);
      for (int r = 0; r < 3; ++r)
        j3_.row(r) *= std::sqrt(t.weight(r)) / params_.dt;
      u_.middleCols<3>(nu_) = j3_.transpose();
      nu_ += 3;
      rhs_.noalias() += j3_.transpose() * t.rhs.head<3>();
      continue;
    }
    if (t.type == IkTaskType::kCom) {
      // Dense task: three columns of u_ (sqrt(W) J)^T, and its part of the right side, in one
      // pass over J's columns.
      kin_.com_jacobian(j3_);
      const double s0 = std::sqrt(t.weight(0)), s1 = std::sqrt(t.weight(1)),
                   s2 = std::sqrt(t.weight(2));
      double* const u0 = u_.col(nu_).data();
      double* const u1 = u_.col(nu_ + 1).data();
      double* const u2 = u_.col(nu_ + 2).data();
      for (int c = 0; c < nv_; ++c) {
        const double v0 = s0 * j3_(0, c), v1 = s1 * j3_(1, c), v2 = s2 * j3_(2, c);
        u0[c] = v0;
        u1[c] = v1;
        u2[c] = v2;
        rhs_(c) += v0 * t.rhs(0) + v1 * t.rhs(1) + v2 * t.rhs(2);
      }
      nu_ += 3;
      continue;
    }
    if (t.type == IkTaskType::kBaseOrientation) {
      // J = [0 sqrt(W) 0] on the base rotation: diagonal entries only.
      for (int r = 0; r < 3; ++r) {
        const double sw = std::sqrt(t.weight(r));
        h_(tree_.diagonal(3 + r)) += sw * sw;
        rhs_(3 + r) += sw * t.rhs(r);
      }
      continue;
    }
    // Frame task: the weighted Jacobian in the target frame, sqrt(W) R_t^T J (J as in
    // Kinematics::frame_jacobian), built on the support only and straight into the row-major
    // 6 x ns buffer jr_ (row stride ld = ns): columns [A e_k; 0] for the base translation,
    // [A (e_k x d); B e_k] for the base rotation (d = frame origin p - base origin) and
    // [A (u x (p - o)); B u] (revolute) or [A u; 0] (prismatic) for a joint with world axis u
    // and origin o, where A = wl and B = wa are sqrt(W) R_t^T of the linear and angular rows.
    const Frame& fr = model_->frame(t.frame);
    const Pose& xb = kin_.body_pose(fr.body);
    Vector3d p = xb.rotation * fr.placement.position;
    p += xb.position;
    Matrix3d wl, wa;
    for (int r = 0; r < 3; ++r) {
      wl.row(r) = std::sqrt(t.weight(r)) * t.target.rotation.col(r).transpose();
      wa.row(r) = std::sqrt(t.weight(3 + r)) * t.target.rotation.col(r).transpose();
    }
    double* const j0 = jr_.data();
    const Eigen::Index ld = ns;
    const auto put = [j0, ld](Eigen::Index c, const Vector3d& lin, const Vector3d& ang) {
      for (int r = 0; r < 3; ++r) {
        j0[r * ld + c] = lin(r);
        j0[(3 + r) * ld + c] = ang(r);
      }
    };
    const Vector3d d = p - kin_.body_pose(0).position;
    for (int k = 0; k < 3; ++k) {
      put(k, wl.col(k), Vector3d::Zero());
      put(3 + k, wl * Vector3d::Unit(k).cross(d), wa.col(k));
    }
    for (Eigen::Index c = kBaseDof; c < ns; ++c) {
      const int body = t.support[static_cast<std::size_t>(c)] - kBaseDof + 1;
      const Vector3d& axis = kin_.joint_axis(body);
      if (model_->body(body).type == JointType::kRevolute) {
        put(c, wl * axis.cross(p - kin_.body_pose(body).position), wa * axis);
      } else {
        put(c, wl * axis, Vector3d::Zero());
      }
    }
    // The support is a chain (the base, then the frame's ancestors in order): in row support[a]
    // of the tree storage, support[0..a] are consecutive entries. Each row segment gets
    // sum_r J(r, a) J(r, 0..a): six axpys over contiguous rows of J (no horizontal sums, unlike
    // one 6-dot per entry).
    const int first = t.support[0];
    for (Eigen::Index a = 0; a < ns; ++a) {
      const int ia = t.support[static_cast<std::size_t>(a)];
      const double c0 = j0[a], c1 = j0[ld + a], c2 = j0[2 * ld + a], c3 = j0[3 * ld + a],
                   c4 = j0[4 * ld + a], c5 = j0[5 * ld + a];
      rhs_(ia) += c0 * t.rhs(0) + c1 * t.rhs(1) + c2 * t.rhs(2) + c3 * t.rhs(3) + c4 * t.rhs(4) +
                  c5 * t.rhs(5);
      double* __restrict const row = h_.data() + tree_.index(ia, first);
      for (Eigen::Index b = 0; b <= a; ++b) {
        row[b] += c0 * j0[b] + c1 * j0[ld + b] + c2 * j0[2 * ld + b] + c3 * j0[3 * ld + b] +
                  c4 * j0[4 * ld + b] + c5 * j0[5 * ld + b];
      }
    }
  }
}

MCPC_TARGET_AVX2 MCPC_INLINE void WholeBodyIk::assemble_avx2(double lambda, bool soft) noexcept {
  assemble_body(lambda, soft);
}

MCPC_INLINE void WholeBodyIk::assemble(double lambda, bool soft) noexcept {
  if (simd_) {
    assemble_avx2(lambda, soft);
  } else {
    assemble_body(lambda, soft);
  }
}

MCPC_INLINE void WholeBodyIk::model_gradient() noexcept {
  // g = (h + u u^T) x - rhs, h symmetric in the tree storage (row i: i's ancestors, then i);
  // gabs_ sums the magnitudes of g's terms (the scale of its rounding).
  g_ = -rhs_;
  gabs_ = rhs_.cwiseAbs();
  for (int c = 0; c < nu_; ++c) {  // column by column: no temporary (allocation-free)
    g_ += u_.col(c).dot(x_) * u_.col(c);
    gabs_ += u_.col(c).cwiseAbs().dot(x_.cwiseAbs()) * u_.col(c).cwiseAbs();
  }
  for (int i = 0; i < nv_; ++i) {
    const int diag = tree_.diagonal(i);
    for (int k = i == 0 ? 0 : tree_.diagonal(i - 1) + 1; k < diag; ++k) {
      const int j = tree_.column(k);
      g_(i) += h_(k) * x_(j);
      g_(j) += h_(k) * x_(i);
      gabs_(i) += std::abs(h_(k) * x_(j));
      gabs_(j) += std::abs(h_(k) * x_(i));
    }
    g_(i) += h_(diag) * x_(i);
    gabs_(i) += std::abs(h_(diag) * x_(i));
  }
}

MCPC_INLINE bool WholeBodyIk::bounded_step(int passes, bool first, int& solves) noexcept {
  // Primal active set on the convex model f(x) = 1/2 x^T H x - rhs^T x over the box [lo, hi]:
  // x (in x_) starts feasible and moves toward the minimizer x* of f with the fixed joints held
  // (one tree solve per pass, into dq_) as far as the bounds allow; the joint that blocks is
  // fixed at its bound. At a feasible x* the fixed joints whose multipliers have the wrong sign
  // (f decreases into the box) are released. Every x is feasible and f decreases along each
  // move, so a pass cap leaves a feasible step no worse than its start. (The earlier "fix every
  // violator at x*, re-solve, clip" was neither: with many joints at their velocity limits its
  // reduced problem was near singular and E rose 10^4-fold in one step, ladder at 4.99 s.)
  // Start: x = 0, except a joint outside its limits (lo > 0 or hi < 0), fixed at its bound.
  // After the first step of a solve, a joint the last step left at a bound it now sits on
  // (no room on that side: x = 0 is that bound) starts fixed there: it was pushed onto it and
  // mostly still is (a joint at its velocity limit), one block and one solve fewer. Only such
  // joints: fixing one at a bound away from 0 would make the guess move it (a joint f is
  // indifferent to, in the tasks' null space, driven at its velocity limit: Atlas fell).
  std::fill(fixed_.begin(), fixed_.end(), 0);
  x_.setZero();
  for (int i = kBaseDof; i < nv_; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const signed char last = first ? 0 : side_[k];
    side_[k] = 0;
    x_(i) = std::min(hi_(i), std::max(lo_(i), 0.0));
    if (x_(i) != 0.0 || (last > 0 && hi_(i) <= 0.0) || (last < 0 && lo_(i) >= 0.0)) {
      fixed_[k] = 1;
      side_[k] = x_(i) >= hi_(i) ? 1 : -1;
    }
  }
  for (int pass = 0; pass < passes; ++pass) {
    ++solves;
    dq_ = x_;  // the fixed variables keep their value (rows and columns dropped by the solver)
    if (!tree_.solve(h_, u_.leftCols(nu_), fixed_, rhs_, dq_)) {
      // Cannot happen with lambda > 0 unless values are NaN.
      dq_.setZero();
      std::fill(side_.begin(), side_.end(), 0);
      return false;
    }
    double t = 1.0;
    int block = -1;
    for (int i = kBaseDof; i < nv_; ++i) {
      if (fixed_[static_cast<std::size_t>(i)]) continue;
      const double d = dq_(i) - x_(i);
      const double room = d > 0.0 ? hi_(i) - x_(i) : d < 0.0 ? lo_(i) - x_(i) : 0.0;
      if (d != 0.0 && room / d < t) {
        t = std::max(0.0, room / d);
        block = i;
      }
    }
    if (block >= 0) {
      x_ += t * (dq_ - x_);
      const auto k = static_cast<std::size_t>(block);
      fixed_[k] = 1;
      side_[k] = dq_(block) > x_(block) ? 1 : -1;
      x_(block) = side_[k] > 0 ? hi_(block) : lo_(block);
      continue;
    }
    x_ = dq_;  // x* is feasible: optimal unless a fixed joint's multiplier says release it
    if (std::find(fixed_.begin() + kBaseDof, fixed_.end(), 1) == fixed_.end()) break;
    model_gradient();
    bool released = false;
    for (int i = kBaseDof; i < nv_; ++i) {
      const auto k = static_cast<std::size_t>(i);
      if (!fixed_[k] || lo_(i) == hi_(i)) continue;
      // Upper bound: g_i > 0 means f falls as x_i decreases (into the box); lower: g_i < 0.
      // Above the rounding of g_i, whose terms sum to gabs_(i) in magnitude.
      const double into = side_[k] > 0 ? g_(i) : -g_(i);
      if (into > 1e-10 * gabs_(i)) {
        fixed_[k] = 0;
        side_[k] = 0;
        released = true;
      }
    }
    if (!released) break;
  }
  // Exactly within the bounds (x is, up to the rounding of the moves).
  bool any_fixed = false;
  for (int i = kBaseDof; i < nv_; ++i) {
    x_(i) = std::min(hi_(i), std::max(lo_(i), x_(i)));
    any_fixed = any_fixed || fixed_[static_cast<std::size_t>(i)] != 0;
  }
  dq_ = x_;
  return any_fixed;
}

MCPC_INLINE bool WholeBodyIk::out_of_reach() const noexcept {
  // Two points the tree holds at most reach_(a, b) apart cannot both be within the tolerance of
  // targets farther apart than that (per axis: sqrt(3) tolerance in distance, for each).
  const double slack = 2.0 * std::sqrt(3.0) * params_.position_tolerance;
  for (int a = 0; a < num_tasks(); ++a) {
    const Task& ta = tasks_[static_cast<std::size_t>(a)];
    if (!pins_point(ta)) continue;
    for (int b = a + 1; b < num_tasks(); ++b) {
      const Task& tb = tasks_[static_cast<std::size_t>(b)];
      if (!pins_point(tb)) continue;
      if ((ta.target.position - tb.target.position).norm() > reach_(a, b) + slack) return true;
    }
  }
  return false;
}

MCPC_INLINE void WholeBodyIk::warm_up(const Configuration& q) noexcept {
  if (q.joints.size() != model_->num_joints()) return;
  kin_.update(q);
  dv_.setZero();
  IkResult res;
  const double e = errors(res);
  z_.setZero();
  lo_.setConstant(-std::numeric_limits<double>::infinity());
  hi_.setConstant(std::numeric_limits<double>::infinity());
  assemble((std::isfinite(e) ? e : 0.0) + params_.damping, has_momentum_task_);
  bounded_step(1, false, res.solves);
  model_gradient();
}

MCPC_INLINE IkResult WholeBodyIk::solve(Configuration& q) noexcept {
  IkResult res;
  const int nj = model_->num_joints();
  if (q.joints.size() != nj || !q.joints.allFinite() || !q.base_position.allFinite() ||
      !q.base_rotation.allFinite()) {
    res.status = IkStatus::kInvalidInput;
    return res;
  }
  // Absolute joint bounds of this solve: position limits, and velocity limits over dt.
  for (int j = 0; j < nj; ++j) {
    const Joint& jt = model_->joint(j);
    double lo = jt.lower, hi = jt.upper;
    if (params_.dt > 0.0 && std::isfinite(jt.velocity)) {
      const double dmax = jt.velocity * params_.dt;
      lo = std::max(lo, q.joints(j) - dmax);
      hi = std::min(hi, q.joints(j) + dmax);
      if (lo > hi) {  // started outside the limits: move toward them at the velocity limit
        lo = hi = q.joints(j) < jt.lower ? q.joints(j) + dmax : q.joints(j) - dmax;
      }
    }
    q_lo_(j) = lo;
    q_hi_(j) = hi;
  }
  double e_prev = std::numeric_limits<double>::infinity();
  int stalled = 0;
  bool momentum = false;
  if (has_momentum_task_) {
    for (const Task& t : tasks_)
      momentum = momentum || (t.type == IkTaskType::kAngularMomentum && t.enabled);
    q_start_.base_position = q.base_position;
    q_start_.base_rotation = q.base_rotation;
    q_start_.joints = q.joints;
  }
  for (int it = 0;; ++it) {
    kin_.update(q);
    if (momentum) {  // the step of this solve so far, q (-) q_start
      dv_.head<3>() = q.base_position - q_start_.base_position;
      dv_.segment<3>(3) = so3::log(q.base_rotation * q_start_.base_rotation.transpose());
      dv_.tail(nj) = q.joints - q_start_.joints;
    }
    const double e = errors(res);
    if (!std::isfinite(e)) {  // NaN or infinite targets or weights
      res.status = IkStatus::kInvalidInput;
      break;
    }
    // The posture acts in the first step of each solve only (see the header); that step is
    // taken even when the tasks are already met, unless the posture error is negligible too.
    // An enabled angular momentum task (a soft task) likewise always gets the first step.
    const bool posture_step = it == 0 && params_.posture_gain > 0.0 &&
                              (q_nominal_ - q.joints).cwiseAbs().maxCoeff() * params_.posture_gain >
                                  params_.orientation_tolerance;
    const bool soft_step = posture_step || (it == 0 && momentum);
    if (!soft_step && res.max_position_error <= params_.position_tolerance &&
        res.max_orientation_error <= params_.orientation_tolerance) {
      res.status = IkStatus::kConverged;
      break;
    }
    if (e > (1.0 - params_.stall_ratio) * e_prev) {
      if (++stalled >= 2) {
        res.status = IkStatus::kUnreachable;
        break;
      }
    } else {
      stalled = 0;
    }
    const bool budget = params_.max_solves > 0;
    if (it == params_.max_iterations || (budget && res.solves >= params_.max_solves)) {
      res.status = out_of_reach() ? IkStatus::kUnreachable : IkStatus::kIterationLimit;
      break;
    }
    e_prev = e;
    res.iterations = it + 1;
    z_.head<kBaseDof>().setZero();
    for (int j = 0; j < nj; ++j) {
      const int i = kBaseDof + j;
      z_(i) = posture_step ? params_.posture_gain * (q_nominal_(j) - q.joints(j)) : 0.0;
      lo_(i) = q_lo_(j) - q.joints(j);
      hi_(i) = q_hi_(j) - q.joints(j);
    }
    assemble(e + params_.damping, soft_step);
    const int passes = budget ? std::min(params_.max_limit_passes, params_.max_solves - res.solves)
                              : params_.max_limit_passes;
    res.limits_active = bounded_step(passes, it == 0, res.solves);
    q.base_position += dq_.head<3>();
    q.base_rotation = so3::exp(dq_.segment<3>(3)) * q.base_rotation;
    q.joints += dq_.tail(nj);
  }
  // Keep the base rotation orthonormal over many control cycles (each step multiplies by exp()).
  q.base_rotation = Eigen::Quaterniond(q.base_rotation).normalized().toRotationMatrix();
  return res;
}

}  // namespace mcpc::robot
