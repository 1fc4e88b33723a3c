// Small fixed-size dense linear algebra on plain arrays for the Riccati solver (math/dare.hpp)
// and the preview gains' set-up (preview/preview_controller.hpp, math/lti.hpp): products, LU and
// Cholesky solves, the inverse, the matrix exponential, the symmetric eigenvalues of the PSD
// test, the closed-loop spectral radius and the singular vectors of the Kalman rank tests.
//
// Written without Eigen's expression templates because the solver is compiled wherever the
// planner is (header-only mode, mcpc::core): a unit with one solve_dare<3, 1> call took 45 s of
// g++ 12 time at -O2 and 1.3 GB with Eigen's EigenSolver, JacobiSVD, SelfAdjointEigenSolver,
// PartialPivLU and LLT (measured on a loaded machine); with these loops it takes 2.1 s and 0.23
// GB, 0.7 s more than a unit with Eigen/Dense alone (docs/performance.md, "Compile time"). They
// are the same algorithms, not approximations:
//
// - small_spectral_radius: exact power-of-2 balancing (Parlett and Reinsch 1969), Householder
//   reduction to Hessenberg form, then the Francis double-shift QR iteration to the real Schur
//   form (the algorithm of Eigen's RealSchur, which EigenSolver runs; LAPACK's dgebal / dgehrd /
//   dhseqr). Every step is an orthogonal similarity, so the eigenvalues are those of a matrix
//   within a small multiple of eps ||A|| of the balanced input (backward stable), and the
//   balancing is exact (powers of 2 change no digit) and keeps ||A|| small for graded matrices,
//   which only makes the result more accurate than EigenSolver's on the unbalanced matrix.
//   A closed form (the roots of the characteristic cubic) was not taken: forming the polynomial's
//   coefficients is not backward stable, and its roots near 1 (the slow closed-loop pair of
//   Table I at 0.9914) would be less accurate than the matrix's own eigenvalue condition allows;
//   a norm bound (||A^k||^(1/k)) converges too slowly to decide rho < 1 at 0.9914.
// - small_left_singular: the one-sided Jacobi SVD (Hestenes 1958) of the rows of W: plane
//   rotations make the rows pairwise orthogonal to working precision, the rotations accumulated
//   are the left singular vectors and the row norms the singular values. It converges
//   quadratically, is backward stable and computes small singular values to high relative
//   accuracy (Demmel and Veselic 1992), at least as accurately as Eigen's two-sided JacobiSVD.
// - small_symmetric_min_eigenvalue: the cyclic Jacobi eigenvalue iteration, backward stable like
//   Eigen's SelfAdjointEigenSolver (tridiagonalization and implicit QL).
// - small_lu / small_cholesky: Gaussian elimination with partial pivoting (Eigen's PartialPivLU)
//   and the Cholesky factorization (Eigen's LLT).
//
// All are noexcept, allocate nothing and never loop forever (iteration caps; a failure to
// converge is reported, as NaN or false).
#pragma once

#include <cmath>
#include <limits>

// In a namespace of its own: the operators below are found by argument-dependent lookup on
// SmallMat only, and a `using namespace detail` elsewhere does not make them candidates for
// every other expression.
namespace mcpc::detail::dense {

/// A fixed-size R x C matrix of doubles, row-major: m(i, j) = m.v[i][j].
template <int R, int C>
struct SmallMat {
  double v[R][C];
  double& operator()(int i, int j) noexcept { return v[i][j]; }
  double operator()(int i, int j) const noexcept { return v[i][j]; }
};

template <int R, int C, typename EigenMatrix>
SmallMat<R, C> small_from(const EigenMatrix& m) noexcept {
  SmallMat<R, C> out;
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j)
      out.v[i][j] = m(i, j);
  return out;
}

/// Writes x into the Eigen matrix m (m(i, j) = x(i, j)); m has the size of x.
template <int R, int C, typename EigenMatrix>
void small_to(const SmallMat<R, C>& x, EigenMatrix& m) noexcept {
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j)
      m(i, j) = x.v[i][j];
}

template <int N>
SmallMat<N, N> small_identity() noexcept {
  SmallMat<N, N> out;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      out.v[i][j] = i == j ? 1.0 : 0.0;
  return out;
}

template <int R, int K, int C>
SmallMat<R, C> operator*(const SmallMat<R, K>& x, const SmallMat<K, C>& y) noexcept {
  SmallMat<R, C> out;
  for (int i = 0; i < R; ++i) {
    for (int j = 0; j < C; ++j) {
      double s = 0.0;
      for (int k = 0; k < K; ++k)
        s += x.v[i][k] * y.v[k][j];
      out.v[i][j] = s;
    }
  }
  return out;
}

template <int R, int C>
SmallMat<R, C> operator+(const SmallMat<R, C>& x, const SmallMat<R, C>& y) noexcept {
  SmallMat<R, C> out;
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j)
      out.v[i][j] = x.v[i][j] + y.v[i][j];
  return out;
}

template <int R, int C>
SmallMat<R, C> operator-(const SmallMat<R, C>& x, const SmallMat<R, C>& y) noexcept {
  SmallMat<R, C> out;
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j)
      out.v[i][j] = x.v[i][j] - y.v[i][j];
  return out;
}

template <int R, int C>
SmallMat<C, R> small_transpose(const SmallMat<R, C>& x) noexcept {
  SmallMat<C, R> out;
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j)
      out.v[j][i] = x.v[i][j];
  return out;
}

/// (X + X') / 2.
template <int N>
SmallMat<N, N> small_symmetric_part(const SmallMat<N, N>& x) noexcept {
  SmallMat<N, N> out;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      out.v[i][j] = 0.5 * (x.v[i][j] + x.v[j][i]);
  return out;
}

/// Frobenius norm sqrt(sum x_ij^2), unscaled like Eigen's norm() (inf when the sum overflows).
template <int R, int C>
double small_norm(const SmallMat<R, C>& x) noexcept {
  double s = 0.0;
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j)
      s += x.v[i][j] * x.v[i][j];
  return std::sqrt(s);
}

template <int R, int C>
bool small_all_finite(const SmallMat<R, C>& x) noexcept {
  for (int i = 0; i < R; ++i)
    for (int j = 0; j < C; ++j)
      if (!std::isfinite(x.v[i][j])) return false;
  return true;
}

/// Matrix exponential by scaling and squaring with 20 Taylor terms: the algorithm and the order
/// of operations of mcpc::matrix_exp (math/lti.hpp), on plain arrays.
template <int N>
SmallMat<N, N> small_expm(const SmallMat<N, N>& m) noexcept {
  double norm = 0.0;  // infinity norm (largest absolute row sum)
  for (int i = 0; i < N; ++i) {
    double row = 0.0;
    for (int j = 0; j < N; ++j)
      row += std::abs(m.v[i][j]);
    norm = i == 0 ? row : std::fmax(norm, row);
  }
  int squarings = 0;
  if (norm > 0.5) squarings = static_cast<int>(std::ceil(std::log2(norm / 0.5)));
  const double scale = std::ldexp(1.0, squarings);
  SmallMat<N, N> a;
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      a.v[i][j] = m.v[i][j] / scale;
  SmallMat<N, N> result = small_identity<N>();
  SmallMat<N, N> term = result;
  for (int k = 1; k <= 20; ++k) {
    term = term * a;
    for (int i = 0; i < N; ++i) {
      for (int j = 0; j < N; ++j) {
        term.v[i][j] /= static_cast<double>(k);
        result.v[i][j] += term.v[i][j];
      }
    }
  }
  for (int i = 0; i < squarings; ++i)
    result = result * result;
  return result;
}

/// Spectral radius max |lambda_i| of the n x n matrix in h (row-major, h[i][j] = A(i, j)), which
/// is overwritten. NaN when an entry is not finite or the QR iteration does not converge in
/// 40 n steps (Eigen's limit).
template <int N>
double small_spectral_radius(double (&h)[N][N]) noexcept {
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  double amax = 0.0;
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) {
      if (!std::isfinite(h[i][j])) return kNaN;
      amax = std::fmax(amax, std::abs(h[i][j]));
    }
  }
  if (amax == 0.0) return 0.0;
  // Scale by a power of 2 (exact) to a largest entry in [0.5, 1): no product below overflows,
  // and an entry that underflows is below eps ||A|| by hundreds of orders. The radius is scaled
  // back at the end (inf if it is beyond the double range).
  int exponent = 0;
  std::frexp(amax, &exponent);
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      h[i][j] = std::ldexp(h[i][j], -exponent);
  // Balancing: D^-1 A D with D a diagonal of powers of 2 chosen so that row i and column i have
  // about the same 1-norm (off the diagonal). A similarity: the eigenvalues do not change, and
  // rounding none either (multiplying by a power of 2 is exact unless it under- or overflows,
  // which the factor bounds below rule out for entries in double range).
  for (int sweep = 0; sweep < 64; ++sweep) {
    bool changed = false;
    for (int i = 0; i < N; ++i) {
      double c = 0.0, r = 0.0;
      for (int j = 0; j < N; ++j) {
        if (j == i) continue;
        c += std::abs(h[j][i]);
        r += std::abs(h[i][j]);
      }
      if (!(c > 0.0) || !(r > 0.0) || !std::isfinite(c + r)) continue;
      const double s = c + r;
      double f = 1.0;
      while (c < 0.5 * r && f < 0x1p200) {
        c *= 4.0;
        f *= 2.0;
      }
      while (c >= 2.0 * r && f > 0x1p-200) {
        c *= 0.25;
        f *= 0.5;
      }
      if ((c + r) / f < 0.95 * s) {  // column i times f, row i divided by f
        changed = true;
        for (int j = 0; j < N; ++j) {
          h[i][j] /= f;
          h[j][i] *= f;
        }
      }
    }
    if (!changed) break;
  }
  // Householder reduction to upper Hessenberg form: Q' A Q with Q = H_0 ... H_{N-3}.
  for (int k = 0; k + 2 < N; ++k) {
    double scale = 0.0;
    for (int i = k + 1; i < N; ++i)
      scale += std::abs(h[i][k]);
    if (scale == 0.0) continue;
    double v[N] = {};
    double norm2 = 0.0;
    for (int i = k + 1; i < N; ++i) {
      v[i] = h[i][k] / scale;
      norm2 += v[i] * v[i];
    }
    const double alpha = v[k + 1] >= 0.0 ? -std::sqrt(norm2) : std::sqrt(norm2);
    v[k + 1] -= alpha;  // H = I - beta v v', beta = 2 / v'v, maps column k to alpha e_{k+1}
    double vv = 0.0;
    for (int i = k + 1; i < N; ++i)
      vv += v[i] * v[i];
    if (!(vv > 0.0)) continue;
    const double beta = 2.0 / vv;
    for (int j = 0; j < N; ++j) {  // rows k+1 .. N-1 from the left
      double d = 0.0;
      for (int i = k + 1; i < N; ++i)
        d += v[i] * h[i][j];
      d *= beta;
      for (int i = k + 1; i < N; ++i)
        h[i][j] -= d * v[i];
    }
    for (int i = 0; i < N; ++i) {  // columns k+1 .. N-1 from the right
      double d = 0.0;
      for (int j = k + 1; j < N; ++j)
        d += h[i][j] * v[j];
      d *= beta;
      for (int j = k + 1; j < N; ++j)
        h[i][j] -= d * v[j];
    }
    for (int i = k + 2; i < N; ++i)
      h[i][k] = 0.0;  // zero by construction; drop the rounding
  }
  double anorm = 0.0;  // for the deflation test of a zero diagonal pair
  for (int i = 0; i < N; ++i)
    for (int j = (i > 0 ? i - 1 : 0); j < N; ++j)
      anorm += std::abs(h[i][j]);
  // Francis double-shift QR on the active window lo .. hi. Only the eigenvalues are wanted, so
  // the transformations are applied inside the window only: the eigenvalues of a block upper
  // triangular matrix are those of its diagonal blocks.
  double rho = 0.0;
  int hi = N - 1;
  int iter = 0;
  int total = 0;
  while (hi >= 0) {
    int lo = hi;
    while (lo > 0) {  // a negligible subdiagonal entry splits the window
      double s = std::abs(h[lo - 1][lo - 1]) + std::abs(h[lo][lo]);
      if (s == 0.0) s = anorm;
      if (std::abs(h[lo][lo - 1]) <= kEps * s) {
        h[lo][lo - 1] = 0.0;
        break;
      }
      --lo;
    }
    if (lo == hi) {  // a 1 x 1 block: a real eigenvalue
      rho = std::fmax(rho, std::abs(h[hi][hi]));
      hi -= 1;
      iter = 0;
      continue;
    }
    if (lo == hi - 1) {  // a 2 x 2 block: a real pair or a complex conjugate pair
      const double a = h[hi - 1][hi - 1], b = h[hi - 1][hi], c = h[hi][hi - 1], d = h[hi][hi];
      const double p = 0.5 * (a - d);
      const double disc = p * p + b * c;
      if (disc >= 0.0) {
        // lambda = d + p +- sqrt(disc); the larger |.| without cancellation, the other from
        // the product lambda_1 lambda_2 = a d - b c.
        const double z = p + std::copysign(std::sqrt(disc), p);
        const double l1 = d + z;
        const double l2 = z != 0.0 ? d - b * c / z : d;
        rho = std::fmax(rho, std::fmax(std::abs(l1), std::abs(l2)));
      } else {
        rho = std::fmax(rho, std::hypot(0.5 * (a + d), std::sqrt(-disc)));
      }
      hi -= 2;
      iter = 0;
      continue;
    }
    // Windows of 3 or more rows exist only for N >= 3 (the branch would index out of bounds
    // below, unreachably, for N < 3).
    if constexpr (N >= 3) {
      if (++total > 40 * N) return kNaN;
      ++iter;
      // Shifts: the eigenvalues of the trailing 2 x 2 block (as its trace and determinant), or
      // an exceptional shift after 10 and 20 steps without a deflation (EISPACK's hqr).
      double tr = h[hi - 1][hi - 1] + h[hi][hi];
      double det = h[hi - 1][hi - 1] * h[hi][hi] - h[hi - 1][hi] * h[hi][hi - 1];
      if (iter == 10 || iter == 20) {
        const double s = std::abs(h[hi][hi - 1]) + std::abs(h[hi - 1][hi - 2]);
        tr = 1.5 * s;
        det = s * s;
      }
      // First column of (H - s1 I)(H - s2 I), nonzero in its first three entries only.
      double x = h[lo][lo] * h[lo][lo] + h[lo][lo + 1] * h[lo + 1][lo] - tr * h[lo][lo] + det;
      double y = h[lo + 1][lo] * (h[lo][lo] + h[lo + 1][lo + 1] - tr);
      double z = lo + 2 < N ? h[lo + 1][lo] * h[lo + 2][lo + 1] : 0.0;  // lo + 2 <= hi here
      // Chase the bulge down the window with 3-element Householder reflectors (2-element at the
      // end).
      for (int k = lo; k <= hi - 1; ++k) {
        const int len = k < hi - 1 ? 3 : 2;
        const double scale = std::abs(x) + std::abs(y) + (len == 3 ? std::abs(z) : 0.0);
        if (scale > 0.0) {
          double u[3] = {x / scale, y / scale, len == 3 ? z / scale : 0.0};
          const double norm = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
          const double alpha = u[0] >= 0.0 ? -norm : norm;
          u[0] -= alpha;
          const double uu = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
          const double beta = 2.0 / uu;
          const int first_col = k > lo ? k - 1 : lo;
          for (int j = first_col; j <= hi; ++j) {  // rows k .. k+len-1 from the left
            double d = 0.0;
            for (int i = 0; i < len; ++i)
              d += u[i] * h[k + i][j];
            d *= beta;
            for (int i = 0; i < len; ++i)
              h[k + i][j] -= d * u[i];
          }
          const int last_row = k + 3 < hi ? k + 3 : hi;
          for (int i = lo; i <= last_row; ++i) {  // columns k .. k+len-1 from the right
            double d = 0.0;
            for (int j = 0; j < len; ++j)
              d += h[i][k + j] * u[j];
            d *= beta;
            for (int j = 0; j < len; ++j)
              h[i][k + j] -= d * u[j];
          }
          if (k > lo) {  // the bulge left column k-1: zero below the subdiagonal
            h[k + 1][k - 1] = 0.0;
            if (len == 3 && k + 2 < N) h[k + 2][k - 1] = 0.0;  // k + 2 <= hi when len == 3
          }
        }
        if (k < hi - 1) {
          x = h[k + 1][k];
          y = h[k + 2][k];
          z = k + 3 <= hi ? h[k + 3][k] : 0.0;
        }
      }
    } else {
      return kNaN;
    }
  }
  return std::ldexp(rho, exponent);
}

/// One-sided Jacobi SVD of the N x L matrix W (row-major, overwritten with U' W_in, up to a
/// power-of-2 scale): W_in = U diag(sigma) Y' with U orthogonal (u[i][k] = U(i, k), column k for
/// sigma[k]); sigma is not sorted. Returns false when an entry is not finite or 60 sweeps did not
/// converge.
template <int N, int L>
bool small_left_singular(double (&w)[N][L], double (&u)[N][N], double (&sigma)[N]) noexcept {
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  double amax = 0.0;
  for (int i = 0; i < N; ++i) {
    for (int k = 0; k < L; ++k) {
      if (!std::isfinite(w[i][k])) return false;
      amax = std::fmax(amax, std::abs(w[i][k]));
    }
    for (int k = 0; k < N; ++k)
      u[i][k] = i == k ? 1.0 : 0.0;
  }
  // Largest entry scaled into [0.5, 1) by a power of 2 (exact): the sums of squares below
  // cannot overflow. The singular values are scaled back at the end.
  int exponent = 0;
  if (amax > 0.0) std::frexp(amax, &exponent);
  for (int i = 0; i < N; ++i)
    for (int k = 0; k < L; ++k)
      w[i][k] = std::ldexp(w[i][k], -exponent);
  bool converged = false;
  for (int sweep = 0; sweep < 60 && !converged; ++sweep) {
    converged = true;
    for (int i = 0; i + 1 < N; ++i) {
      for (int j = i + 1; j < N; ++j) {
        double alpha = 0.0, beta = 0.0, gamma = 0.0;
        for (int k = 0; k < L; ++k) {
          alpha += w[i][k] * w[i][k];
          beta += w[j][k] * w[j][k];
          gamma += w[i][k] * w[j][k];
        }
        // Rows i and j are orthogonal to working precision: no rotation.
        if (!(std::abs(gamma) > kEps * std::sqrt(alpha) * std::sqrt(beta))) continue;
        converged = false;
        // The rotation [c -s; s c] on rows (i, j) that makes them orthogonal: t = s / c is the
        // smaller root of t^2 + 2 zeta t - 1 = 0.
        const double zeta = (beta - alpha) / (2.0 * gamma);
        const double t = std::copysign(1.0, zeta) / (std::abs(zeta) + std::hypot(1.0, zeta));
        const double c = 1.0 / std::hypot(1.0, t);
        const double s = c * t;
        for (int k = 0; k < L; ++k) {
          const double wi = w[i][k], wj = w[j][k];
          w[i][k] = c * wi - s * wj;
          w[j][k] = s * wi + c * wj;
        }
        for (int k = 0; k < N; ++k) {  // U <- U [c s; -s c]: W_in = U W stays true
          const double ui = u[k][i], uj = u[k][j];
          u[k][i] = c * ui - s * uj;
          u[k][j] = s * ui + c * uj;
        }
      }
    }
  }
  if (!converged) return false;
  for (int i = 0; i < N; ++i) {
    double n2 = 0.0;
    for (int k = 0; k < L; ++k)
      n2 += w[i][k] * w[i][k];
    sigma[i] = std::ldexp(std::sqrt(n2), exponent);
  }
  return true;
}

/// LU factorization with partial (row) pivoting of the N x N matrix in a (overwritten with the
/// unit lower factor below the diagonal and the upper factor on and above it; perm[i] is the
/// original row of row i), the algorithm of Eigen's PartialPivLU. A zero pivot is kept: the
/// solve then divides by it and gives inf or NaN, which the callers test for.
template <int N>
void small_lu(double (&a)[N][N], int (&perm)[N]) noexcept {
  for (int i = 0; i < N; ++i)
    perm[i] = i;
  for (int k = 0; k < N; ++k) {
    int p = k;
    for (int i = k + 1; i < N; ++i)
      if (std::abs(a[i][k]) > std::abs(a[p][k])) p = i;
    if (p != k) {
      for (int j = 0; j < N; ++j) {
        const double t = a[k][j];
        a[k][j] = a[p][j];
        a[p][j] = t;
      }
      const int t = perm[k];
      perm[k] = perm[p];
      perm[p] = t;
    }
    if (a[k][k] == 0.0) continue;
    for (int i = k + 1; i < N; ++i) {
      const double l = a[i][k] / a[k][k];
      a[i][k] = l;
      for (int j = k + 1; j < N; ++j)
        a[i][j] -= l * a[k][j];
    }
  }
}

/// Solves A X = B for the K columns of b (overwritten with X), A factored by small_lu.
template <int N, int K>
void small_lu_solve(const double (&lu)[N][N], const int (&perm)[N], double (&b)[N][K]) noexcept {
  double x[N][K];
  for (int i = 0; i < N; ++i)
    for (int c = 0; c < K; ++c)
      x[i][c] = b[perm[i]][c];
  for (int i = 1; i < N; ++i)  // L y = P b
    for (int j = 0; j < i; ++j)
      for (int c = 0; c < K; ++c)
        x[i][c] -= lu[i][j] * x[j][c];
  for (int i = N - 1; i >= 0; --i) {  // U x = y
    for (int j = i + 1; j < N; ++j)
      for (int c = 0; c < K; ++c)
        x[i][c] -= lu[i][j] * x[j][c];
    for (int c = 0; c < K; ++c)
      x[i][c] /= lu[i][i];
  }
  for (int i = 0; i < N; ++i)
    for (int c = 0; c < K; ++c)
      b[i][c] = x[i][c];
}

/// X^-1 from small_lu and small_lu_solve on the identity (inf or NaN entries for a singular X).
template <int N>
SmallMat<N, N> small_inverse(SmallMat<N, N> x) noexcept {
  int perm[N];
  SmallMat<N, N> inv = small_identity<N>();
  small_lu<N>(x.v, perm);
  small_lu_solve<N, N>(x.v, perm, inv.v);
  return inv;
}

/// Cholesky factor L (lower, L L' = S) of the symmetric N x N matrix S (lower triangle read).
/// False when a pivot is not positive and finite (S not positive definite).
template <int N>
bool small_cholesky(const SmallMat<N, N>& s, SmallMat<N, N>& l) noexcept {
  for (int j = 0; j < N; ++j) {
    double d = s.v[j][j];
    for (int k = 0; k < j; ++k)
      d -= l.v[j][k] * l.v[j][k];
    if (!(d > 0.0) || !std::isfinite(d)) return false;
    l.v[j][j] = std::sqrt(d);
    for (int i = j + 1; i < N; ++i) {
      double x = s.v[i][j];
      for (int k = 0; k < j; ++k)
        x -= l.v[i][k] * l.v[j][k];
      l.v[i][j] = x / l.v[j][j];
    }
    for (int i = 0; i < j; ++i)
      l.v[i][j] = 0.0;
  }
  return true;
}

/// S^-1 B for S = L L' (small_cholesky).
template <int N, int K>
SmallMat<N, K> small_cholesky_solve(const SmallMat<N, N>& l, SmallMat<N, K> b) noexcept {
  for (int c = 0; c < K; ++c) {
    for (int i = 0; i < N; ++i) {  // L y = b
      for (int k = 0; k < i; ++k)
        b.v[i][c] -= l.v[i][k] * b.v[k][c];
      b.v[i][c] /= l.v[i][i];
    }
    for (int i = N - 1; i >= 0; --i) {  // L' x = y
      for (int k = i + 1; k < N; ++k)
        b.v[i][c] -= l.v[k][i] * b.v[k][c];
      b.v[i][c] /= l.v[i][i];
    }
  }
  return b;
}

/// Smallest eigenvalue of the symmetric N x N matrix in a (overwritten) by the cyclic Jacobi
/// iteration; NaN when an entry is not finite or 60 sweeps did not converge.
template <int N>
double small_symmetric_min_eigenvalue(double (&a)[N][N]) noexcept {
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  double amax = 0.0;
  for (int i = 0; i < N; ++i) {
    for (int j = 0; j < N; ++j) {
      if (!std::isfinite(a[i][j])) return std::numeric_limits<double>::quiet_NaN();
      amax = std::fmax(amax, std::abs(a[i][j]));
    }
  }
  if (amax == 0.0) return 0.0;
  int exponent = 0;  // largest entry scaled into [0.5, 1) (exact): no square overflows
  std::frexp(amax, &exponent);
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      a[i][j] = std::ldexp(a[i][j], -exponent);
  bool converged = false;
  for (int sweep = 0; sweep < 60 && !converged; ++sweep) {
    converged = true;
    for (int p = 0; p + 1 < N; ++p) {
      for (int q = p + 1; q < N; ++q) {
        const double apq = a[p][q];
        // Negligible next to the diagonal (relative to sqrt(|a_pp a_qq|), the criterion that
        // keeps small eigenvalues accurate), or exactly zero.
        if (!(std::abs(apq) > kEps * std::sqrt(std::abs(a[p][p])) * std::sqrt(std::abs(a[q][q]))))
          continue;
        converged = false;
        // The rotation that zeroes a_pq: t = tan(theta), the smaller root of t^2 + 2 tau t - 1.
        const double tau = (a[q][q] - a[p][p]) / (2.0 * apq);
        const double t = std::copysign(1.0, tau) / (std::abs(tau) + std::hypot(1.0, tau));
        const double c = 1.0 / std::hypot(1.0, t);
        const double s = c * t;
        for (int k = 0; k < N; ++k) {
          if (k == p || k == q) continue;
          const double akp = a[k][p], akq = a[k][q];
          a[k][p] = a[p][k] = c * akp - s * akq;
          a[k][q] = a[q][k] = s * akp + c * akq;
        }
        a[p][p] -= t * apq;
        a[q][q] += t * apq;
        a[p][q] = a[q][p] = 0.0;
      }
    }
  }
  if (!converged) return std::numeric_limits<double>::quiet_NaN();
  double lmin = a[0][0];
  for (int i = 1; i < N; ++i)
    lmin = std::fmin(lmin, a[i][i]);
  return std::ldexp(lmin, exponent);
}

}  // namespace mcpc::detail::dense
