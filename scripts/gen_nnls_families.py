#!/usr/bin/python3
"""Adversarial NNLS families and degenerate contact sets with scipy reference solutions.

Problem: min ||A x - b||^2 + eps ||x||^2, x >= 0 (issue 11 item 1, issue 15 item 9).

Writes
    tests/fixtures/contact/nnls_families.txt    read by tests/contact/test_nnls_families.cpp
    tests/fixtures/contact/wrench_families.txt  read by tests/contact/test_wrench_families.cpp
Run with Debian's /usr/bin/python3 (numpy, scipy and mpmath):

    /usr/bin/python3 scripts/gen_nnls_families.py

Reference solutions. scipy.optimize.nnls solves the stacked problem [A; sqrt(eps) I] x ~ [b; 0]
(for eps = 0 the plain one). Its support P is then polished in 60-digit arithmetic (mpmath):
x_P solves the regularized least-squares problem on P exactly (through the rows x rows system
(eps I + A_P A_P^T) y = b, x_P = A_P^T y, or the normal equations when eps = 0), and a few
primal-dual active-set steps run in 60 digits until the KKT conditions hold. The scaled KKT error
of the reference (same definition as NnlsSolver::solve, see include/mcpc/contact/nnls.hpp)

    G = A^T (A x - b) + eps x,   n_j = sqrt(|a_j|^2 + eps),   s = |b| + sum_j n_j x_j,
    kkt = max( max_j max(0, -G_j) / (n_j s),  max_{x_j > 0} |G_j| / (n_j s) )

is written next to it, and so is scipy's own (unpolished) answer with its KKT error, so the test
can report the agreement with scipy itself.

Families (NNLS, 6 rows unless stated):
    lowrank   rank 1-3 plus noise 1e-12 .. 1e-6, 8-140 columns
    dupzero   exact, scaled and repeated duplicate columns and zero columns
    colscale  column norms spread over 8 decades (1e-8 .. 1 and 1e-4 .. 1e4)
    feasible  b = A x0 with x0 >= 0 (sparse and dense)
    issue11   6 x 140, condition number ~5e9, eps ~1e-8 (the case of issue 11)
    scale     issue 15 item 9: 1.5e154 I6, 1e-170 I6, eps 1e155 / 1e200, rows scaled 1e-5 .. 1e5
              with eps 1e-4, |b| from 1e-200 to 1e250 (references in closed form where diagonal)
    tall      more rows (penalty-like), ill-conditioned
eps is 0 or 10^U(-12, -2) unless the family fixes it.

Format (whitespace separated):
    count
    name rows cols eps kkt_ref kkt_scipy
    A (rows lines of cols numbers)
    b (rows numbers)
    x_ref (cols numbers)
    x_scipy (cols numbers)

Wrench families (ContactWrenchSolver): degenerate contact sets built the way
include/mcpc/contact/detail/contact_impl.hpp builds them (ridges (mu cos t_k, mu sin t_k, 1), unit normal component, at each
vertex, moments about the moment point), assembled as in include/mcpc/contact/detail/wrench_distribution_impl.hpp
([blockdiag(sqrt(S) L_i); sqrt(W) G] lambda ~ [0; sqrt(W) w]), solved the same way. Format:
    count
    name num_contacts regularization
    wrench_weight (6)  local_penalty (6)
    desired wrench (6)  moment point (3)
    per contact: kind(0 surface, 1 grasp) num_vertices mu ridges
                 rotation (9, row-major) position (3)
                 per vertex: position (3) [grasp: pyramid rotation (9, row-major)]
    rows cols kkt_ref
    lambda_ref (cols numbers)
    resultant_ref (6: G lambda_ref, moments about the moment point)
"""
import os
from fractions import Fraction

import mpmath
import numpy as np
import scipy
from scipy.optimize import nnls

mpmath.mp.dps = 60
rng = np.random.default_rng(20240611)
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT_NNLS = os.path.join(ROOT, "tests", "fixtures", "contact", "nnls_families.txt")
OUT_WRENCH = os.path.join(ROOT, "tests", "fixtures", "contact", "wrench_families.txt")


# ---- KKT in high precision -----------------------------------------------------------------

def mp_mat(a):
    return [[mpmath.mpf(float(v)) for v in row] for row in a]


def kkt_error(a, b, eps, x):
    """Scaled KKT error (definition above) evaluated in 60 digits."""
    m, n = a.shape
    am = mp_mat(a)
    bm = [mpmath.mpf(float(v)) for v in b]
    xm = [mpmath.mpf(float(v)) for v in x]
    e = mpmath.mpf(float(eps))
    if any(v < 0 for v in xm):
        return float("inf")
    r = [sum(am[i][j] * xm[j] for j in range(n) if xm[j] != 0) - bm[i] for i in range(m)]
    nrm = [mpmath.sqrt(sum(am[i][j] ** 2 for i in range(m)) + e) for j in range(n)]
    s = mpmath.sqrt(sum(v * v for v in bm)) + sum(nrm[j] * xm[j] for j in range(n))
    if s == 0:
        return 0.0
    worst = mpmath.mpf(0)
    for j in range(n):
        if nrm[j] == 0:
            continue
        g = sum(am[i][j] * r[i] for i in range(m)) + e * xm[j]
        v = abs(g) if xm[j] > 0 else max(mpmath.mpf(0), -g)
        worst = max(worst, v / (nrm[j] * s))
    return float(worst)


def solve_on_support(am, bm, e, support):
    """Exact (60-digit) minimizer of the regularized LS restricted to `support`, as mpf list."""
    m = len(am)
    n = len(am[0])
    x = [mpmath.mpf(0)] * n
    p = list(support)
    if not p:
        return x
    if e > 0:
        mat = mpmath.matrix(m, m)
        for i in range(m):
            for k in range(m):
                mat[i, k] = sum(am[i][j] * am[k][j] for j in p) + (e if i == k else 0)
        y = mpmath.lu_solve(mat, mpmath.matrix(bm))
        for j in p:
            x[j] = sum(am[i][j] * y[i] for i in range(m))
    else:
        k = len(p)
        mat = mpmath.matrix(k, k)
        rhs = mpmath.matrix(k, 1)
        for u, ju in enumerate(p):
            rhs[u] = sum(am[i][ju] * bm[i] for i in range(m))
            for v, jv in enumerate(p):
                mat[u, v] = sum(am[i][ju] * am[i][jv] for i in range(m))
        z = mpmath.lu_solve(mat, rhs)
        for u, ju in enumerate(p):
            x[ju] = z[u]
    return x


def polish(a, b, eps, x0):
    """Primal-dual active-set steps in 60 digits, started from the support of x0."""
    m, n = a.shape
    am = mp_mat(a)
    bm = [mpmath.mpf(float(v)) for v in b]
    e = mpmath.mpf(float(eps))
    support = [j for j in range(n) if x0[j] > 0]
    best = None
    best_err = float("inf")
    for _ in range(30):
        try:
            x = solve_on_support(am, bm, e, support)
        except (ZeroDivisionError, ValueError):
            break
        xf = np.array([max(0.0, float(v)) for v in x])
        err = kkt_error(a, b, eps, xf)
        if err < best_err:
            best, best_err = xf, err
        if err < 1e-15:
            break
        # Drop non-positive coefficients; add the most violated gradient.
        r = [sum(am[i][j] * x[j] for j in support) - bm[i] for i in range(m)]
        keep = [j for j in support if x[j] > 0]
        g = [sum(am[i][j] * r[i] for i in range(m)) for j in range(n)]
        out = [j for j in range(n) if j not in keep and g[j] < 0]
        if len(keep) < len(support):
            support = keep
        elif out:
            support = keep + [min(out, key=lambda j: g[j] / mpmath.sqrt(
                sum(am[i][j] ** 2 for i in range(m)) + e))]
        else:
            break
    return best, best_err


def scipy_solve(a, b, eps):
    n = a.shape[1]
    if eps > 0.0:
        a_s = np.vstack([a, np.sqrt(eps) * np.eye(n)])
        b_s = np.concatenate([b, np.zeros(n)])
    else:
        a_s, b_s = a, b
    try:
        x, _ = nnls(a_s, b_s, maxiter=50 * n)
    except RuntimeError:  # scipy's iteration limit
        x = np.zeros(n)
    if not np.all(np.isfinite(x)):
        x = np.zeros(n)
    return x


def reference(a, b, eps):
    xs = scipy_solve(a, b, eps)
    ks = kkt_error(a, b, eps, xs)
    xp, kp = polish(a, b, eps, xs)
    if xp is None or ks <= kp:
        xp, kp = xs, ks
    return xp, kp, xs, ks


def diagonal_reference(scale, b, eps):
    """x for A = scale * I: x_j = max(0, scale b_j) / (scale^2 + eps), exactly rounded."""
    sf = Fraction(scale)
    ef = Fraction(eps)
    x = np.array([float(max(Fraction(0), sf * Fraction(v)) / (sf * sf + ef)) for v in b])
    return x


# ---- NNLS families ---------------------------------------------------------------------------

def random_eps():
    return 0.0 if rng.uniform() < 0.25 else float(10.0 ** rng.uniform(-12.0, -2.0))


problems = []
for i in range(36):  # rank 1-3 plus tiny noise
    rank = 1 + i % 3
    n = int(rng.integers(8, 141)) if i % 4 else 140
    u = rng.normal(size=(6, rank))
    v = rng.normal(size=(rank, n))
    noise = 10.0 ** rng.uniform(-12.0, -6.0)
    a = u @ v + noise * rng.normal(size=(6, n))
    if i % 2:  # cone-like: every column pushes up
        a[2] = np.abs(a[2]) + 0.5
    b = rng.normal(size=6) * 10.0 ** rng.uniform(-1.0, 3.0)
    problems.append((f"lowrank{i}_r{rank}", a, b, random_eps()))
for i in range(24):  # duplicate and zero columns
    base = rng.normal(size=(6, int(rng.integers(2, 10))))
    cols = [base[:, j] for j in range(base.shape[1])]
    for _ in range(int(rng.integers(1, 6))):
        j = int(rng.integers(0, base.shape[1]))
        cols.append(base[:, j] * float(10.0 ** rng.uniform(-3, 3)))
        cols.append(base[:, j].copy())
    cols += [np.zeros(6)] * int(rng.integers(1, 4))
    a = np.array(cols).T
    a = a[:, rng.permutation(a.shape[1])]
    b = rng.normal(size=6) * 5.0
    problems.append((f"dupzero{i}", a, b, random_eps()))
for i in range(30):  # column scales over 8 decades
    n = int(rng.integers(6, 61))
    lo = -8.0 if i % 2 == 0 else -4.0
    a = rng.normal(size=(6, n))
    a = a / np.linalg.norm(a, axis=0) * 10.0 ** rng.uniform(lo, lo + 8.0, size=n)
    if i % 3 == 0:
        a[2] = np.abs(a[2])
    b = rng.normal(size=6) * 10.0 ** rng.uniform(-2.0, 2.0)
    problems.append((f"colscale{i}", a, b, random_eps()))
for i in range(20):  # exactly feasible right-hand side
    n = int(rng.integers(4, 81))
    a = rng.normal(size=(6, n))
    x0 = np.maximum(0.0, rng.normal(size=n))
    if i % 2:
        x0[rng.uniform(size=n) < 0.8] = 0.0
    b = a @ x0
    problems.append((f"feasible{i}", a, b, random_eps()))
for i in range(6):  # issue 11: 6 x 140, condition number ~5e9, eps ~1e-8
    q1 = np.linalg.qr(rng.normal(size=(6, 6)))[0]
    q2 = np.linalg.qr(rng.normal(size=(140, 6)))[0]
    sig = np.logspace(0.0, -np.log10(5e9), 6)
    a = (q1 * sig) @ q2.T * [1.0, 30.0, 1000.0][i % 3] * np.sqrt(140.0 / 6.0)
    b = rng.normal(size=6) * 10.0
    problems.append((f"issue11_{i}", a, b, float(10.0 ** rng.uniform(-8.5, -7.5))))
for i in range(8):  # issue 15 item 9: rows scaled 1e-5 .. 1e5, eps 1e-4
    a = np.diag(np.logspace(-5.0, 5.0, 6)) @ rng.normal(size=(6, 30))
    b = rng.normal(size=6)
    problems.append((f"rowscale{i}", a, b, 1e-4))
for i in range(8):  # more rows (penalty-like), ill-conditioned
    rows = 6 + 3 * int(rng.integers(1, 5))
    n = int(rng.integers(10, 50))
    a = rng.normal(size=(rows, n))
    a[:, : n // 2] *= 1e-6 * rng.normal(size=(rows, 1)) + 1.0  # near duplicate block
    a[:, n // 2:] = a[:, : n - n // 2] * (1.0 + 1e-9 * rng.normal(size=(rows, n - n // 2)))
    b = np.concatenate([rng.normal(size=6) * 10.0, np.zeros(rows - 6)])
    problems.append((f"tall{i}", a, b, random_eps()))

records = []
for name, a, b, eps in problems:
    xr, kr, xs, ks = reference(a, b, eps)
    records.append((name, a, b, eps, xr, kr, xs, ks))
# Scale cases (issue 15 item 9): diagonal, references in closed form.
ones = np.ones(6)
signed = np.array([1.0, -2.0, 3.0, -0.5, 0.25, 4.0])
for name, scale, b, eps in [
    ("scale_big_eps0", 1.5e154, ones, 0.0),
    ("scale_small_eps0", 1e-170, ones, 0.0),
    ("scale_unit_eps1e155", 1.0, ones, 1e155),
    ("scale_unit_eps1e200", 1.0, ones, 1e200),
    ("scale_big_eps1e155", 1.5e154, ones, 1e155),
    ("scale_big_eps1e200", 1.5e154, ones, 1e200),
    ("scale_big_eps1e308", 1.5e154, signed, 1e308),
    ("scale_small_eps1e-6", 1e-170, signed, 1e-6),
    ("scale_small_eps1e-300", 1e-170, signed, 1e-300),
    ("scale_unit_b1e-200", 1.0, signed * 1e-200, 1e-3),
    ("scale_unit_b1e250", 1.0, signed * 1e250, 1e-3),
    ("scale_big_b1e-150", 1e150, signed * 1e-150, 0.0),
]:
    a = scale * np.eye(6)
    x = diagonal_reference(scale, b, eps)
    records.append((name, a, b, eps, x, 0.0, x, 0.0))

with open(OUT_NNLS, "w") as f:
    f.write(f"# generated by scripts/gen_nnls_families.py with scipy {scipy.__version__}\n")
    f.write(f"{len(records)}\n")
    for name, a, b, eps, xr, kr, xs, ks in records:
        f.write(f"{name} {a.shape[0]} {a.shape[1]} {eps!r} {kr!r} {ks!r}\n")
        for row in a:
            f.write(" ".join(repr(float(v)) for v in row) + "\n")
        f.write(" ".join(repr(float(v)) for v in b) + "\n")
        f.write(" ".join(repr(float(v)) for v in xr) + "\n")
        f.write(" ".join(repr(float(v)) for v in xs) + "\n")
worst = max(r[5] for r in records)
print(f"wrote {len(records)} NNLS problems to {OUT_NNLS}; worst reference KKT error {worst:.2e}")


# ---- Wrench families -------------------------------------------------------------------------

def pyramid(mu, ridges):
    t = 2.0 * np.pi * np.arange(ridges) / ridges
    return np.stack([mu * np.cos(t), mu * np.sin(t), np.ones(ridges)])


def rotation(rv):
    th = np.linalg.norm(rv)
    if th == 0.0:
        return np.eye(3)
    k = rv / th
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * kx + (1 - np.cos(th)) * kx @ kx


def local_generators(contact):
    cols = []
    for v in contact["vertices"]:
        frame = v.get("rotation", np.eye(3))
        for k in range(contact["ridges"]):
            r = frame @ pyramid(contact["mu"], contact["ridges"])[:, k]
            cols.append(np.concatenate([r, np.cross(v["position"], r)]))
    return np.array(cols).T


def world_generators(contact, point):
    loc = local_generators(contact)
    rot, pos = contact["rotation"], contact["position"]
    f = rot @ loc[:3]
    n = rot @ loc[3:] + np.cross(pos - point, f.T).T
    return np.vstack([f, n]), loc


def assemble(case):
    pen = [k for k in range(6) if case["penalty"][k] > 0.0]
    blocks, local_rows = [], []
    for c in case["contacts"]:
        g, loc = world_generators(c, case["point"])
        blocks.append(g)
        local_rows.append(np.sqrt(np.array(case["penalty"])[pen])[:, None] * loc[pen])
    g = np.hstack(blocks)
    n = g.shape[1]
    rows = 6 + len(pen) * len(blocks)
    a = np.zeros((rows, n))
    col = 0
    for i, lr in enumerate(local_rows):
        a[len(pen) * i: len(pen) * (i + 1), col: col + lr.shape[1]] = lr
        col += lr.shape[1]
    sw = np.sqrt(np.array(case["weight"]))
    a[rows - 6:] = sw[:, None] * g
    b = np.zeros(rows)
    b[rows - 6:] = sw * case["wrench"]
    return a, b, g


def surface(vertices, mu, ridges, rot, pos):
    return {"kind": 0, "mu": mu, "ridges": ridges, "rotation": rot, "position": pos,
            "vertices": [{"position": np.array([vx, vy, 0.0])} for vx, vy in vertices]}


def grasp(verts, mu, ridges, rot, pos):
    return {"kind": 1, "mu": mu, "ridges": ridges, "rotation": rot, "position": pos,
            "vertices": [{"position": p, "rotation": r} for p, r in verts]}


def random_rotation(scale):
    return rotation(rng.normal(size=3) * scale)


def sole_vertices():
    return [(-0.10, -0.065), (0.14, -0.065), (0.14, 0.065), (-0.10, 0.065)]


cases = []
for i in range(60):
    kind = i % 6
    far = 10.0 ** [0.0, 3.0, 5.0][(i // 6) % 3]
    base = rng.normal(size=3) * far
    contacts = []
    if kind == 0:  # collinear vertices (a line contact on an edge)
        for side in (-1, 1):
            xs = np.sort(rng.uniform(-0.1, 0.1, size=int(rng.integers(2, 5))))
            contacts.append(surface([(x, 0.0) for x in xs], 0.6, 4, random_rotation(0.2),
                                    base + np.array([0.0, 0.1 * side, 0.0])))
    elif kind == 1:  # single-vertex (point) contacts
        for k in range(int(rng.integers(1, 4))):
            contacts.append(surface([(0.0, 0.0)], 0.6, int(rng.integers(3, 9)),
                                    random_rotation(0.4), base + rng.normal(size=3) * 0.2))
    elif kind == 2:  # mu near 0
        mu = [0.0, 1e-9, 1e-4][i % 3]
        for side in (-1, 1):
            contacts.append(surface(sole_vertices(), mu, 4, random_rotation(0.05),
                                    base + np.array([0.0, 0.1 * side, 0.0])))
    elif kind == 3:  # two soles, one tilted, slowly varying (the usual case, far away)
        for side in (-1, 1):
            contacts.append(surface(sole_vertices(), 0.6, 4, random_rotation(0.3),
                                    base + np.array([0.0, 0.1 * side, 0.0])))
    elif kind == 4:  # grasp with opposing pyramids on one point, nearly collinear vertices
        verts = []
        for k in range(4):
            t = 0.5 * np.pi * k
            nrm = np.array([np.sin(t), 0.0, np.cos(t)])
            rot = np.column_stack([np.cross([0.0, 1.0, 0.0], nrm), [0.0, 1.0, 0.0], nrm])
            verts.append((1e-9 * nrm, rot))
        contacts.append(grasp(verts, 0.6, 4, random_rotation(1.0), base))
        contacts.append(surface([(0.0, 0.0), (0.1, 0.0), (0.2, 1e-9)], 0.3, 4, np.eye(3),
                                base + np.array([0.0, 0.0, -0.9])))
    else:  # a mix: point + line + sole, mu near 0 on one
        contacts.append(surface([(0.0, 0.0)], 1e-6, 4, random_rotation(0.3), base))
        contacts.append(surface([(-0.05, 0.0), (0.05, 0.0)], 0.6, 6, random_rotation(0.3),
                                base + np.array([0.3, 0.0, 0.0])))
        contacts.append(surface(sole_vertices(), 0.6, 4, np.eye(3),
                                base + np.array([0.0, 0.3, 0.0])))
    point = base + np.array([0.0, 0.0, 0.9]) if i % 4 else np.zeros(3)
    wrench = np.concatenate([rng.normal(size=3) * 50.0 + [0, 0, 900.0], rng.normal(size=3) * 20.0])
    if i % 5 == 0:  # a feasible wrench: a positive combination of the generators
        g = np.hstack([world_generators(c, point)[0] for c in contacts])
        wrench = g @ np.maximum(0.0, rng.normal(size=g.shape[1])) * 30.0
    reg = [0.0, 1e-6, 1e-3, 1e-9][i % 4]
    # Weights: unit, over 4 decades, or over 12 decades (rows of sqrt(W) G over 6 decades, an
    # ill-conditioned assembled problem like the NNLS rowscale family).
    weight = [[1.0] * 6, list(10.0 ** rng.uniform(-2, 2, size=6)),
              list(10.0 ** rng.uniform(-6, 6, size=6))][i % 3]
    penalty = [0.0] * 6 if i % 7 else [0.0, 0.0, 0.0, 1e-2, 1e-2, 0.0]
    cases.append({"name": f"wrench{i}_k{kind}", "contacts": contacts, "point": point,
                  "wrench": wrench, "reg": reg, "weight": weight, "penalty": penalty})

with open(OUT_WRENCH, "w") as f:
    f.write(f"# generated by scripts/gen_nnls_families.py with scipy {scipy.__version__}\n")
    f.write(f"{len(cases)}\n")
    worst = 0.0
    for c in cases:
        a, b, g = assemble(c)
        lam, k_ref, _, _ = reference(a, b, c["reg"])
        worst = max(worst, k_ref)
        f.write(f"{c['name']} {len(c['contacts'])} {c['reg']!r}\n")
        f.write(" ".join(repr(float(v)) for v in list(c["weight"]) + list(c["penalty"])) + "\n")
        f.write(" ".join(repr(float(v)) for v in list(c["wrench"]) + list(c["point"])) + "\n")
        for ct in c["contacts"]:
            f.write(f"{ct['kind']} {len(ct['vertices'])} {ct['mu']!r} {ct['ridges']}\n")
            f.write(" ".join(repr(float(v)) for v in list(ct["rotation"].reshape(-1)) +
                             list(ct["position"])) + "\n")
            for v in ct["vertices"]:
                vals = list(v["position"])
                if ct["kind"] == 1:
                    vals += list(v["rotation"].reshape(-1))
                f.write(" ".join(repr(float(x)) for x in vals) + "\n")
        f.write(f"{a.shape[0]} {a.shape[1]} {k_ref!r}\n")
        f.write(" ".join(repr(float(v)) for v in lam) + "\n")
        f.write(" ".join(repr(float(v)) for v in g @ lam) + "\n")
print(f"wrote {len(cases)} contact cases to {OUT_WRENCH}; worst reference KKT error {worst:.2e}")
