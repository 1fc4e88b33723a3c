// Generic discrete preview controller (Katayama et al. 1985; Kajita et al. 2003), eq. (4)-(5).
//
// For x[k+1] = A x[k] + B u[k], y[k] = C x[k] and the cost
//   J = sum_k ||y[k] - y_ref[k]||^2_Q + ||u[k]||^2_R                                   (eq. 4)
// the optimal input with N previewed references is
//   u[k] = -K x[k] + sum_{i=1..N} F_i y_ref[k+i]                                        (eq. 5)
// with P the stabilizing DARE solution for (A, B, C'QC, R), S = R + B'PB, K = S^-1 B'PA,
// A_c = A - BK and F_i = S^-1 B' (A_c')^(i-1) C'Q. The infinite sum is truncated at N; mcpc adds
// the tail sum_{i>N} F_i = S^-1 B' (A_c')^(N-1) (I - A_c')^-1 C'Q - A_c'-weighted - to F_N, which
// is exactly optimal when the reference is held constant beyond the horizon. With it, a constant
// reference is tracked with zero steady-state error: the preview gains of an output that is a
// plain state (the CoM position) sum to K's gain on that state.
//
// Gains are computed once (constructor, set_system); control() is noexcept and allocation-free.
#pragma once

#include "mcpc/config/abi.hpp"

#include <Eigen/Dense>
#include <sstream>
#include <stdexcept>
#include <string>

#include "mcpc/config/params.hpp"
#include "mcpc/math/dare.hpp"
#include "mcpc/math/lti.hpp"

namespace mcpc {

template <int Nx, int Nu, int Ny>
class PreviewController {
 public:
  /// Largest number of previewed samples (Params::horizon).
  static constexpr int kMaxHorizon = 1000000;
  using State = Eigen::Matrix<double, Nx, 1>;
  using Input = Eigen::Matrix<double, Nu, 1>;
  using Output = Eigen::Matrix<double, Ny, 1>;
  using FeedbackGain = Eigen::Matrix<double, Nu, Nx>;
  using PreviewGain = Eigen::Matrix<double, Nu, Ny>;
  /// Horizon references, column i-1 = y_ref[k+i].
  using References = Eigen::Matrix<double, Ny, Eigen::Dynamic>;

  struct Params {
    Eigen::Matrix<double, Ny, Ny> q = Eigen::Matrix<double, Ny, Ny>::Identity();  ///< output weight
    Eigen::Matrix<double, Nu, Nu> r = Eigen::Matrix<double, Nu, Nu>::Identity();  ///< input weight
    double dt = 0.005;      ///< discretization period of the horizon Delta tau [s] (Table I)
    int horizon = 400;      ///< number of previewed samples N_h (Table I), <= kMaxHorizon
    bool terminal = true;   ///< fold the tail beyond the horizon into F_N (see file comment)
    DareOptions dare = {};  ///< Riccati solver options

    /// Throws std::invalid_argument ("PreviewController::Params.<field> = <value>: must be
    /// <rule>"). The gains are Nu x Ny horizon doubles; 1e6 samples (an hour at 5 ms, 16 MB for
    /// the planner's axes) is far beyond any preview and keeps Ny * horizon inside an int.
    void validate() const {
      param::positive("PreviewController::Params", "dt", dt, "s");
      param::int_in("PreviewController::Params", "horizon", horizon, 1, kMaxHorizon);
    }
  };

  /// Discretizes `sys` with a zero-order hold at params.dt and computes the gains.
  /// Throws std::invalid_argument on invalid parameters or when the DARE has no stabilizing
  /// solution (the message names the field or the DARE status).
  PreviewController(const ContinuousLti<Nx, Nu, Ny>& sys, const Params& params) : params_(params) {
    params.validate();
    f_.resize(Nu, Ny * params.horizon);
    set_system(sys);
  }

  /// Recomputes every gain for a new continuous system (e.g. a new mass), same dt and horizon.
  /// Not for the control loop: it solves a Riccati equation and N small products.
  void set_system(const ContinuousLti<Nx, Nu, Ny>& sys) {
    // The set-up is on plain fixed-size arrays (math/detail/small_dense.hpp), the same
    // operations in the same order as the Eigen expressions they replace: the planner builds its
    // axes in every translation unit that includes it (header-only mode), and the Eigen
    // products, LLT and inverse here cost about 3 s of g++ time per unit.
    namespace dense = detail::dense;
    using dense::SmallMat;
    const DiscreteLti<Nx, Nu, Ny> d = discretize_zoh(sys, params_.dt);
    const SmallMat<Nx, Nx> a = dense::small_from<Nx, Nx>(d.a);
    const SmallMat<Nx, Nu> b = dense::small_from<Nx, Nu>(d.b);
    const SmallMat<Nu, Nx> bt = dense::small_transpose(b);
    const SmallMat<Nx, Ny> cq = dense::small_transpose(dense::small_from<Ny, Nx>(d.c)) *
                                dense::small_from<Ny, Ny>(params_.q);  // C'Q
    const SmallMat<Nu, Nu> rm = dense::small_from<Nu, Nu>(params_.r);
    Eigen::Matrix<double, Nx, Nx> q_state;
    dense::small_to(cq * dense::small_from<Ny, Nx>(d.c), q_state);
    const DareResult<Nx> res = solve_dare<Nx, Nu>(d.a, d.b, q_state, params_.r, params_.dare);
    if (!res.ok()) {
      throw std::invalid_argument(std::string("PreviewController: Riccati equation: ") +
                                  res.message);
    }
    const SmallMat<Nx, Nx> p = dense::small_from<Nx, Nx>(res.p);
    const SmallMat<Nu, Nx> btp = bt * p;
    SmallMat<Nu, Nu> s_chol;  // S = R + B'PB > 0 for R > 0 and P >= 0 (solve_dare checked both)
    if (!dense::small_cholesky(rm + btp * b, s_chol)) {
      throw std::invalid_argument("PreviewController: R + B'PB is not positive definite");
    }
    const SmallMat<Nu, Nx> k = dense::small_cholesky_solve(s_chol, btp * a);
    const SmallMat<Nx, Nx> ac_t = dense::small_transpose(a - b * k);
    // F_i = S^-1 B' (A_c')^(i-1) C'Q, computed as F_i = H_i C'Q with the Nu x Nx row recursion
    // H_1 = S^-1 B', H_{i+1} = H_i A_c' (the same products as X_{i+1} = A_c' X_i, associated the
    // other way). It is a chain of N dependent steps: written on plain arrays so that H stays in
    // registers (Eigen's aliasing-safe x = A x went through the stack on every step, which made
    // this loop ~80 cycles per step, most of the planner's construction).
    SmallMat<Nu, Nx> h = dense::small_cholesky_solve(s_chol, bt);
    const int n = params_.horizon;
    double* f = f_.data();  // column-major Nu x (Ny N): F_i(r, c) at ((i - 1) Ny + c) Nu + r
    const int last = params_.terminal ? n - 1 : n;
    for (int i = 0; i < last; ++i) {
      for (int r = 0; r < Nu; ++r) {
        for (int c = 0; c < Ny; ++c) {
          double acc = 0.0;
          for (int j = 0; j < Nx; ++j)
            acc += h.v[r][j] * cq.v[j][c];
          f[(i * Ny + c) * Nu + r] = acc;
        }
      }
      h = h * ac_t;
    }
    if (params_.terminal) {
      // F_N = S^-1 B' (A_c')^(N-1) (I - A_c')^-1 C'Q: (A_c')^(N-1) commutes with (I - A_c')^-1.
      const SmallMat<Nx, Nx> tail = dense::small_inverse(dense::small_identity<Nx>() - ac_t);
      const SmallMat<Nu, Ny> fn = (h * tail) * cq;
      for (int r = 0; r < Nu; ++r)
        for (int c = 0; c < Ny; ++c)
          f[((n - 1) * Ny + c) * Nu + r] = fn.v[r][c];
    }
    sys_ = d;
    dense::small_to(k, k_);
    dare_ = res;
    dense::small_to(dense::small_transpose(ac_t), closed_loop_);
  }

  /// u[k] = -K x[k] + sum_{i=1..N} F_i y_ref[k+i] (eq. 5); refs.col(i-1) = y_ref[k+i], at least
  /// horizon() columns. noexcept, no allocation for a Matrix or contiguous block argument.
  Input control(const State& x, const Eigen::Ref<const References>& refs) const noexcept {
    Input u = -k_ * x;
    for (int i = 0; i < params_.horizon; ++i) {
      u.noalias() += f_.template middleCols<Ny>(i * Ny) * refs.col(i);
    }
    return u;
  }

  const FeedbackGain& feedback_gain() const noexcept { return k_; }
  /// F_i, i = 1..horizon().
  PreviewGain preview_gain(int i) const noexcept {
    return f_.template middleCols<Ny>((i - 1) * Ny);
  }
  /// All preview gains side by side: [F_1 F_2 ... F_N] (Nu x Ny N).
  const Eigen::Matrix<double, Nu, Eigen::Dynamic>& preview_gains() const noexcept { return f_; }
  /// Closed-loop matrix A - B K of the discretized system.
  const Eigen::Matrix<double, Nx, Nx>& closed_loop() const noexcept { return closed_loop_; }
  const DiscreteLti<Nx, Nu, Ny>& system() const noexcept { return sys_; }
  const DareResult<Nx>& riccati() const noexcept { return dare_; }
  const Params& params() const noexcept { return params_; }
  int horizon() const noexcept { return params_.horizon; }

 private:
  Params params_;
  DiscreteLti<Nx, Nu, Ny> sys_;
  FeedbackGain k_;
  Eigen::Matrix<double, Nu, Eigen::Dynamic> f_;
  Eigen::Matrix<double, Nx, Nx> closed_loop_;
  DareResult<Nx> dare_;
};

}  // namespace mcpc
