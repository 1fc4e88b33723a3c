#!/usr/bin/python3
"""Reference solutions of the constrained centroidal MPC (include/mcpc/mpc/centroidal_mpc.hpp).

Writes tests/fixtures/mpc/centroidal_mpc_reference.txt, read by tests/mpc/test_centroidal_mpc.cpp.
Run with Debian's /usr/bin/python3 (numpy + scipy):

    /usr/bin/python3 scripts/gen_mpc_fixture.py

Each problem is built here independently of the C++ condensation: the contacts' generators from
eq. (8) (friction pyramid ridges (mu cos t, mu sin t, 1) at every vertex, moments about the
interval's linearization point m_k = (c^ref(t_k) + c^ref(t_k+1)) / 2, c^ref(t_0) = the initial
CoM), the cost residual by simulating the zero-order-hold dynamics of eq. (3) / (7) for a wrench
trajectory w (its Jacobian by unit vectors: the map is affine), and then

    min |A lambda - b|^2 + eps |lambda|^2, lambda >= 0,   A = J G,  b = -residual(0)

solved by scipy.optimize.nnls on the stacked system [A; sqrt(eps) I] lambda ~ [b; 0] (the same
objective). The fixture stores the inputs and scipy's wrench trajectory G lambda, objective, the
scale s = |b| + sum_j n_j lambda_j and KKT error of its solution in the form of nnls.hpp (n_j =
sqrt(|a_j|^2 + eps)), so the test can bound the distance between the two solutions.

Format (tests/common/fixture_reader.hpp): "case <name> <N>", then
    params     dt mass Ix Iy Iz q_lp q_lw r_l q_ap q_aw r_a eps
    initial    com(3) com_vel(3) com_acc(3) euler(3) euler_rate(3) euler_acc(3)
    ref_com    3N, ref_euler 3N, ref_wrench 6N (interval k: the reference at t_k+1)
    contacts   count
    contact<i> kind(0 surface, 1 grasp) limb k0 k1 mu ridges R(9, row-major) p(3) nv vertices
               (surface: x y z per vertex; grasp: x y z and the pyramid frame R(9) per vertex);
               active over the intervals k0 <= k < k1
    wrench     6N: G_k lambda_k per interval (moments about m_k)
    objective  1, scale 1, kkt 1
"""
import os

import numpy as np
from scipy.optimize import nnls

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
OUT = os.path.join(ROOT, "tests", "fixtures", "mpc", "centroidal_mpc_reference.txt")
G0 = 9.80665
rng = np.random.default_rng(20261225)

DEFAULT = dict(mass=100.0, inertia=[15.0, 13.0, 3.5], qlp=2e2, qlw=5e-4, rl=1e-8, qap=1e2,
               qaw=5e-3, ra=1e-8, eps=1e-9)


def rot_zyx(yaw, pitch, roll):
    cz, sz, cy, sy, cx, sx = (np.cos(yaw), np.sin(yaw), np.cos(pitch), np.sin(pitch),
                              np.cos(roll), np.sin(roll))
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    return rz @ ry @ rx


class ContactDef:
    def __init__(self, kind, limb, k0, k1, mu, ridges, rot, pos, verts, frames=None):
        self.kind, self.limb, self.k0, self.k1 = kind, limb, k0, k1
        self.mu, self.ridges, self.rot, self.pos = mu, ridges, np.array(rot), np.array(pos)
        self.verts = [np.array(v) for v in verts]
        self.frames = [np.eye(3) for _ in verts] if frames is None else [np.array(f)
                                                                          for f in frames]

    def columns(self, point):
        """eq. (8): [rho; (p - point) x rho] in world axes for every vertex and ridge."""
        cols = []
        for v, f in zip(self.verts, self.frames):
            p = self.rot @ v + self.pos
            for k in range(self.ridges):
                t = 2.0 * np.pi * k / self.ridges
                rho = self.rot @ f @ np.array([self.mu * np.cos(t), self.mu * np.sin(t), 1.0])
                cols.append(np.concatenate([rho, np.cross(p - point, rho)]))
        return np.array(cols).T

    def line(self):
        out = [self.kind, self.limb, self.k0, self.k1, self.mu, self.ridges]
        out += list(self.rot.reshape(-1)) + list(self.pos) + [len(self.verts)]
        for v, f in zip(self.verts, self.frames):
            out += list(v)
            if self.kind == 1:
                out += list(f.reshape(-1))
        return out


def rectangle(x0, x1, y0, y1):
    return [[x0, y0, 0.0], [x1, y0, 0.0], [x1, y1, 0.0], [x0, y1, 0.0]]


def rung_grasp(limb, k0, k1, pos):
    verts, frames = [], []
    for y in (-0.04, 0.04):
        for k in range(4):
            t = k * 0.5 * np.pi
            n = np.array([np.sin(t), 0.0, np.cos(t)])
            verts.append(np.array([0.0, y, 0.0]) + 0.02 * n)
            f = np.zeros((3, 3))
            f[:, 2] = n
            f[:, 1] = [0.0, 1.0, 0.0]
            f[:, 0] = np.cross(f[:, 1], f[:, 2])
            frames.append(f)
    return ContactDef(1, limb, k0, k1, 0.6, 4, np.eye(3), pos, verts, frames)


def residual(w, n, dt, prm, init, refs):
    """Cost residual rows for the wrench trajectory w (6N, interval-major)."""
    mass, inertia = prm["mass"], prm["inertia"]
    rows = []
    for a in range(6):
        lin = a < 3
        m_a = mass if lin else inertia[a - 3]
        grav = mass * G0 if a == 2 else 0.0
        sp = np.sqrt(prm["qlp"] if lin else prm["qap"])
        sw = np.sqrt(prm["qlw"] if lin else prm["qaw"])
        sr = np.sqrt(prm["rl"] if lin else prm["ra"])
        p = init["com"][a] if lin else init["euler"][a - 3]
        v = init["com_vel"][a] if lin else init["euler_rate"][a - 3]
        prev = init["com_acc"][a] if lin else init["euler_acc"][a - 3]
        for k in range(n):
            acc = (w[6 * k + a] - grav) / m_a
            p = p + dt * v + 0.5 * dt * dt * acc
            v = v + dt * acc
            pref = refs["com"][k][a] if lin else refs["euler"][k][a - 3]
            rows.append(sp * (p - pref))
            rows.append(sw * (w[6 * k + a] - grav - refs["wrench"][k][a]))
            rows.append(sr * (acc - prev) / dt)
            prev = acc
    return np.array(rows)


def build(n, dt, prm, init, refs, contacts):
    blocks = []
    for k in range(n):
        prev = init["com"] if k == 0 else refs["com"][k - 1]
        point = 0.5 * (np.array(prev) + np.array(refs["com"][k]))
        cols = [c.columns(point) for c in contacts if c.k0 <= k < c.k1]
        blocks.append(np.hstack(cols) if cols else np.zeros((6, 0)))
    r0 = residual(np.zeros(6 * n), n, dt, prm, init, refs)
    jac = np.zeros((r0.size, 6 * n))
    for i in range(6 * n):
        e = np.zeros(6 * n)
        e[i] = 1.0
        jac[:, i] = residual(e, n, dt, prm, init, refs) - r0
    ncols = sum(b.shape[1] for b in blocks)
    g = np.zeros((6 * n, ncols))
    c = 0
    for k, b in enumerate(blocks):
        g[6 * k:6 * k + 6, c:c + b.shape[1]] = b
        c += b.shape[1]
    return jac @ g, -r0, g


def solve_case(name, n, dt, prm, init, refs, contacts, out):
    a, b, g = build(n, dt, prm, init, refs, contacts)
    eps = prm["eps"]
    m = a.shape[1]
    a_s = np.vstack([a, np.sqrt(eps) * np.eye(m)])
    b_s = np.concatenate([b, np.zeros(m)])
    x, _ = nnls(a_s, b_s, maxiter=100 * m)
    grad = a.T @ (a @ x - b) + eps * x
    norms = np.sqrt((a * a).sum(axis=0) + eps)
    s = np.linalg.norm(b) + norms @ x
    viol = np.where(x > 0, np.abs(grad), np.maximum(0.0, -grad))
    kkt = float(np.max(viol / (norms * s))) if m else 0.0
    obj = float(np.sum((a @ x - b) ** 2) + eps * x @ x)
    wr = g @ x
    print(f"{name}: N={n} columns={m} objective={obj:.6g} kkt={kkt:.2e} "
          f"passive={int((x > 0).sum())}")
    fmt = lambda v: " ".join(repr(float(t)) for t in v)
    out.append(f"case {name} {n}")
    out.append("params " + fmt([dt, prm["mass"], *prm["inertia"], prm["qlp"], prm["qlw"], prm["rl"],
                                prm["qap"], prm["qaw"], prm["ra"], eps]))
    out.append("initial " + fmt(np.concatenate([init[k] for k in ("com", "com_vel", "com_acc",
                                                                   "euler", "euler_rate",
                                                                   "euler_acc")])))
    out.append("ref_com " + fmt(np.concatenate(refs["com"])))
    out.append("ref_euler " + fmt(np.concatenate(refs["euler"])))
    out.append("ref_wrench " + fmt(np.concatenate(refs["wrench"])))
    out.append(f"contacts {len(contacts)}")
    for i, c in enumerate(contacts):
        out.append(f"contact{i} " + fmt(c.line()))
    out.append("wrench " + fmt(wr))
    out.append(f"objective {obj!r}")
    out.append(f"scale {float(s)!r}")
    out.append(f"kkt {kkt!r}")


def still_refs(n, com, drift):
    refs = {"com": [], "euler": [], "wrench": []}
    for k in range(n):
        refs["com"].append(np.array(com) + np.array(drift) * (k + 1) / n)
        refs["euler"].append(np.zeros(3))
        refs["wrench"].append(np.zeros(6))
    return refs


def rest(com):
    z = np.zeros(3)
    return {"com": np.array(com), "com_vel": z, "com_acc": z, "euler": z, "euler_rate": z,
            "euler_acc": z}


def paper_cases(out):
    # (A) two feet (one on a 25 degree board) + a hand on a wall.
    n, dt = 20, 0.15
    feet_a = [
        ContactDef(0, 0, 0, n, 0.6, 4, rot_zyx(0.0, -25.0 * np.pi / 180.0, 0.0), [0.25, 0.1, 0.1],
                   rectangle(-0.10, 0.14, -0.065, 0.065)),
        ContactDef(0, 1, 0, n, 0.6, 4, np.eye(3), [0.0, -0.1, 0.0],
                   rectangle(-0.10, 0.14, -0.065, 0.065)),
        ContactDef(0, 2, 0, n, 0.6, 4, rot_zyx(np.pi / 2, 0.0, 0.0), [0.1, 0.5, 1.1],
                   rectangle(-0.04, 0.04, -0.03, 0.03)),
    ]
    solve_case("paper_A", n, dt, DEFAULT, rest([0.1, 0.1, 0.85]),
               still_refs(n, [0.1, 0.1, 0.85], [0.1, 0.0, 0.0]), feet_a, out)
    # (B) feet on stairs + hands on the handrails; the left hand is released after 1.5 s.
    b = [
        ContactDef(0, 0, 0, n, 0.6, 4, np.eye(3), [0.3, 0.1, 0.15],
                   rectangle(-0.10, 0.14, -0.065, 0.065)),
        ContactDef(0, 1, 0, n, 0.6, 4, np.eye(3), [0.0, -0.1, 0.0],
                   rectangle(-0.10, 0.14, -0.065, 0.065)),
        ContactDef(0, 2, 0, 10, 0.6, 4, np.eye(3), [0.25, 0.35, 0.95],
                   rectangle(-0.04, 0.04, -0.03, 0.03)),
        ContactDef(0, 3, 0, n, 0.6, 4, np.eye(3), [0.1, -0.35, 0.85],
                   rectangle(-0.04, 0.04, -0.03, 0.03)),
    ]
    solve_case("paper_B_release", n, dt, DEFAULT, rest([0.12, 0.0, 0.95]),
               still_refs(n, [0.12, 0.0, 0.95], [0.15, 0.0, 0.1]), b, out)
    # (C) ladder: toes on rungs + two grasping hands; the right hand lets go for intervals 8-13
    # (regrasp), the right toe is lifted for 14-19.
    c = [
        ContactDef(0, 0, 0, n, 0.6, 4, np.eye(3), [0.0, 0.12, 0.4],
                   rectangle(-0.0375, 0.0375, -0.065, 0.065)),
        ContactDef(0, 1, 0, 14, 0.6, 4, np.eye(3), [0.0, -0.12, 0.2],
                   rectangle(-0.0375, 0.0375, -0.065, 0.065)),
        rung_grasp(2, 0, n, [0.0, 0.2, 1.6]),
        rung_grasp(3, 0, 8, [0.0, -0.2, 1.4]),
    ]
    c.append(rung_grasp(3, 14, n, [0.0, -0.2, 1.8]))
    c[-1].limb = 3
    solve_case("paper_C_switches", n, dt, DEFAULT, rest([-0.3, 0.0, 1.0]),
               still_refs(n, [-0.3, 0.0, 1.0], [0.0, 0.0, 0.2]), c, out)
    solve_case("paper_C_N10", 10, 0.3, DEFAULT, rest([-0.3, 0.0, 1.0]),
               still_refs(10, [-0.3, 0.0, 1.0], [0.0, 0.0, 0.2]), c[:4], out)


def random_contact(limb, n):
    k0 = int(rng.integers(0, n))
    k1 = int(rng.integers(k0 + 1, n + 1))
    if rng.uniform() < 0.4:
        k0, k1 = 0, n
    rot = rot_zyx(*rng.uniform(-0.6, 0.6, size=3))
    pos = rng.uniform([-0.4, -0.4, -0.1], [0.4, 0.4, 1.6])
    mu = float(rng.uniform(0.2, 1.2))
    ridges = int(rng.integers(3, 7))
    if rng.uniform() < 0.6:
        x0, y0 = rng.uniform(-0.15, -0.02, size=2)
        x1, y1 = rng.uniform(0.02, 0.15, size=2)
        return ContactDef(0, limb, k0, k1, mu, ridges, rot, pos, rectangle(x0, x1, y0, y1))
    nv = int(rng.integers(1, 6))
    verts, frames = [], []
    for _ in range(nv):
        verts.append(rng.uniform(-0.05, 0.05, size=3))
        frames.append(rot_zyx(*rng.uniform(-np.pi, np.pi, size=3)))
    return ContactDef(1, limb, k0, k1, mu, ridges, rot, pos, verts, frames)


def random_cases(out, count):
    for i in range(count):
        n = int(rng.integers(1, 13))
        dt = float(rng.uniform(0.03, 0.4))
        prm = dict(DEFAULT)
        prm["mass"] = float(rng.uniform(20.0, 120.0))
        prm["inertia"] = list(rng.uniform(1.0, 20.0, size=3))
        for key in ("qlp", "qlw", "rl", "qap", "qaw", "ra", "eps"):
            prm[key] = float(DEFAULT[key] * 10.0 ** rng.uniform(-1.5, 1.5))
        com = rng.uniform([-0.2, -0.2, 0.6], [0.2, 0.2, 1.1])
        init = {"com": com, "com_vel": rng.normal(scale=0.2, size=3),
                "com_acc": rng.normal(scale=0.5, size=3),
                "euler": rng.normal(scale=0.1, size=3),
                "euler_rate": rng.normal(scale=0.2, size=3),
                "euler_acc": rng.normal(scale=0.5, size=3)}
        refs = {"com": [], "euler": [], "wrench": []}
        for k in range(n):
            refs["com"].append(com + rng.normal(scale=0.1, size=3))
            refs["euler"].append(rng.normal(scale=0.1, size=3))
            refs["wrench"].append(rng.normal(scale=[20, 20, 50, 5, 5, 5]))
        contacts = [random_contact(limb, n) for limb in range(int(rng.integers(1, 5)))]
        solve_case(f"random_{i}", n, dt, prm, init, refs, contacts, out)


def main():
    out = ["# Generated by scripts/gen_mpc_fixture.py (scipy.optimize.nnls); do not edit."]
    paper_cases(out)
    random_cases(out, 12)
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    with open(OUT, "w", encoding="utf-8") as f:
        f.write("\n".join(out) + "\n")
    print("wrote", os.path.relpath(OUT, ROOT))


if __name__ == "__main__":
    main()
