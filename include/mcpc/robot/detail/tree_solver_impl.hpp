// Tree-sparse L^T D L factorization with a low-rank (Woodbury) term (see the header).
#pragma once
#include "mcpc/robot/tree_solver.hpp"

#include "mcpc/config/simd.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace mcpc::robot {

MCPC_INLINE TreeLowRankSolver::TreeLowRankSolver(const std::vector<int>& parent, int max_rank,
                                                 bool simd)
    : n_(static_cast<int>(parent.size())),
      depth_(parent.size()),
      off_(parent.size() + 1, 0),
      vb_(static_cast<Eigen::Index>(parent.size()), std::max(0, max_rank) + 1),
      c_(std::max(0, max_rank), std::max(0, max_rank)),
      cv_(std::max(0, max_rank)),
      r_(static_cast<Eigen::Index>(parent.size())),
      dinv_(static_cast<Eigen::Index>(parent.size())),
      ux_(std::max(0, max_rank)),
      simd_(simd && mcpc::detail::cpu_has_avx2_fma()) {
  for (int i = 0; i < n_; ++i) {
    const int p = parent[static_cast<std::size_t>(i)];
    if (p < -1 || p >= i) {
      throw std::invalid_argument("TreeLowRankSolver: parent " + std::to_string(p) +
                                  " of variable " + std::to_string(i) + " is not in [-1, i)");
    }
    const auto k = static_cast<std::size_t>(i);
    depth_[k] = p < 0 ? 1 : depth_[static_cast<std::size_t>(p)] + 1;
    off_[k + 1] = off_[k] + depth_[k];
  }
  // Row i: its ancestors from the root down, then i (so that an ancestor's row is a prefix).
  col_.resize(static_cast<std::size_t>(nonzeros()));
  for (int i = 0; i < n_; ++i) {
    int pos = off_[static_cast<std::size_t>(i) + 1];
    for (int j = i; j >= 0; j = parent[static_cast<std::size_t>(j)])
      col_[static_cast<std::size_t>(--pos)] = j;
  }
  l_.resize(nonzeros());
  // Column structure of L (the strict lower entries by column, rows in increasing order).
  tptr_.assign(parent.size() + 1, 0);
  for (int k = 0; k < n_; ++k) {
    for (int q = off_[static_cast<std::size_t>(k)]; q + 1 < off_[static_cast<std::size_t>(k) + 1];
         ++q)
      ++tptr_[static_cast<std::size_t>(col_[static_cast<std::size_t>(q)]) + 1];
  }
  for (int j = 0; j < n_; ++j)
    tptr_[static_cast<std::size_t>(j) + 1] += tptr_[static_cast<std::size_t>(j)];
  std::vector<int> next(tptr_.begin(), tptr_.end() - 1);
  trow_.resize(static_cast<std::size_t>(tptr_.back()));
  tpos_.resize(trow_.size());
  for (int k = 0; k < n_; ++k) {
    for (int q = off_[static_cast<std::size_t>(k)]; q + 1 < off_[static_cast<std::size_t>(k) + 1];
         ++q) {
      const auto t = static_cast<std::size_t>(
          next[static_cast<std::size_t>(col_[static_cast<std::size_t>(q)])]++);
      trow_[t] = k;
      tpos_[t] = q;
    }
  }
  // Leaves-first processing order by height (longest path down to a leaf), ties by index: the
  // nodes of one height are independent (no ancestor of each other), so the dependency chains
  // of sqrt and division of parallel limbs overlap instead of running one after the other.
  std::vector<int> height(parent.size(), 0);
  for (int i = n_ - 1; i >= 0; --i) {
    const int p = parent[static_cast<std::size_t>(i)];
    if (p >= 0) {
      height[static_cast<std::size_t>(p)] =
          std::max(height[static_cast<std::size_t>(p)], height[static_cast<std::size_t>(i)] + 1);
    }
  }
  order_.resize(parent.size());
  for (int i = 0; i < n_; ++i)
    order_[static_cast<std::size_t>(i)] = n_ - 1 - i;
  std::stable_sort(order_.begin(), order_.end(), [&height](int x, int y) {
    return height[static_cast<std::size_t>(x)] < height[static_cast<std::size_t>(y)];
  });
  root_chain_ = n_ >= kChain;
  for (int i = 0; i < kChain && root_chain_; ++i)
    root_chain_ = parent[static_cast<std::size_t>(i)] == i - 1;
  for (int k = kChain; k < n_ && root_chain_; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (depth_[i] > kChain && col_[static_cast<std::size_t>(off_[i] + kChain - 1)] == kChain - 1) {
      below_chain_.push_back(k);
    }
  }
}

MCPC_ALWAYS_INLINE bool TreeLowRankSolver::factor() noexcept {
  // From the leaves to the root: finish row k of L, then remove its outer product from the rows
  // of its ancestors. Row k's entries at positions 0..p are the columns of ancestor col_(p)'s
  // row, so each update is one contiguous axpy on a prefix (no fill-in). Plain loops: Eigen's
  // expressions on these 1-16 entry segments cost more in set-up than in arithmetic.
  //
  // When variables 0..5 are a chain from the root (the floating base), every row below them
  // starts with the same six columns: their updates of the base block (sum of r r^T, r the row's
  // first six entries, final once the row is finished) are summed in one pass over those rows
  // when row 5 is reached, which comes after all of them (one outer product per row instead of
  // six short axpys). The pass keeps the lower triangle in twelve two-wide accumulators (pairs
  // of columns 01, 23, 45), which fit the sixteen SSE registers; a 6 x 6 accumulator updated
  // row by row amid the other work lived on the stack, a load and a store per entry and row.
  double* const l = l_.data();
  const int* const off = off_.data();
  const int* const col = col_.data();
  for (const int k : order_) {
    const int o = off[k];
    const int d = off[k + 1] - o;
    double* const row = l + o;
    if (root_chain_ && k == kChain - 1) {
      using V2 = Eigen::Vector2d;
      V2 a0 = V2::Zero(), a1 = V2::Zero(), a2 = V2::Zero(), a3 = V2::Zero(), a4 = V2::Zero(),
         a5 = V2::Zero(), a6 = V2::Zero(), a7 = V2::Zero(), a8 = V2::Zero(), a9 = V2::Zero(),
         a10 = V2::Zero(), a11 = V2::Zero();
      for (const int b : below_chain_) {
        const double* const r = l + off[b];
        const double db = r[off[b + 1] - off[b] - 1];  // D_b, on the diagonal of row b
        const V2 r01 = db * Eigen::Map<const V2>(r), r23 = db * Eigen::Map<const V2>(r + 2),
                 r45 = db * Eigen::Map<const V2>(r + 4);
        a0 += r[0] * r01;
        a1 += r[1] * r01;
        a2 += r[2] * r01;
        a3 += r[2] * r23;
        a4 += r[3] * r01;
        a5 += r[3] * r23;
        a6 += r[4] * r01;
        a7 += r[4] * r23;
        a8 += r[4] * r45;
        a9 += r[5] * r01;
        a10 += r[5] * r23;
        a11 += r[5] * r45;
      }
      // Lower triangle of row p: (p, 0..p) from the pairs (upper halves of a0, a3 and a8 unused).
      const auto sub = [l, off](int p, int q, const V2& a, int n) {
        for (int i = 0; i < n; ++i)
          l[off[p] + q + i] -= a(i);
      };
      sub(0, 0, a0, 1);
      sub(1, 0, a1, 2);
      sub(2, 0, a2, 2);
      sub(2, 2, a3, 1);
      sub(3, 0, a4, 2);
      sub(3, 2, a5, 2);
      sub(4, 0, a6, 2);
      sub(4, 2, a7, 2);
      sub(4, 4, a8, 1);
      sub(5, 0, a9, 2);
      sub(5, 2, a10, 2);
      sub(5, 4, a11, 2);
    }
    // Row k of L is row k of the updated A over D_k (its diagonal, kept in place of L's unit
    // one); without the square root of the L^T L form, whose latency the chain from the
    // leaves to the root paid at every level.
    const double dkk = row[d - 1];
    if (!(dkk > 0.0) || !std::isfinite(dkk)) return false;
    const double inv = 1.0 / dkk;
    dinv_(k) = inv;
    for (int p = 0; p + 1 < d; ++p)
      row[p] *= inv;
    int p0 = 0;
    if (root_chain_ && d > kChain && col[o + kChain - 1] == kChain - 1) p0 = kChain;
    for (int p = p0; p + 1 < d; ++p) {
      double* __restrict const anc = l + off[col[o + p]];  // ancestor at depth p + 1
      const double* __restrict const src = row;
      const double f = dkk * src[p];  // D_k L_kp
      for (int q = 0; q <= p; ++q)
        anc[q] -= f * src[q];
    }
  }
  return true;
}

namespace detail {

#if defined(__GNUC__) || defined(__clang__)
/// Four doubles as one GCC/Clang vector: four lanes in the AVX2 forms, two pairs in the portable
/// ones. Loaded and stored through memcpy (one instruction each; no alignment or aliasing
/// assumption about the rows of the workspaces).
typedef double V4 __attribute__((vector_size(32)));
#endif

/// v := L^-T v for C right-hand sides (v row-major n x ld, columns 0..C-1). L^T is upper
/// triangular with (L^T)_jk = L_kj, k a descendant of j: row j of v is finished from its
/// descendants' rows (column j of L: entries l[pos[t]], t in [ptr[j], ptr[j+1]), read in place
/// instead of copied by column after the factorization, which cost as much as this loop), a
/// gather into C accumulators instead of scattered read-modify-writes into the ancestors. Two sets
/// of accumulators (even and odd entries of the column) halve the chain of dependent subtractions:
/// the base's columns have 29 entries each, and a single chain made this loop latency-bound.
template <int C>
MCPC_ALWAYS_INLINE void tree_solve_lt(const std::vector<int>& order, const double* l,
                                      const int* pos, const int* ptr, const int* row, double* v,
                                      int ld) noexcept {
#if defined(__GNUC__) || defined(__clang__)
  if constexpr (C == 4) {
    // The four right sides of a row as one vector (V4); the loop below left them four scalar
    // chains.
    for (const int j : order) {
      double* const vj = v + static_cast<std::ptrdiff_t>(j) * ld;
      V4 s0, s1 = {0.0, 0.0, 0.0, 0.0}, r0, r1;
      std::memcpy(&s0, vj, sizeof s0);
      int t = ptr[j];
      const int end = ptr[j + 1];
      for (; t + 1 < end; t += 2) {
        std::memcpy(&r0, v + static_cast<std::ptrdiff_t>(row[t]) * ld, sizeof r0);
        std::memcpy(&r1, v + static_cast<std::ptrdiff_t>(row[t + 1]) * ld, sizeof r1);
        s0 -= l[pos[t]] * r0;
        s1 -= l[pos[t + 1]] * r1;
      }
      if (t < end) {
        std::memcpy(&r0, v + static_cast<std::ptrdiff_t>(row[t]) * ld, sizeof r0);
        s0 -= l[pos[t]] * r0;
      }
      s0 = s0 + s1;
      std::memcpy(vj, &s0, sizeof s0);
    }
    return;
  }
#endif
  for (const int j : order) {
    double* const vj = v + static_cast<std::ptrdiff_t>(j) * ld;
    double s[C], s1[C];
    for (int c = 0; c < C; ++c) {
      s[c] = vj[c];
      s1[c] = 0.0;
    }
    int t = ptr[j];
    const int end = ptr[j + 1];
    for (; t + 1 < end; t += 2) {
      const double* const vk = v + static_cast<std::ptrdiff_t>(row[t]) * ld;
      const double* const vk1 = v + static_cast<std::ptrdiff_t>(row[t + 1]) * ld;
      const double f = l[pos[t]], f1 = l[pos[t + 1]];
      for (int c = 0; c < C; ++c) {
        s[c] -= f * vk[c];
        s1[c] -= f1 * vk1[c];
      }
    }
    if (t < end) {
      const double* const vk = v + static_cast<std::ptrdiff_t>(row[t]) * ld;
      const double f = l[pos[t]];
      for (int c = 0; c < C; ++c)
        s[c] -= f * vk[c];
    }
    for (int c = 0; c < C; ++c)
      vj[c] = s[c] + s1[c];
  }
}

}  // namespace detail

MCPC_ALWAYS_INLINE void TreeLowRankSolver::solve_lt(double* v, int ld, int cols) const noexcept {
  const double* const l = l_.data();
  const int* const pos = tpos_.data();
  const int* const ptr = tptr_.data();
  const int* const row = trow_.data();
  switch (cols) {  // one dense task (+ the right side), two, none
    case 4:
      detail::tree_solve_lt<4>(order_, l, pos, ptr, row, v, ld);
      return;
    case 7:
      detail::tree_solve_lt<7>(order_, l, pos, ptr, row, v, ld);
      return;
    case 1:
      detail::tree_solve_lt<1>(order_, l, pos, ptr, row, v, ld);
      return;
    default:
      for (int c = 0; c < cols; ++c)
        detail::tree_solve_lt<1>(order_, l, pos, ptr, row, v + c, ld);
  }
}

MCPC_ALWAYS_INLINE void TreeLowRankSolver::solve_l(double* v) const noexcept {
  // Forward substitution over each row's ancestors, from the root (order_ reversed); two
  // accumulators halve the chain of dependent additions.
  const double* const l = l_.data();
  const int* const off = off_.data();
  const int* const col = col_.data();
  for (auto it = order_.rbegin(); it != order_.rend(); ++it) {
    const int k = *it;
    const int o = off[k];
    const int e = off[k + 1] - 1;  // diagonal
    double s0 = v[k], s1 = 0.0;
    int q = o;
    for (; q + 1 < e; q += 2) {
      s0 -= l[q] * v[col[q]];
      s1 -= l[q + 1] * v[col[q + 1]];
    }
    if (q < e) s0 -= l[q] * v[col[q]];
    v[k] = s0 + s1;
  }
}

MCPC_ALWAYS_INLINE bool TreeLowRankSolver::solve_body(const Eigen::VectorXd& a,
                                                      const Eigen::Ref<const Eigen::MatrixXd>& u,
                                                      const std::vector<char>& fixed,
                                                      const Eigen::VectorXd& b,
                                                      Eigen::VectorXd& x) noexcept {
  const int m = static_cast<int>(u.cols());
  const int ld = static_cast<int>(vb_.cols());
  bool any_fixed = false;
  for (int i = 0; i < n_; ++i)
    any_fixed = any_fixed || fixed[static_cast<std::size_t>(i)] != 0;
  // vb_ = [U_f | r]: U with the fixed rows zeroed, r the right side of the free variables.
  for (int i = 0; i < n_; ++i) {
    double* const vi = vb_.data() + static_cast<std::ptrdiff_t>(i) * ld;
    const bool fi = fixed[static_cast<std::size_t>(i)] != 0;
    for (int c = 0; c < m; ++c)
      vi[c] = fi ? 0.0 : u(i, c);
    vi[m] = b(i);
  }
  if (!any_fixed) {
    l_ = a;
  } else {
    // Known contributions of the fixed variables to the free rows move to the right side:
    // r_f = b_f - A_fx x_x - U_f U_x^T x_x; fixed rows and columns become the identity.
    // (Without dense columns u may have no storage: u.row(i) of a null pointer is undefined.)
    if (m > 0) {
      ux_.head(m).setZero();
      for (int i = 0; i < n_; ++i) {
        if (fixed[static_cast<std::size_t>(i)]) ux_.head(m) += x(i) * u.row(i).transpose();
      }
      for (int i = 0; i < n_; ++i)
        vb_(i, m) -= u.row(i).dot(ux_.head(m));
    }
    for (int k = 0; k < n_; ++k) {
      const int o = off_[static_cast<std::size_t>(k)];
      const int d = depth_[static_cast<std::size_t>(k)];
      const bool fk = fixed[static_cast<std::size_t>(k)] != 0;
      for (int p = 0; p + 1 < d; ++p) {
        const int j = col_[static_cast<std::size_t>(o + p)];
        const bool fj = fixed[static_cast<std::size_t>(j)] != 0;
        if (fj && !fk) vb_(k, m) -= a(o + p) * x(j);
        if (fk && !fj) vb_(j, m) -= a(o + p) * x(k);
        l_(o + p) = fk || fj ? 0.0 : a(o + p);
      }
      l_(o + d - 1) = fk ? 1.0 : a(o + d - 1);
    }
    for (int i = 0; i < n_; ++i) {
      if (fixed[static_cast<std::size_t>(i)]) vb_(i, m) = x(i);
    }
  }
  if (!factor()) return false;
  solve_lt(vb_.data(), ld, m + 1);  // W' = L^-T U_f and y' = L^-T r together
  if (m > 0) {
    // C = I + W^T W = I + W'^T D^-1 W' (lower) and its Cholesky factor, and W^T y = W'^T D^-1 y'
    // into cv_ (the header: W = D^-1/2 W', y = D^-1/2 y'); each
    // entry summed in a register (a sum into c_ would chain through memory).
    bool done = false;
#if defined(__GNUC__) || defined(__clang__)
    if (m == 3 && ld == 4) {
      // One dense task (the CoM): one pass over the rows [w0 w1 w2 y], three vector sums of
      // row * row_j (j = 0, 1, 2) hold every entry, in place of nine strided dot products.
      using detail::V4;
      V4 acc[3] = {{0.0, 0.0, 0.0, 0.0}, {0.0, 0.0, 0.0, 0.0}, {0.0, 0.0, 0.0, 0.0}};
      const double* wk = vb_.data();
      const double* const dinv = dinv_.data();
      for (int k = 0; k < n_; ++k, wk += 4) {
        V4 row;
        std::memcpy(&row, wk, sizeof row);
        const double dk = dinv[k];
        acc[0] += row * (wk[0] * dk);
        acc[1] += row * (wk[1] * dk);
        acc[2] += row * (wk[2] * dk);
      }
      for (int j = 0; j < 3; ++j) {
        for (int i = j; i < 3; ++i)
          c_(i, j) = (i == j ? 1.0 : 0.0) + acc[j][i];
        cv_(j) = acc[j][3];
      }
      done = true;
    }
#endif
    for (int i = 0; i <= m && !done; ++i) {
      for (int j = 0; j <= std::min(i, m - 1); ++j) {
        const double* wk = vb_.data();
        double t0 = 0.0, t1 = 0.0;
        int k = 0;
        for (; k + 1 < n_; k += 2, wk += 2 * ld) {
          t0 += wk[i] * wk[j] * dinv_(k);
          t1 += wk[ld + i] * wk[ld + j] * dinv_(k + 1);
        }
        if (k < n_) t0 += wk[i] * wk[j] * dinv_(k);
        if (i < m) {
          c_(i, j) = (i == j ? 1.0 : 0.0) + t0 + t1;
        } else {
          cv_(j) = t0 + t1;
        }
      }
    }
    for (int j = 0; j < m; ++j) {
      double d = c_(j, j);
      for (int q = 0; q < j; ++q)
        d -= c_(j, q) * c_(j, q);
      if (!(d > 0.0) || !std::isfinite(d)) return false;
      c_(j, j) = std::sqrt(d);
      for (int i = j + 1; i < m; ++i) {
        double t = c_(i, j);
        for (int q = 0; q < j; ++q)
          t -= c_(i, q) * c_(j, q);
        c_(i, j) = t / c_(j, j);
      }
    }
  }
  // z = y - W c with c = C^-1 W^T y, and x = L_c^-1 z; in terms of W' and y', z = D^-1/2 z' with
  // z' = y' - W' c, and x = L^-1 D^-1 z' (the D^-1 weights below). Where C is ill-conditioned
  // (condition number 1e9 and more where A is weak: damping 1e-9 under CoM weights 10) c is
  // inaccurate, and this plain Woodbury form has a backward error of 1e-9; one step of iterative
  // refinement of C c = W^T y, with the residual W^T y - C c = W^T z - c formed through z, and the
  // correction e = C^-1 (c - W^T z) applied as z += W e, brings it back to the dense Cholesky's.
  double* const z = r_.data();
  for (int k = 0; k < n_; ++k)
    z[k] = vb_(k, m);
  if (m > 0) {
    const double* const w = vb_.data();  // W in columns 0..m-1 (row stride ld)
    double* const c = cv_.data();
    double* const e = ux_.data();
    const auto c_solve = [this, m](double* v) {  // v := C^-1 v
      for (int i = 0; i < m; ++i) {
        double t = v[i];
        for (int j = 0; j < i; ++j)
          t -= c_(i, j) * v[j];
        v[i] = t / c_(i, i);
      }
      for (int i = m - 1; i >= 0; --i) {
        double t = v[i];
        for (int j = i + 1; j < m; ++j)
          t -= c_(j, i) * v[j];
        v[i] = t / c_(i, i);
      }
    };
    const auto z_add_w = [this, w, z, ld, m](const double* v, double sign) {  // z += sign W v
      for (int k = 0; k < n_; ++k) {
        double t = 0.0;
        for (int q = 0; q < m; ++q)
          t += w[k * ld + q] * v[q];
        z[k] += sign * t;
      }
    };
    c_solve(c);  // c = W^T y on entry
    if (m == 3) {
      // One dense task (the CoM): the same two passes with the rank known, the sums in
      // registers and W^T z in two interleaved sets (even and odd rows), since one set made a
      // chain of n dependent multiply-adds per entry.
      const double c0 = c[0], c1 = c[1], c2 = c[2];
      double ea0 = 0.0, ea1 = 0.0, ea2 = 0.0, eb0 = 0.0, eb1 = 0.0, eb2 = 0.0;
      int k = 0;
      for (; k + 1 < n_; k += 2) {
        const double* const wa = w + static_cast<std::ptrdiff_t>(k) * ld;
        const double* const wb = wa + ld;
        const double za = z[k] - (wa[0] * c0 + wa[1] * c1 + wa[2] * c2);
        const double zb = z[k + 1] - (wb[0] * c0 + wb[1] * c1 + wb[2] * c2);
        z[k] = za;
        z[k + 1] = zb;
        const double sa = za * dinv_(k), sb = zb * dinv_(k + 1);
        ea0 += wa[0] * sa;
        ea1 += wa[1] * sa;
        ea2 += wa[2] * sa;
        eb0 += wb[0] * sb;
        eb1 += wb[1] * sb;
        eb2 += wb[2] * sb;
      }
      if (k < n_) {
        const double* const wa = w + static_cast<std::ptrdiff_t>(k) * ld;
        const double za = z[k] - (wa[0] * c0 + wa[1] * c1 + wa[2] * c2);
        z[k] = za;
        const double sa = za * dinv_(k);
        ea0 += wa[0] * sa;
        ea1 += wa[1] * sa;
        ea2 += wa[2] * sa;
      }
      e[0] = c0 - (ea0 + eb0);
      e[1] = c1 - (ea1 + eb1);
      e[2] = c2 - (ea2 + eb2);
      c_solve(e);
      const double e0 = e[0], e1 = e[1], e2 = e[2];
      for (k = 0; k < n_; ++k) {
        const double* const wk = w + static_cast<std::ptrdiff_t>(k) * ld;
        z[k] += wk[0] * e0 + wk[1] * e1 + wk[2] * e2;
      }
    } else {
      // z -= W c and e = W^T z, in one pass over the rows.
      for (int q = 0; q < m; ++q)
        e[q] = 0.0;
      for (int k = 0; k < n_; ++k) {
        const double* const wk = w + static_cast<std::ptrdiff_t>(k) * ld;
        double t = 0.0;
        for (int q = 0; q < m; ++q)
          t += wk[q] * c[q];
        z[k] -= t;
        const double sk = z[k] * dinv_(k);
        for (int q = 0; q < m; ++q)
          e[q] += wk[q] * sk;
      }
      for (int q = 0; q < m; ++q)
        e[q] = c[q] - e[q];
      c_solve(e);
      z_add_w(e, 1.0);
    }
  }
  for (int k = 0; k < n_; ++k)
    z[k] *= dinv_(k);
  solve_l(z);
  x = r_;
  return x.allFinite();
}

MCPC_INLINE bool TreeLowRankSolver::solve(const Eigen::VectorXd& a,
                                          const Eigen::Ref<const Eigen::MatrixXd>& u,
                                          const std::vector<char>& fixed, const Eigen::VectorXd& b,
                                          Eigen::VectorXd& x) noexcept {
  return simd_ ? solve_avx2(a, u, fixed, b, x) : solve_body(a, u, fixed, b, x);
}

MCPC_TARGET_AVX2 MCPC_INLINE bool TreeLowRankSolver::solve_avx2(
    const Eigen::VectorXd& a, const Eigen::Ref<const Eigen::MatrixXd>& u,
    const std::vector<char>& fixed, const Eigen::VectorXd& b, Eigen::VectorXd& x) noexcept {
  return solve_body(a, u, fixed, b, x);
}

}  // namespace mcpc::robot
