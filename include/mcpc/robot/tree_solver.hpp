// Solver of the whole-body IK's normal equations (A + U U^T) x = b, exploiting their structure:
// A is symmetric positive definite with the sparsity of a kinematic tree (A_ij != 0 only when
// variable j is an ancestor of variable i or i itself, like a joint-space mass matrix: the limb
// tasks couple only the joints of one chain and the base), and U U^T (U n x m, m small) holds the
// dense tasks (CoM, angular momentum: rank 3 each).
//
// A = L^T D L (L unit lower triangular, D diagonal) is factored from the leaves to the root
// (Featherstone's LTL factorization, here without square roots: their latency was paid at every
// level of the chain from the leaves to the root), which creates no fill-in: L has A's pattern,
// 341 entries for the 35-DoF humanoid instead of the 630 of a dense triangle, and a quarter of
// the dense Cholesky's flops. The dense part enters through the Woodbury identity in its
// symmetric form: with L_c = D^1/2 L (the L^T L factor) and W = L_c^-T U = D^-1/2 W',
// W' = L^-T U,
//   (A + U U^T)^-1 = L_c^-1 (I + W W^T)^-1 L_c^-T,  (I + W W^T)^-1 = I - W C^-1 W^T,
//   C = I + W^T W = I + W'^T D^-1 W',
// i.e. unit triangular solves with m + 1 right sides, one more, the D^-1 weights in the m x m
// products, and an m x m Cholesky of C.
// Where A is weak but U U^T strong (the IK's damping 1e-9 where no limb task acts, under CoM
// weights 10) C has a condition number of 1e9 and more, and the plain Woodbury form has a
// backward error of 1e-9. One step of iterative refinement of C c = W^T y, with the residual
// W^T z - c formed through z = y - W c, brings it back to the dense Cholesky's (about 1e-16);
// it costs two products with W and two m x m solves.
//
// Variables can be held fixed at given values (the IK's joints at their bounds): their rows and
// columns are replaced by the identity and their known contribution moves to the right side,
// which keeps the tree pattern.
#pragma once

#include "mcpc/config/abi.hpp"
#include "mcpc/config/inline.hpp"

#include <Eigen/Dense>
#include <vector>

namespace mcpc::robot {

class TreeLowRankSolver {
 public:
  TreeLowRankSolver() = default;
  /// parent[i] < i is the parent of variable i, -1 for a root; max_rank >= 0 bounds the number
  /// of columns of U. Allocates every workspace (solve() allocates nothing). Throws
  /// std::invalid_argument when a parent is not in [-1, i). `simd`: solve() in its AVX2 + FMA
  /// form when the CPU has them (false: the portable form, the same rounding on every CPU).
  TreeLowRankSolver(const std::vector<int>& parent, int max_rank, bool simd = true);

  int size() const noexcept { return n_; }
  int max_rank() const noexcept { return static_cast<int>(vb_.cols()) - 1; }
  /// Number of stored entries of A's lower triangle (the compact storage's size).
  int nonzeros() const noexcept { return off_.empty() ? 0 : off_.back(); }
  /// Ancestors of i (and i) counted from the root: row i stores its ancestors in this order.
  int depth(int i) const noexcept { return depth_[static_cast<std::size_t>(i)]; }
  /// Position of A(i, j) in the compact storage; j must be i or an ancestor of i.
  int index(int i, int j) const noexcept {
    return off_[static_cast<std::size_t>(i)] + depth_[static_cast<std::size_t>(j)] - 1;
  }
  int diagonal(int i) const noexcept { return off_[static_cast<std::size_t>(i) + 1] - 1; }
  /// Column (variable) of the compact entry k.
  int column(int k) const noexcept { return col_[static_cast<std::size_t>(k)]; }
  /// Whether j is i or an ancestor of i (i.e. A(i, j) is in the pattern).
  bool in_pattern(int i, int j) const noexcept {
    return j <= i && depth(j) <= depth(i) && column(index(i, j)) == j;
  }

  /// Solves (A + U U^T) x = b for the free variables, with x_i held at its input value where
  /// fixed[i] != 0. `a`: A's lower triangle in the compact storage (nonzeros() entries); `u`:
  /// n x m, m <= max_rank(); `fixed`: n flags. Returns false (x unspecified) when the matrix of
  /// the free variables is not positive definite or a value is not finite.
  bool solve(const Eigen::VectorXd& a, const Eigen::Ref<const Eigen::MatrixXd>& u,
             const std::vector<char>& fixed, const Eigen::VectorXd& b, Eigen::VectorXd& x) noexcept;

 private:
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  /// In place: l = L (strict lower part) and D (diagonal) with A = L^T D L (lower triangle of A on
  /// input); false if not positive definite.
  bool factor() noexcept;
  /// v := L^-T v for `cols` columns of the row-major v (leading dimension ld); v := L^-1 v (L
  /// unit).
  void solve_lt(double* v, int ld, int cols) const noexcept;
  void solve_l(double* v) const noexcept;
  // solve()'s body, inlined (with the three above) into its portable and AVX2 + FMA forms.
  bool solve_body(const Eigen::VectorXd& a, const Eigen::Ref<const Eigen::MatrixXd>& u,
                  const std::vector<char>& fixed, const Eigen::VectorXd& b,
                  Eigen::VectorXd& x) noexcept;
  bool solve_avx2(const Eigen::VectorXd& a, const Eigen::Ref<const Eigen::MatrixXd>& u,
                  const std::vector<char>& fixed, const Eigen::VectorXd& b,
                  Eigen::VectorXd& x) noexcept;
  static constexpr int kChain = 6;  // size of the root chain handled as one block (the base)
  int n_ = 0;
  bool root_chain_ = false;  // variables 0..kChain-1 are a chain from a root
  std::vector<int>
      below_chain_;  // rows whose first kChain columns are 0..kChain-1 (if root_chain_)
  std::vector<int> depth_, off_, col_;
  std::vector<int> order_;  // leaves-first elimination order (each node after its descendants)
  // Column structure of L's strict lower triangle: column j's entries are t in
  // [tptr_[j], tptr_[j+1]), in row trow_[t], stored at l_(tpos_[t]).
  std::vector<int> tptr_, trow_, tpos_;
  Eigen::VectorXd l_;     // compact L and D (A of the free variables on entry to factor())
  RowMatrix vb_;          // n x (max_rank + 1): [U_f | r], then [W' | y'] = L^-T [U_f | r]
  RowMatrix c_;           // Cholesky factor of I + W^T W (m x m, lower)
  Eigen::VectorXd cv_;    // m: c = C^-1 W^T y
  Eigen::VectorXd r_;     // z' = y' - W' c (refined), then x = L^-1 D^-1 z'
  Eigen::VectorXd dinv_;  // 1 / D_k
  Eigen::VectorXd ux_;    // m: U^T x of the fixed variables, then the correction of c
  bool simd_ = false;     // solve() through solve_avx2 (the CPU has AVX2 and FMA)
};

}  // namespace mcpc::robot

#ifndef MCPC_SEPARATE_COMPILATION
#include "mcpc/robot/detail/tree_solver_impl.hpp"
#endif
