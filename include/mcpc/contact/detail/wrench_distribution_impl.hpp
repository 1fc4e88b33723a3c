#pragma once
#include "mcpc/contact/wrench_distribution.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

#include "mcpc/config/params.hpp"

namespace mcpc::contact {

namespace detail {

MCPC_INLINE NnlsParams nnls_params(const ContactWrenchSolverParams& p, int penalty_rows) {
  p.validate();
  NnlsParams np;
  np.max_rows = 6 + penalty_rows * p.max_contacts;
  np.max_cols = p.max_generators;
  np.max_iterations = p.max_iterations;
  np.simd = p.simd;
  return np;
}

MCPC_INLINE int count_penalty_rows(const ContactWrenchSolverParams& p) {
  int q = 0;
  for (int k = 0; k < 6; ++k)
    q += p.local_penalty(k) > 0.0 ? 1 : 0;
  return q;
}

}  // namespace detail
using namespace detail;

MCPC_COLD MCPC_INLINE void ContactWrenchSolverParams::validate() const {
  constexpr const char* kOwner = "ContactWrenchSolverParams";
  // Upper bounds before anything is sized from them (rows = 6 + 6 max_contacts at most).
  param::int_in(kOwner, "max_contacts", max_contacts, 1, kMaxContacts);
  param::int_in(kOwner, "max_generators", max_generators, 1, kMaxSolverGenerators);
  param::non_negative(kOwner, "regularization", regularization);
  param::all_positive(kOwner, "wrench_weight", wrench_weight);
  param::all_non_negative(kOwner, "local_penalty", local_penalty);
  param::int_at_least(kOwner, "max_iterations", max_iterations, 0);
  // The NNLS workspace bounds its rows (kNnlsMaxRowsLimit): 6 + one row per penalized local
  // component and contact.
  const int penalty_rows = count_penalty_rows(*this);
  if (penalty_rows > 0 && max_contacts > (kNnlsMaxRowsLimit - 6) / penalty_rows) {
    param::fail_int(kOwner, "max_contacts", max_contacts,
                    "<= " + std::to_string((kNnlsMaxRowsLimit - 6) / penalty_rows) + " (6 + " +
                        std::to_string(penalty_rows) + " penalty rows x max_contacts <= " +
                        std::to_string(kNnlsMaxRowsLimit) + ")");
  }
}

MCPC_INLINE const char* to_string(WrenchStatus status) noexcept {
  switch (status) {
    case WrenchStatus::kConverged:
      return "converged";
    case WrenchStatus::kInaccurate:
      return "inaccurate";
    case WrenchStatus::kIterationLimit:
      return "iteration limit";
    case WrenchStatus::kNoContact:
      return "no contact";
    case WrenchStatus::kInvalidInput:
      return "invalid input";
    case WrenchStatus::kCapacityExceeded:
      return "capacity exceeded";
  }
  return "unknown";
}

MCPC_INLINE const ContactWrench* WrenchResult::find(LimbId limb) const noexcept {
  for (int i = 0; i < num_contacts; ++i) {
    if (contacts[static_cast<std::size_t>(i)].limb == limb) {
      return &contacts[static_cast<std::size_t>(i)];
    }
  }
  return nullptr;
}

MCPC_INLINE ContactWrenchSolver::ContactWrenchSolver(const ContactWrenchSolverParams& params)
    : params_(params), nnls_(nnls_params(params, count_penalty_rows(params))) {
  penalty_rows_ = 0;
  for (int k = 0; k < 6; ++k) {
    if (params.local_penalty(k) > 0.0) {
      sqrt_penalty_[penalty_rows_] = std::sqrt(params.local_penalty(k));
      penalty_index_[penalty_rows_++] = k;
    }
    sqrt_weight_[k] = std::sqrt(params.wrench_weight(k));
  }
  const int max_rows = 6 + penalty_rows_ * params.max_contacts;
  // Without penalty rows and with the regularization on (the Newton method, which has a row
  // form) A is assembled transposed_, one row of A per column of a_ (the NNLS's row kernels);
  // otherwise by columns (Lawson-Hanson and the penalty rows work on columns).
  transposed_ = penalty_rows_ == 0 && params.regularization > 0.0;
  a_ = transposed_ ? Eigen::MatrixXd::Zero(params.max_generators, 6)
                   : Eigen::MatrixXd::Zero(max_rows, params.max_generators);
  b_ = Eigen::VectorXd::Zero(max_rows);
  layout_limb_.assign(static_cast<std::size_t>(params.max_contacts), 0);
  layout_cols_.assign(static_cast<std::size_t>(params.max_contacts), 0);
  column_scale_.assign(static_cast<std::size_t>(params.max_contacts), 1.0);
  result_.contacts.resize(static_cast<std::size_t>(params.max_contacts));
  result_.lambda = Eigen::VectorXd::Zero(params.max_generators);
  seed_ = Eigen::VectorXd::Zero(params.max_generators);
}

MCPC_INLINE void ContactWrenchSolver::zero_contact_wrench(WrenchStatus status) noexcept {
  result_.status = status;
  result_.iterations = 0;
  result_.kkt_error = 0.0;
  result_.warm_started = false;
  result_.resultant.setZero();
  result_.residual = result_.desired;
  result_.relative_residual = result_.desired.isZero(0.0) ? 0.0 : 1.0;
  for (int i = 0; i < result_.num_contacts; ++i) {
    ContactWrench& cw = result_.contacts[static_cast<std::size_t>(i)];
    cw.world.setZero();
    cw.local.setZero();
  }
  result_.lambda.head(result_.num_columns).setZero();
}

MCPC_INLINE Eigen::MatrixXd ContactWrenchSolver::last_matrix() const {
  const int n = result_.num_columns;
  if (transposed_) return a_.topRows(n).transpose();
  return a_.topLeftCorner(rows_, n);
}

MCPC_INLINE bool ContactWrenchSolver::same_layout(const ContactSet& contacts) const noexcept {
  if (layout_size_ != contacts.size()) return false;
  for (int i = 0; i < layout_size_; ++i) {
    const std::size_t ii = static_cast<std::size_t>(i);
    if (layout_limb_[ii] != contacts[i].limb() || layout_cols_[ii] != contacts[i].num_generators())
      return false;
  }
  return true;
}

MCPC_INLINE void ContactWrenchSolver::warm_start_from(const WrenchResult& other) noexcept {
  const int nc = other.num_contacts;
  const int n = other.num_columns;
  if (nc <= 0 || n <= 0 || nc > params_.max_contacts || n > params_.max_generators ||
      other.lambda.size() < n || static_cast<int>(other.contacts.size()) < nc) {
    return;
  }
  for (int i = 0; i < nc; ++i) {
    const std::size_t ii = static_cast<std::size_t>(i);
    layout_limb_[ii] = other.contacts[ii].limb;
    layout_cols_[ii] = other.contacts[ii].num_columns;
  }
  layout_size_ = nc;
  // The solution's lambda has the support of the NNLS's variables (the weight scaling is > 0).
  result_.lambda.head(n) = other.lambda.head(n);
  nnls_.set_warm_start(other.lambda.head(n));
}

MCPC_INLINE const WrenchResult& ContactWrenchSolver::solve(const ContactSet& contacts,
                                                           const Vector6d& desired_wrench,
                                                           const Vector3d& moment_point) noexcept {
  WrenchResult& sol = result_;
  sol.desired = desired_wrench;
  sol.moment_point = moment_point;
  const int nc = contacts.size();
  int n = 0;
  for (int i = 0; i < nc; ++i)
    n += contacts[i].num_generators();
  const bool fits = nc <= params_.max_contacts && n <= params_.max_generators;
  sol.num_contacts = fits ? nc : 0;
  sol.num_columns = fits ? n : 0;
  rows_ = 6 + penalty_rows_ * sol.num_contacts;
  // The least-squares objective squares the wrench: beyond ~1e154 N it overflows and the NNLS
  // has nothing finite to minimize (a 1e300 m/s velocity error made the feedback ask for 7e302 N).
  double w2 = 0.0;
  for (int k = 0; k < 6; ++k)
    w2 += params_.wrench_weight(k) * desired_wrench(k) * desired_wrench(k);
  if (!fits || !std::isfinite(w2) || !moment_point.allFinite()) {
    zero_contact_wrench(fits ? WrenchStatus::kInvalidInput : WrenchStatus::kCapacityExceeded);
    layout_size_ = -1;
    return sol;
  }
  if (nc == 0 || n == 0) {
    zero_contact_wrench(WrenchStatus::kNoContact);
    return sol;
  }

  // Warm start. The same layout: the NNLS keeps its passive set. A switch: the previous lambda
  // (still in sol.lambda, in the old layout) is mapped contact by contact onto the new columns,
  // a contact that stays (same limb, same column count) keeping its own support and a new one
  // starting with all its columns passive (the Newton step drops those that pull).
  const bool unchanged = same_layout(contacts);
  bool seeded = false;
  if (!unchanged && layout_size_ > 0) {
    int col = 0;
    for (int i = 0; i < nc; ++i) {
      const int ni = contacts[i].num_generators();
      int old_col = 0;
      int found = -1;
      for (int k = 0; k < layout_size_ && found < 0; ++k) {
        const std::size_t kk = static_cast<std::size_t>(k);
        if (layout_limb_[kk] == contacts[i].limb() && layout_cols_[kk] == ni) {
          found = old_col;
        } else {
          old_col += layout_cols_[kk];
        }
      }
      if (found >= 0) {
        seed_.segment(col, ni) = sol.lambda.segment(found, ni);
        seeded = true;
      } else {
        seed_.segment(col, ni).setOnes();
      }
      col += ni;
    }
    if (seeded) nnls_.set_warm_start(seed_.head(n));
  }

  // Assemble [blockdiag(sqrt(S) L_i); sqrt(W) G] and [0; sqrt(W) w]: the penalty rows come
  // first so that the NNLS Gram matrix is an arrow matrix whose Cholesky has no fill-in (or A^T,
  // see the constructor).
  int col = 0;
  const int m = rows_;
  const int w0 = m - 6;                                    // first wrench row
  if (penalty_rows_ > 0) a_.block(0, 0, w0, n).setZero();  // (w0 = 0 rows: a loop over n)
  for (int i = 0; i < nc; ++i) {
    const Contact& c = contacts[i];
    const int ni = c.num_generators();
    ContactWrench& cw = sol.contacts[static_cast<std::size_t>(i)];
    cw.limb = c.limb();
    cw.first_column = col;
    cw.num_columns = ni;
    // Distribution weight w_i: the NNLS solves for lambda' = sqrt(w_i) lambda_i with the
    // columns scaled by 1 / sqrt(w_i), so eps ||lambda'||^2 = eps sum_i w_i ||lambda_i||^2 while
    // the fit and the penalty rows see the same lambda_i.
    const double scale = c.weight() == 1.0 ? 1.0 : 1.0 / std::sqrt(c.weight());
    column_scale_[static_cast<std::size_t>(i)] = scale;
    if (transposed_) {
      c.world_generators_transposed(moment_point, a_.block(col, 0, ni, 6), params_.simd);
      if (scale != 1.0) a_.block(col, 0, ni, 6) *= scale;
    } else {
      c.world_generators(moment_point, a_.block(w0, col, 6, ni), params_.simd);
      if (scale != 1.0) a_.block(w0, col, 6, ni) *= scale;
      for (int p = 0; p < penalty_rows_; ++p) {
        const int k = penalty_index_[p];
        a_.block(penalty_rows_ * i + p, col, 1, ni) =
            (scale * sqrt_penalty_[p]) * c.local_generators().row(k);
      }
    }
    layout_limb_[static_cast<std::size_t>(i)] = c.limb();
    layout_cols_[static_cast<std::size_t>(i)] = ni;
    col += ni;
  }
  layout_size_ = nc;
  b_.head(m).setZero();
  for (int k = 0; k < 6; ++k) {
    const double sw = sqrt_weight_[k];
    if (sw != 1.0) {
      if (transposed_) {
        a_.col(k).head(n) *= sw;
      } else {
        a_.block(w0 + k, 0, 1, n) *= sw;
      }
    }
    b_(w0 + k) = sw * desired_wrench(k);
  }

  const bool warm = unchanged || seeded;
  const NnlsResult r =
      transposed_ ? nnls_.solve_transposed(a_.topRows(n), b_.head(m), params_.regularization, warm)
                  : nnls_.solve(a_.topLeftCorner(m, n), b_.head(m), params_.regularization, warm);
  sol.iterations = r.iterations;
  sol.kkt_error = r.kkt_error;
  sol.warm_started = r.warm_started;
  if (r.status == NnlsStatus::kInvalidInput) {  // not reachable with finite input; be safe
    zero_contact_wrench(WrenchStatus::kInvalidInput);
    return sol;
  }
  // kOutOfRange (an objective beyond DBL_MAX) is not reachable from here either (|w| is bounded
  // above); it would be an uncertified lambda, like kInaccurate.
  sol.status = r.status == NnlsStatus::kConverged        ? WrenchStatus::kConverged
               : r.status == NnlsStatus::kIterationLimit ? WrenchStatus::kIterationLimit
                                                         : WrenchStatus::kInaccurate;
  sol.lambda.head(n) = nnls_.x();
  for (int i = 0; i < nc; ++i) {
    const double scale = column_scale_[static_cast<std::size_t>(i)];
    const ContactWrench& cw = sol.contacts[static_cast<std::size_t>(i)];
    if (scale != 1.0) sol.lambda.segment(cw.first_column, cw.num_columns) *= scale;
  }

  // eq. (14) per contact, and the resultant about the moment point.
  sol.resultant.setZero();
  for (int i = 0; i < nc; ++i) {
    const Contact& c = contacts[i];
    ContactWrench& cw = sol.contacts[static_cast<std::size_t>(i)];
    cw.local = c.local_wrench(sol.lambda.segment(cw.first_column, cw.num_columns), params_.simd);
    cw.world = c.local_to_world(cw.local);
    sol.resultant.head<3>() += cw.world.head<3>();
    sol.resultant.tail<3>() +=
        cw.world.tail<3>() + (c.position() - moment_point).cross(cw.world.head<3>());
  }
  if (!sol.resultant.allFinite()) {  // a non-finite lambda shows in the resultant: never pass it on
    zero_contact_wrench(WrenchStatus::kInvalidInput);
    return sol;
  }
  sol.residual = desired_wrench - sol.resultant;
  double r2 = 0.0;
  for (int k = 0; k < 6; ++k)
    r2 += params_.wrench_weight(k) * sol.residual(k) * sol.residual(k);
  sol.relative_residual = w2 > 0.0 ? std::sqrt(r2 / w2) : 0.0;
  return sol;
}

}  // namespace mcpc::contact
