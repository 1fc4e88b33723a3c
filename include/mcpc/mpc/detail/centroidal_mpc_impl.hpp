#pragma once
#include "mcpc/mpc/centroidal_mpc.hpp"

#include "mcpc/config/params.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace mcpc {

namespace detail {

// Every entry finite and within kMaxPlanMagnitude.
template <typename Derived>
bool mpc_in_range(const Eigen::MatrixBase<Derived>& m) noexcept {
  return m.allFinite() && m.cwiseAbs().maxCoeff() <= kMaxPlanMagnitude;
}

}  // namespace detail

MCPC_INLINE CentroidalMpcParams
CentroidalMpcParams::from_planner(const CentroidalPlannerParams& planner) {
  CentroidalMpcParams p;
  p.mass = planner.mass;
  p.inertia = planner.inertia;
  p.q_linear_position = planner.q_linear_position;
  p.q_linear_wrench = planner.q_linear_wrench;
  p.r_linear = planner.r_linear;
  p.q_angular_position = planner.q_angular_position;
  p.q_angular_wrench = planner.q_angular_wrench;
  p.r_angular = planner.r_angular;
  return p;
}

MCPC_COLD MCPC_INLINE void CentroidalMpcParams::validate() const {
  constexpr const char* kOwner = "CentroidalMpcParams";
  param::positive(kOwner, "mass", mass, "kg");
  param::positive(kOwner, "inertia.x", inertia.x(), "kg m^2");
  param::positive(kOwner, "inertia.y", inertia.y(), "kg m^2");
  param::positive(kOwner, "inertia.z", inertia.z(), "kg m^2");
  param::non_negative(kOwner, "q_linear_position", q_linear_position);
  // The wrench weights make Q = B^T B positive definite with a condition number the solver can
  // use (the jerk weight alone would, at 1e-8 / (m dt)^2, leave it near singular).
  param::require(q_linear_wrench > 0.0 && std::isfinite(q_linear_wrench), kOwner, "q_linear_wrench",
                 q_linear_wrench,
                 "finite and > 0 (it keeps the condensed Hessian positive definite)");
  param::non_negative(kOwner, "r_linear", r_linear);
  param::non_negative(kOwner, "q_angular_position", q_angular_position);
  param::require(q_angular_wrench > 0.0 && std::isfinite(q_angular_wrench), kOwner,
                 "q_angular_wrench", q_angular_wrench,
                 "finite and > 0 (it keeps the condensed Hessian positive definite)");
  param::non_negative(kOwner, "r_angular", r_angular);
  param::require(regularization > 0.0 && std::isfinite(regularization), kOwner, "regularization",
                 regularization,
                 "finite and > 0 (the dual Newton method needs a strongly convex problem)");
  param::positive(kOwner, "horizon_dt", horizon_dt, "s");
  param::int_in(kOwner, "horizon_steps", horizon_steps, 1, kMpcMaxHorizonSteps);
  param::int_in(kOwner, "max_contacts", max_contacts, 1, contact::kMaxContacts);
  param::int_in(kOwner, "max_generators", max_generators, 1,
                contact::kMaxContacts * contact::kMaxContactGenerators);
  if (static_cast<long>(horizon_steps) * max_generators > kMpcMaxColumns) {
    param::fail_int(kOwner, "max_generators", max_generators,
                    "<= " + std::to_string(kMpcMaxColumns) + " / horizon_steps");
  }
  param::int_in(kOwner, "max_iterations", max_iterations, 1, 10000);
}

MCPC_INLINE CentroidalMpc::CentroidalMpc(const Params& params)
    : params_((params.validate(), params)), n_(params.horizon_steps), maxg_(params.max_generators) {
  const auto n = static_cast<std::size_t>(n_);
  const Eigen::Index cols = static_cast<Eigen::Index>(n_) * maxg_;
  for (int a = 0; a < 6; ++a)
    build_axis(a);
  state_.assign(n, SampleState::kUnset);
  refs_.assign(n, CentroidalReference{});
  cols_.assign(n, 0);
  offset_.assign(n, 0);
  gen_.setZero(6, cols);
  origin_.setZero(3, cols);
  gm_.setZero(6, cols);
  moment_points_.assign(n, Vector3d::Zero());
  point_override_.assign(n, Vector3d::Zero());
  has_override_.assign(n, 0);
  colnorm_.setZero(cols);
  gtr_.setZero(cols);
  lambda_.setZero(cols);
  grad_.setZero(cols);
  gtd_.setZero(cols);
  best_.setZero(cols);
  passive_.assign(static_cast<std::size_t>(cols), 0);
  const int m = 6 * n_;
  for (Eigen::VectorXd* v : {&rhs_, &qv_, &r_, &rn_, &dir_, &trial_, &tmp_, &tmp2_, &w_})
    v->setZero(m);
  xa_.setZero(n_);
  ya_.setZero(n_);
  da_.setZero(3 * n_);
  k_.setZero(m, m);
  planned_.assign(n, CentroidalPlanState{});
}

MCPC_INLINE void CentroidalMpc::build_axis(int a) {
  Axis& ax = axes_[static_cast<std::size_t>(a)];
  const bool linear = a < 3;
  ax.inertia = linear ? params_.mass : params_.inertia(a - 3);
  ax.gravity = a == 2 ? params_.mass * kGravity : 0.0;
  ax.sp = std::sqrt(linear ? params_.q_linear_position : params_.q_angular_position);
  ax.sw = std::sqrt(linear ? params_.q_linear_wrench : params_.q_angular_wrench);
  ax.sr = std::sqrt(linear ? params_.r_linear : params_.r_angular);
  const int n = n_;
  const double dt = params_.horizon_dt;
  ax.b.setZero(3 * n, n);
  // Position at t_j+1 (row j): sum over k <= j of dt^2 (j - k + 1/2) u_k / m (zero-order hold).
  for (int j = 0; j < n; ++j) {
    for (int k = 0; k <= j; ++k)
      ax.b(j, k) = ax.sp * dt * dt * (j - k + 0.5) / ax.inertia;
  }
  for (int k = 0; k < n; ++k) {
    ax.b(n + k, k) = ax.sw;  // resultant wrench of interval k
    const double jr = ax.sr / (ax.inertia * dt);
    ax.b(2 * n + k, k) = jr;  // jerk across the start of interval k
    if (k > 0) ax.b(2 * n + k, k - 1) = -jr;
  }
  ax.q = ax.b.transpose() * ax.b;
  Eigen::LLT<Eigen::MatrixXd> llt(ax.q);
  if (llt.info() != Eigen::Success) {
    param::fail("CentroidalMpcParams", a < 3 ? "q_linear_wrench" : "q_angular_wrench",
                a < 3 ? params_.q_linear_wrench : params_.q_angular_wrench,
                "large enough that the condensed Hessian is positive definite");
  }
  ax.h = llt.solve(Eigen::MatrixXd::Identity(n, n));
  ax.d.setZero(3 * n);
  ax.qd.setZero(n);
}

MCPC_INLINE bool CentroidalMpc::set_sample(int k, const contact::ContactSet& contacts,
                                           const CentroidalReference& ref) noexcept {
  if (k < 0 || k >= n_) return false;
  const auto ks = static_cast<std::size_t>(k);
  const bool ref_ok = ref.com.allFinite() && ref.com.cwiseAbs().maxCoeff() <= kMaxPlanMagnitude &&
                      detail::mpc_in_range(ref.euler) && detail::mpc_in_range(ref.wrench);
  if (!ref_ok) {
    state_[ks] = SampleState::kInvalid;
    return false;
  }
  if (contacts.size() > params_.max_contacts || contacts.num_generators() > maxg_) {
    state_[ks] = SampleState::kCapacity;
    return false;
  }
  refs_[ks] = ref;
  has_override_[ks] = 0;
  const Eigen::Index base = static_cast<Eigen::Index>(k) * maxg_;
  Eigen::Index c = 0;
  for (int i = 0; i < contacts.size(); ++i) {
    const contact::Contact& ct = contacts[i];
    const int g = ct.num_generators();
    auto block = gen_.block(0, base + c, 6, g);
    ct.world_generators(ct.position(), block);
    for (int j = 0; j < g; ++j)
      origin_.col(base + c + j) = ct.position();
    c += g;
  }
  cols_[ks] = static_cast<int>(c);
  state_[ks] = SampleState::kOk;
  return true;
}

MCPC_INLINE bool CentroidalMpc::set_moment_point(int k, const Vector3d& point) noexcept {
  if (k < 0 || k >= n_ || !point.allFinite() || point.cwiseAbs().maxCoeff() > kMaxPlanMagnitude) {
    return false;
  }
  const auto ks = static_cast<std::size_t>(k);
  point_override_[ks] = point;
  has_override_[ks] = 1;
  return true;
}

MCPC_INLINE Vector6d CentroidalMpc::resultant_wrench(int k) const noexcept {
  Vector6d w = contact_wrench(k);
  w(2) -= params_.mass * kGravity;
  return w;
}

MCPC_INLINE void CentroidalMpc::build_generators() noexcept {
  int off = 0;
  for (int k = 0; k < n_; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const Vector3d prev = k == 0 ? anchor_ : refs_[ks - 1].com;
    const Vector3d mk =
        has_override_[ks] ? point_override_[ks] : Vector3d(0.5 * (prev + refs_[ks].com));
    moment_points_[ks] = mk;
    offset_[ks] = off;
    const Eigen::Index base = static_cast<Eigen::Index>(k) * maxg_;
    Vector6d qkk;
    for (int a = 0; a < 6; ++a)
      qkk(a) = axes_[static_cast<std::size_t>(a)].q(k, k);
    for (int j = 0; j < cols_[ks]; ++j) {
      const Eigen::Index src = base + j;
      const Eigen::Index dst = off + j;
      const Vector3d f = gen_.block<3, 1>(0, src);
      gm_.block<3, 1>(0, dst) = f;
      // Moment about m_k: about the contact origin plus (origin - m_k) x f (eq. 8).
      gm_.block<3, 1>(3, dst) =
          gen_.block<3, 1>(3, src) + (origin_.block<3, 1>(0, src) - mk).cross(f);
      colnorm_(dst) = std::sqrt(gm_.col(dst).cwiseAbs2().dot(qkk) + params_.regularization);
    }
    off += cols_[ks];
  }
  total_cols_ = off;
}

MCPC_INLINE void CentroidalMpc::build_rhs(const CentroidalPlanState& initial) noexcept {
  const int n = n_;
  const double dt = params_.horizon_dt;
  double b2 = 0.0;
  for (int a = 0; a < 6; ++a) {
    Axis& ax = axes_[static_cast<std::size_t>(a)];
    const bool linear = a < 3;
    const double v0 = linear ? initial.com_vel(a) : initial.euler_rate(a - 3);
    const double a0 = linear ? initial.com_acc(a) : initial.euler_acc(a - 3);
    const double p0 = linear ? 0.0 : initial.euler(a - 3);  // CoM relative to the initial CoM
    const double g = ax.gravity / ax.inertia;
    for (int j = 0; j < n; ++j) {
      const CentroidalReference& ref = refs_[static_cast<std::size_t>(j)];
      const double pref = linear ? ref.com(a) - anchor_(a) : ref.euler(a - 3);
      const double tj = (j + 1) * dt;
      ax.d(j) = ax.sp * (pref - p0 - tj * v0 + 0.5 * g * tj * tj);
      ax.d(n + j) = ax.sw * (ref.wrench(a) + ax.gravity);
      ax.d(2 * n + j) = j == 0 ? ax.sr * (a0 + g) / dt : 0.0;
    }
    ax.qd.noalias() = ax.b.transpose() * ax.d;
    b2 += ax.d.squaredNorm();
    for (int k = 0; k < n; ++k)
      qv_(6 * k + a) = ax.qd(k);
  }
  b_norm_ = std::sqrt(b2);
  hmul(qv_, rhs_);
}

MCPC_INLINE void CentroidalMpc::hmul(const Eigen::VectorXd& x, Eigen::VectorXd& out) noexcept {
  for (int a = 0; a < 6; ++a) {
    for (int k = 0; k < n_; ++k)
      xa_(k) = x(6 * k + a);
    ya_.noalias() = axes_[static_cast<std::size_t>(a)].h.selfadjointView<Eigen::Lower>() * xa_;
    for (int k = 0; k < n_; ++k)
      out(6 * k + a) = ya_(k);
  }
}

MCPC_INLINE void CentroidalMpc::gtr(const Eigen::VectorXd& r) noexcept { gtr_into(r, gtr_); }

MCPC_INLINE void CentroidalMpc::gtr_into(const Eigen::VectorXd& r, Eigen::VectorXd& out) noexcept {
  for (int k = 0; k < n_; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    out.segment(offset_[ks], cols_[ks]).noalias() =
        gm_.middleCols(offset_[ks], cols_[ks]).transpose() * r.segment<6>(6 * k);
  }
}

MCPC_INLINE double CentroidalMpc::line_search() noexcept {
  // phi(r + t d) is a convex piecewise quadratic in t; its derivative
  //   phi'(t) = c1 + t c2 + sum_j max(0, a_j + t b_j) b_j,  a = G^T r, b = G^T d,
  // is increasing. The exact minimizer over (0, 1] by bisection on phi' (each step O(columns),
  // against the O((6N)^3) factorization of a Newton step), then the root of phi' on the last
  // bracket by linear interpolation (exact when no kink lies inside it).
  const int nc = total_cols_;
  gtr_into(dir_, gtd_);  // b (gtr_ holds a = G^T r)
  hmul(r_, tmp2_);
  hmul(dir_, trial_);
  const double eps = params_.regularization;
  const double c1 = eps * tmp2_.dot(dir_) - rhs_.dot(dir_);
  const double c2 = eps * dir_.dot(trial_);
  auto dphi = [&](double t) {
    double v = c1 + t * c2;
    for (int j = 0; j < nc; ++j) {
      const double z = gtr_(j) + t * gtd_(j);
      if (z > 0.0) v += z * gtd_(j);
    }
    return v;
  };
  const double d1 = dphi(1.0);
  if (d1 <= 0.0) return 1.0;
  double lo = 0.0, hi = 1.0, dlo = dphi(0.0), dhi = d1;
  if (!(dlo < 0.0)) return 1.0;  // not a descent direction (rounding): the Newton point
  // The full step when it meets the Armijo condition phi(r + d) - phi(r) <= 1e-4 phi'(0): it
  // changes the passive set as Newton's method would (as many columns at once); only a step
  // that fails it is shortened to the exact minimizer on the line.
  double change = c1 + 0.5 * c2;
  for (int j = 0; j < nc; ++j) {
    const double z1 = std::max(0.0, gtr_(j) + gtd_(j));
    const double z0 = std::max(0.0, gtr_(j));
    change += 0.5 * (z1 - z0) * (z1 + z0);
  }
  if (change <= 1e-4 * dlo) return 1.0;
  for (int i = 0; i < 40; ++i) {
    const double mid = 0.5 * (lo + hi);
    const double dm = dphi(mid);
    if (dm <= 0.0) {
      lo = mid;
      dlo = dm;
    } else {
      hi = mid;
      dhi = dm;
    }
  }
  const double t = lo + (hi - lo) * (-dlo) / (dhi - dlo);
  return t > 0.0 ? std::min(t, 1.0) : hi;
}

MCPC_INLINE bool CentroidalMpc::factor_passive() noexcept {
  const int m = 6 * n_;
  const double eps = params_.regularization;
  // Lower triangle of K = eps H + G_P G_P^T (row-major): H couples one axis across intervals,
  // G_P G_P^T the six axes of one interval.
  for (int i = 0; i < m; ++i)
    k_.row(i).head(i + 1).setZero();
  for (int a = 0; a < 6; ++a) {
    const Eigen::MatrixXd& h = axes_[static_cast<std::size_t>(a)].h;
    for (int k = 0; k < n_; ++k) {
      for (int j = 0; j <= k; ++j)
        k_(6 * k + a, 6 * j + a) = eps * h(k, j);
    }
  }
  for (int k = 0; k < n_; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    Eigen::Matrix<double, 6, 6> s = Eigen::Matrix<double, 6, 6>::Zero();
    for (int j = offset_[ks]; j < offset_[ks] + cols_[ks]; ++j) {
      if (passive_[static_cast<std::size_t>(j)]) {
        const Vector6d g = gm_.col(j);
        s.noalias() += g * g.transpose();
      }
    }
    for (int a = 0; a < 6; ++a) {
      for (int b = 0; b <= a; ++b)
        k_(6 * k + a, 6 * k + b) += s(a, b);
    }
  }
  // In-place Cholesky K = L L^T, lower triangle, by rows (each entry one contiguous dot product).
  for (int i = 0; i < m; ++i) {
    auto li = k_.row(i);
    for (int j = 0; j < i; ++j) {
      const double v = k_(i, j) - li.head(j).dot(k_.row(j).head(j));
      k_(i, j) = v / k_(j, j);
    }
    const double d = k_(i, i) - li.head(i).squaredNorm();
    if (!(d > 0.0) || !std::isfinite(d)) return false;
    k_(i, i) = std::sqrt(d);
  }
  return true;
}

MCPC_INLINE void CentroidalMpc::solve_factored(Eigen::VectorXd& v) const noexcept {
  const int m = 6 * n_;
  for (int i = 0; i < m; ++i)
    v(i) = (v(i) - k_.row(i).head(i).dot(v.head(i).transpose())) / k_(i, i);
  for (int i = m - 1; i >= 0; --i) {
    v(i) /= k_(i, i);
    v.head(i) -= v(i) * k_.row(i).head(i).transpose();
  }
}

MCPC_INLINE void CentroidalMpc::kp_times(const Eigen::VectorXd& r, Eigen::VectorXd& out) noexcept {
  // out = (eps H + G_P G_P^T) r for the passive flags.
  hmul(r, out);
  out *= params_.regularization;
  for (int k = 0; k < n_; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    Vector6d acc = Vector6d::Zero();
    const Vector6d rk = r.segment<6>(6 * k);
    for (int j = offset_[ks]; j < offset_[ks] + cols_[ks]; ++j) {
      if (passive_[static_cast<std::size_t>(j)]) acc += gm_.col(j) * gm_.col(j).dot(rk);
    }
    out.segment<6>(6 * k) += acc;
  }
}

MCPC_INLINE double CentroidalMpc::certify(const Eigen::VectorXd& r, double* objective) noexcept {
  gtr(r);
  lambda_.head(total_cols_) = gtr_.head(total_cols_).cwiseMax(0.0);
  return check(objective);
}

MCPC_INLINE double CentroidalMpc::check(double* objective) noexcept {
  const double eps = params_.regularization;
  const int nc = total_cols_;
  for (int k = 0; k < n_; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    w_.segment<6>(6 * k).noalias() =
        gm_.middleCols(offset_[ks], cols_[ks]) * lambda_.segment(offset_[ks], cols_[ks]);
  }
  // Qw - q per axis, and the objective |B w - d|^2 + eps |lambda|^2 from the residual rows.
  double f = eps * lambda_.head(nc).squaredNorm();
  for (int a = 0; a < 6; ++a) {
    const Axis& ax = axes_[static_cast<std::size_t>(a)];
    for (int k = 0; k < n_; ++k)
      xa_(k) = w_(6 * k + a);
    da_.noalias() = ax.b * xa_;
    da_ -= ax.d;
    f += da_.squaredNorm();
    ya_.noalias() = ax.b.transpose() * da_;  // Q w - q = B^T (B w - d)
    for (int k = 0; k < n_; ++k)
      tmp_(6 * k + a) = ya_(k);
  }
  double s = b_norm_;
  for (int j = 0; j < nc; ++j)
    s += colnorm_(j) * lambda_(j);
  double kkt = 0.0;
  for (int k = 0; k < n_; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const Vector6d gk = tmp_.segment<6>(6 * k);
    for (int j = offset_[ks]; j < offset_[ks] + cols_[ks]; ++j) {
      const double g = gm_.col(j).dot(gk) + eps * lambda_(j);
      grad_(j) = g;
      const double viol = lambda_(j) > 0.0 ? std::abs(g) : std::max(0.0, -g);
      if (s > 0.0) kkt = std::max(kkt, viol / (colnorm_(j) * s));
    }
  }
  if (!std::isfinite(kkt) || !std::isfinite(f)) kkt = std::numeric_limits<double>::infinity();
  // Never worse than lambda = 0 (the problem's f(0) = |b|^2).
  if (f > (1.0 + kMpcKktTolerance) * b_norm_ * b_norm_) {
    kkt = std::max(kkt, 2.0 * kMpcKktTolerance);
  }
  *objective = f;
  return kkt;
}

MCPC_INLINE void CentroidalMpc::refine_primal() noexcept {
  const double eps = params_.regularization;
  // v = G_P g (6N), then v = K^-1 v.
  for (int k = 0; k < n_; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    Vector6d acc = Vector6d::Zero();
    for (int j = offset_[ks]; j < offset_[ks] + cols_[ks]; ++j) {
      if (passive_[static_cast<std::size_t>(j)]) acc += grad_(j) * gm_.col(j);
    }
    dir_.segment<6>(6 * k) = acc;
  }
  solve_factored(dir_);
  for (int k = 0; k < n_; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const Vector6d vk = dir_.segment<6>(6 * k);
    for (int j = offset_[ks]; j < offset_[ks] + cols_[ks]; ++j) {
      if (!passive_[static_cast<std::size_t>(j)]) continue;
      const double d = -(grad_(j) - gm_.col(j).dot(vk)) / eps;
      lambda_(j) = std::max(0.0, lambda_(j) + d);
    }
  }
}

MCPC_INLINE void CentroidalMpc::fill_plan(const CentroidalPlanState& initial) noexcept {
  const double dt = params_.horizon_dt;
  Vector6d p, v;
  p << Vector3d::Zero(), initial.euler;
  v << initial.com_vel, initial.euler_rate;
  for (int k = 0; k < n_; ++k) {
    CentroidalPlanState& s = planned_[static_cast<std::size_t>(k)];
    Vector6d acc;
    for (int a = 0; a < 6; ++a) {
      const Axis& ax = axes_[static_cast<std::size_t>(a)];
      acc(a) = (w_(6 * k + a) - ax.gravity) / ax.inertia;
    }
    p += dt * v + 0.5 * dt * dt * acc;
    v += dt * acc;
    s.com = anchor_ + p.head<3>();
    s.com_vel = v.head<3>();
    s.com_acc = acc.head<3>();
    s.euler = p.tail<3>();
    s.euler_rate = v.tail<3>();
    s.euler_acc = acc.tail<3>();
  }
}

MCPC_INLINE void CentroidalMpc::fail(MpcStatus status,
                                     const CentroidalPlanState& initial) noexcept {
  lambda_.setZero();
  w_.setZero();
  result_ = MpcResult{};
  result_.status = status;
  has_warm_ = false;
  // The plan of zero contact wrench would be a fall; hold the initial state instead.
  for (CentroidalPlanState& s : planned_)
    s = initial;
}

MCPC_INLINE MpcResult CentroidalMpc::solve(const CentroidalPlanState& initial,
                                           bool warm_start) noexcept {
  for (int k = 0; k < n_; ++k) {
    const SampleState st = state_[static_cast<std::size_t>(k)];
    if (st == SampleState::kCapacity) {
      fail(MpcStatus::kCapacityExceeded, initial);
      return result_;
    }
    if (st != SampleState::kOk) {
      fail(MpcStatus::kInvalidInput, initial);
      return result_;
    }
  }
  if (!initial.com.allFinite() || !detail::mpc_in_range(initial.com_vel) ||
      !detail::mpc_in_range(initial.com_acc) || !detail::mpc_in_range(initial.euler) ||
      !detail::mpc_in_range(initial.euler_rate) || !detail::mpc_in_range(initial.euler_acc)) {
    fail(MpcStatus::kInvalidInput, initial);
    return result_;
  }
  for (int k = 0; k < n_; ++k) {
    if (!(refs_[static_cast<std::size_t>(k)].com - initial.com).allFinite()) {
      fail(MpcStatus::kInvalidInput, initial);
      return result_;
    }
  }
  anchor_ = initial.com;
  build_generators();
  build_rhs(initial);
  const int nc = total_cols_;
  const int cap = params_.max_iterations;
  MpcResult res;
  res.columns = nc;
  res.warm_started = warm_start && has_warm_;
  int it = 0;
  bool done = false;
  bool full = false;  // the last step was a full Newton step for the flags in passive_
  bool broken = false;
  if (!res.warm_started) {
    // Cold start: the Newton point with every column passive.
    std::fill(passive_.begin(), passive_.begin() + nc, 1);
    if (factor_passive()) {
      r_ = rhs_;
      solve_factored(r_);
      full = true;
    } else {
      broken = true;
    }
    it = 1;
  }
  while (!broken) {
    gtr(r_);
    if (full) {
      bool same = true;
      for (int j = 0; j < nc && same; ++j)
        same = (gtr_(j) > 0.0) == (passive_[static_cast<std::size_t>(j)] != 0);
      if (same) {
        done = true;
        break;
      }
    }
    if (it >= cap) break;
    for (int j = 0; j < nc; ++j)
      passive_[static_cast<std::size_t>(j)] = gtr_(j) > 0.0 ? 1 : 0;
    if (!factor_passive()) {
      broken = true;
      break;
    }
    ++it;
    rn_ = rhs_;
    solve_factored(rn_);
    dir_ = rn_ - r_;
    // The gradient of phi at r: (eps H + G_P G_P^T) r - H q (P: the sign pattern of r).
    kp_times(r_, tmp_);
    tmp_ -= rhs_;
    const double slope = tmp_.dot(dir_);
    if (!(slope < 0.0)) {  // no descent left (rounding level): take the Newton point
      r_ = rn_;
      full = true;
      continue;
    }
    const double t = line_search();
    full = t == 1.0;
    if (full) {
      r_ = rn_;
    } else {
      r_ += t * dir_;
    }
    // Degenerate columns (g_j^T r at rounding level) can flip between steps without changing
    // lambda: stop as soon as the certificate holds.
    double objective = 0.0;
    if (certify(r_, &objective) <= kMpcKktTolerance) {
      done = true;
      break;
    }
  }
  if (broken || !r_.allFinite()) {
    fail(MpcStatus::kInaccurate, initial);
    result_.iterations = it;
    result_.columns = nc;
    return result_;
  }
  double objective = 0.0;
  double kkt = certify(r_, &objective);
  // Primal refinement at the final passive set when the certificate misses the tolerance.
  // lambda = max(0, G^T r) loses precision when r is large (a reference far outside the cones
  // makes q - Q w large and r = (q - Q w) / eps huge against lambda): then the primal system of
  // the passive set, (G_P^T Q G_P + eps I) d = -g with g the primal gradient evaluated at lambda
  // (accurate), is solved through the factor of K = eps H + G_P G_P^T that is still in k_
  // (Woodbury: (G_P^T Q G_P + eps I)^-1 = (I - G_P^T K^-1 G_P) / eps), and lambda += d.
  // Also taken at a certified lambda while its error is above 1e-12, for the margin; the best
  // lambda is kept.
  for (int ref = 0; ref < 4 && done && kkt > 1e-3 * kMpcKktTolerance; ++ref) {
    best_.head(nc) = lambda_.head(nc);
    refine_primal();
    const double next = check(&objective);
    if (!(next < kkt)) {  // no gain: back to the best (and its gradient)
      lambda_.head(nc) = best_.head(nc);
      kkt = check(&objective);
      break;
    }
    kkt = next;
  }
  res.iterations = it;
  res.objective = objective;
  res.kkt_error = kkt;
  res.passive = static_cast<int>((lambda_.head(nc).array() > 0.0).count());
  res.status = kkt <= kMpcKktTolerance
                   ? MpcStatus::kConverged
                   : (done ? MpcStatus::kInaccurate : MpcStatus::kIterationLimit);
  has_warm_ = true;
  fill_plan(initial);
  result_ = res;
  return result_;
}

MCPC_INLINE Eigen::MatrixXd CentroidalMpc::condensed_matrix() const {
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(18 * n_, total_cols_);
  for (int ax = 0; ax < 6; ++ax) {
    const Eigen::MatrixXd& b = axes_[static_cast<std::size_t>(ax)].b;
    for (int k = 0; k < n_; ++k) {
      const auto ks = static_cast<std::size_t>(k);
      for (int j = offset_[ks]; j < offset_[ks] + cols_[ks]; ++j)
        a.block(3 * n_ * ax, j, 3 * n_, 1) = b.col(k) * gm_(ax, j);
    }
  }
  return a;
}

MCPC_INLINE Eigen::VectorXd CentroidalMpc::condensed_rhs() const {
  Eigen::VectorXd d(18 * n_);
  for (int ax = 0; ax < 6; ++ax)
    d.segment(3 * n_ * ax, 3 * n_) = axes_[static_cast<std::size_t>(ax)].d;
  return d;
}

}  // namespace mcpc
