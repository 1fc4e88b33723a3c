#!/usr/bin/python3
"""Checks the plain-array eigenvalue and SVD routines of the Riccati solver
(include/mcpc/math/detail/small_dense.hpp) against scipy: compiles a small driver with g++, feeds
it random, graded, near-unit and integer matrices, and compares

- small_spectral_radius with max |scipy.linalg.eig| (error / (eps ||balanced A|| cond(lambda))),
- small_symmetric_min_eigenvalue with scipy.linalg.eigvalsh (error / (eps ||S||)),
- small_left_singular (3 x 9) with scipy.linalg.svd: singular values (error / (eps sigma_max)),
  orthogonality of U, and the projector onto the rank subspace at mcpc's rank_tol 1e-10.

Exits 1 when a figure is beyond its bound. Needs Debian's /usr/bin/python3 (numpy, scipy).
Usage: scripts/small_dense_vs_scipy.py [--seed N]
"""
import argparse
import os
import subprocess
import sys
import tempfile

import numpy as np
import scipy.linalg as sl

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EPS = np.finfo(float).eps
DRIVER = r'''
#include <cstdio>
#include <mcpc/math/detail/small_dense.hpp>
using namespace mcpc::detail::dense;
template <int N> void read(double (&h)[N][N]) { for (auto& r : h) for (double& x : r) if (std::scanf("%lf", &x) != 1) throw 1; }
template <int N> double rad() { double h[N][N]; read<N>(h); return small_spectral_radius<N>(h); }
template <int N> double smin() { double h[N][N]; read<N>(h); return small_symmetric_min_eigenvalue<N>(h); }
int main() {
  char kind[8];
  int n;
  while (std::scanf("%7s %d", kind, &n) == 2) {
    if (kind[0] == 'r') {
      const double r = n == 1 ? rad<1>() : n == 2 ? rad<2>() : n == 3 ? rad<3>() : n == 4 ? rad<4>() : rad<6>();
      std::printf("%.17g\n", r);
    } else if (kind[0] == 's') {
      const double r = n == 1 ? smin<1>() : n == 2 ? smin<2>() : n == 3 ? smin<3>() : smin<4>();
      std::printf("%.17g\n", r);
    } else {
      double w[3][9], u[3][3], sg[3];
      for (auto& r : w) for (double& x : r) if (std::scanf("%lf", &x) != 1) return 2;
      const bool ok = small_left_singular<3, 9>(w, u, sg);
      std::printf("%d %.17g %.17g %.17g", ok ? 1 : 0, sg[0], sg[1], sg[2]);
      for (auto& r : u) for (double x : r) std::printf(" %.17g", x);
      std::printf("\n");
    }
  }
}
'''


def matrices(rng):
    general, symmetric, wide = [], [], []
    for n in (1, 2, 3, 4, 6):
        for t in range(400):
            kind = t % 4
            if kind == 0:
                m = rng.standard_normal((n, n))
            elif kind == 1:  # graded: D M D^-1 with D spanning up to 1e16
                d = 10.0 ** rng.uniform(-8, 8, n)
                m = np.diag(d) @ rng.standard_normal((n, n)) @ np.diag(1 / d)
            elif kind == 2:  # eigenvalues just inside the unit circle, as a closed loop's
                q, _ = np.linalg.qr(rng.standard_normal((n, n)))
                m = q @ np.diag(1 - 10.0 ** rng.uniform(-4, -1, n)) @ q.T
                m += 1e-3 * np.triu(rng.standard_normal((n, n)), 1)
            else:  # small integers: repeated and defective eigenvalues
                m = rng.integers(-2, 3, (n, n)).astype(float)
            general.append(m)
    for t in range(600):
        n = (1, 2, 3, 4)[t % 4]
        a = rng.standard_normal((n, n))
        s = a @ a.T
        if t % 3 == 0:
            s -= 0.5 * rng.uniform() * np.eye(n)  # indefinite or nearly singular
        if t % 3 == 1:
            v = rng.standard_normal((n, 1))
            s = v @ v.T  # rank 1
        symmetric.append(s)
    for t in range(600):
        m = rng.standard_normal((3, 9))
        if t % 3 == 1:
            m[2] = 0.5 * m[0] - 2 * m[1]  # rank 2
        if t % 3 == 2:
            m[1] *= 10.0 ** rng.uniform(-12, -3)  # graded
        wide.append(m)
    return general, symmetric, wide


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--seed', type=int, default=42)
    args = ap.parse_args()
    general, symmetric, wide = matrices(np.random.default_rng(args.seed))
    with tempfile.TemporaryDirectory() as tmp:
        src, exe = os.path.join(tmp, 'driver.cpp'), os.path.join(tmp, 'driver')
        with open(src, 'w') as f:
            f.write(DRIVER)
        subprocess.run(['g++', '-std=c++17', '-O2', '-Wall', '-Wextra', '-Werror', '-I',
                        os.path.join(ROOT, 'include'), src, '-o', exe], check=True)
        lines = [f"r {m.shape[0]} " + ' '.join(repr(float(x)) for x in m.ravel()) for m in general]
        lines += [f"s {m.shape[0]} " + ' '.join(repr(float(x)) for x in m.ravel()) for m in symmetric]
        lines += ["v 3 " + ' '.join(repr(float(x)) for x in m.ravel()) for m in wide]
        out = subprocess.run([exe], input='\n'.join(lines) + '\n', capture_output=True, text=True,
                             check=True).stdout.strip().split('\n')
    ok = True
    # Spectral radius: a backward-stable eigensolver errs by at most ~c eps ||A|| cond(lambda)
    # (first order); defective eigenvalues (cond ~ inf) are off by eps^(1/k) for a k-block.
    worst, defective = 0.0, 0
    for m, r in zip(general, out[:len(general)]):
        r = float(r)
        w, vl, vr = sl.eig(m, left=True, right=True)
        i = np.argmax(np.abs(w))
        ref = abs(w[i])
        cos = abs(np.vdot(vl[:, i], vr[:, i])) / (np.linalg.norm(vl[:, i]) * np.linalg.norm(vr[:, i]))
        bal, _ = sl.matrix_balance(m)
        scale = EPS * max(np.linalg.norm(bal, 2), np.finfo(float).tiny)
        if not np.isfinite(r):
            print('non-finite spectral radius for', m)
            ok = False
        elif cos < 1e-8:
            defective += 1
            if abs(r - ref) > 10 * EPS ** (1 / 3) * np.linalg.norm(bal, 2):
                print('defective case off by more than eps^(1/3):', r, ref, m)
                ok = False
        else:
            worst = max(worst, abs(r - ref) / (scale / cos))
    print(f"spectral radius: {len(general)} matrices ({defective} with a defective dominant "
          f"eigenvalue), worst |err| / (eps ||bal(A)|| cond) = {worst:.2f}")
    ok = ok and worst < 100
    out = out[len(general):]
    worst = 0.0
    for s, r in zip(symmetric, out[:len(symmetric)]):
        worst = max(worst, abs(float(r) - sl.eigvalsh(s)[0]) / (EPS * np.linalg.norm(s, 2)))
    print(f"symmetric min eigenvalue: {len(symmetric)} matrices, worst |err| / (eps ||S||) = "
          f"{worst:.2f}")
    ok = ok and worst < 100
    out = out[len(symmetric):]
    worst_s, worst_u, worst_p = 0.0, 0.0, 0.0
    for m, line in zip(wide, out):
        v = [float(x) for x in line.split()]
        if v[0] != 1:
            print('SVD did not converge for', m)
            ok = False
            continue
        sg, u = np.array(v[1:4]), np.array(v[4:13]).reshape(3, 3)
        U, S, _ = sl.svd(m)
        worst_s = max(worst_s, np.max(np.abs(np.sort(sg)[::-1] - S)) / (EPS * S[0]))
        worst_u = max(worst_u, np.linalg.norm(u.T @ u - np.eye(3)) / EPS)
        rank = int(np.sum(S > 1e-10 * S[0]))
        idx = np.argsort(sg)[::-1][:rank]
        worst_p = max(worst_p, np.linalg.norm(u[:, idx] @ u[:, idx].T - U[:, :rank] @ U[:, :rank].T))
    print(f"Jacobi SVD 3 x 9: {len(wide)} matrices, worst |sigma - scipy| / (eps sigma_max) = "
          f"{worst_s:.2f}, ||U'U - I|| / eps = {worst_u:.2f}, rank-subspace projector difference "
          f"{worst_p:.2e}")
    ok = ok and worst_s < 100 and worst_u < 100 and worst_p < 1e-10
    print('ok' if ok else 'FAILED')
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
