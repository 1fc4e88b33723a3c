#!/usr/bin/python3
"""Sec. V-G on the humanoid in MuJoCo: each motion with the preview planner (the paper's method),
with the constrained centroidal MPC in its place (mcpc-sim --planner mpc) and with the MPC feeding
the preview planner's references (mcpc-sim --mpc-rate, the paper's future work; docs/mpc.md),
printed as markdown tables with the paper's figures beside ours.

    scripts/mpc_table.py [--sim build/tools/mcpc-sim] [--modes LIST] [--jobs 2] [--push]
                         [MOTION ...]

MOTION: names under examples/motions (default: handrail_stairs ladder walk_flat
hands_support_swing). --modes: comma-separated runs per motion (default
"preview,mpc,mpc@50,mpc+preview@20"): "preview"; "mpc" (the MPC planner replanned every 2 ms
control period), "mpc@HZ" (at HZ); "mpc+preview@HZ" (the hierarchical scheme at HZ).

Table 1 (Sec. V-G): means over the run of the projection error of the planned and of the desired
resultant wrench (|w^p - w^p'|, |w^d - G lambda|; force / moment), of |dw| (eq. 11), |c''^d| and
|I alpha'^d|; the planner stage's time per control cycle p50 / max and its total against the
simulated time (the preview planner's pull and step, or the MPC planner's plan() with its
solves); the centroidal control's time per cycle p50 (Table IV's "Total control"); MPC solves.
Table 2: outcome, tilt and CoM errors, for every mode.

--push: also the largest CoM velocity change survived on walk_flat (push at 3.5 s, in the right
foot's swing; forward +x and sideways +y) per mode, by the bisection of scripts/push_study.py
(|dv| in [0, 1.2] m/s to 1 cm/s, "survived" = mcpc-sim's exit status 0).
"""
import argparse
import concurrent.futures
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Sec. V-G (mean projection errors, force N / moment N m) and Sec. V-E (Table IV: the centroidal
# control per cycle, motions B and C of Fig. 4; [5]: 20 ms per update; the MPC "took more than
# twice as long as the motion duration"). "n.s.d.": "no significant differences were found in
# the scale of feedback wrench (11), CoM acceleration, and angular momentum".
PAPER = {
    "handrail_stairs": {
        "preview": ("2.2 / 4.4", "3.7 / 4.7", "n.s.d.", "-", "-", "186 us"),
        "mpc": ("0 / 0", "0.42 / 0.52", "n.s.d.", "20 ms ([5])", "> 2 x the motion", "-"),
    },
    "ladder": {
        "preview": ("0 / 0", "9.0 / 8.7", "n.s.d.", "-", "-", "409 us"),
        "mpc": ("0 / 0", "9.3 / 9.1", "n.s.d.", "20 ms ([5])", "> 2 x the motion", "-"),
    },
}


def mode_args(mode):
    """mcpc-sim flags of a mode, and its label."""
    if mode == "preview":
        return [], "preview"
    if mode == "mpc":
        return ["--planner", "mpc"], "MPC (500 Hz)"
    if mode.startswith("mpc@"):
        hz = float(mode[4:])
        return ["--planner", "mpc", "--mpc-rate", "%g" % hz], "MPC (%g Hz)" % hz
    if mode.startswith("mpc+preview@"):
        hz = float(mode[len("mpc+preview@"):])
        return ["--mpc-rate", "%g" % hz], "MPC %g Hz + preview" % hz
    sys.exit(f"mpc_table: unknown mode '{mode}' (preview, mpc, mpc@HZ, mpc+preview@HZ)")


def run(sim, motion, args, out):
    cmd = [sim, os.path.join(ROOT, "examples", "motions", motion + ".yaml"), "--out", out,
           "--no-plots"] + args
    p = subprocess.run(cmd, capture_output=True, text=True, check=False)
    try:
        return json.loads(p.stdout)
    except json.JSONDecodeError:
        return {"outcome": "error: " + (p.stderr.strip().splitlines() or ["?"])[-1]}


def largest_push(sim, args, direction, out):
    motion = os.path.join(ROOT, "examples", "motions", "walk_flat.yaml")
    lo, hi = 0.0, 1.2
    while hi - lo > 0.01:
        v = 0.5 * (lo + hi)
        cmd = [sim, motion, "--out", out, "--no-plots", "--push",
               "3.5,%g,%g" % (v * direction[0], v * direction[1])] + args
        ok = subprocess.run(cmd, capture_output=True, text=True, check=False).returncode == 0
        lo, hi = (v, hi) if ok else (lo, v)
    return lo


def fmt(x, scale=1.0, digits=2):
    return "-" if x is None else f"{scale * x:.{digits}f}"


def pair(d, a, b, digits=3):
    return f"{fmt(d.get(a), 1, digits)} / {fmt(d.get(b), 1, digits)}"


def us(x):
    """A time in us, as us below 1 ms and as ms above."""
    if x is None:
        return "-"
    return f"{x:.0f} us" if x < 1000 else f"{x / 1000:.1f} ms"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sim", default=os.path.join(ROOT, "build", "tools", "mcpc-sim"))
    ap.add_argument("--modes", default="preview,mpc,mpc@50,mpc+preview@20")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--push", action="store_true", help="also the push bisection on walk_flat")
    ap.add_argument("motions", nargs="*",
                    default=["handrail_stairs", "ladder", "walk_flat", "hands_support_swing"])
    args = ap.parse_args()
    if not os.path.exists(args.sim):
        sys.exit(f"mpc_table: {args.sim} not found (build the mcpc-sim target)")
    modes = [(m,) + mode_args(m) for m in args.modes.split(",")]
    with tempfile.TemporaryDirectory() as tmp:
        jobs = {}
        with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
            for m in args.motions:
                for i, (mode, flags, _) in enumerate(modes):
                    out = os.path.join(tmp, f"{m}_{i}")
                    jobs[(m, mode)] = pool.submit(run, args.sim, m, flags, out)
        results = {k: f.result() for k, f in jobs.items()}
        pushes = {}
        if args.push:
            with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
                for name, d in (("forward", (1, 0)), ("sideways", (0, 1))):
                    for i, (mode, flags, _) in enumerate(modes):
                        out = os.path.join(tmp, f"push_{name}_{i}")
                        pushes[(name, mode)] = pool.submit(largest_push, args.sim, flags, d, out)
            pushes = {k: f.result() for k, f in pushes.items()}

    print("| motion | planner | planned proj. f / n [N, Nm] | desired proj. f / n [N, Nm] | "
          "mean \\|dw\\| f / n [N, Nm] | mean \\|c''^d\\| [m/s²] | mean \\|I alpha'^d\\| "
          "[N m s] | planner time p50 / max | planner total / sim time | centroidal control p50 "
          "| MPC solves (failed) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for m in args.motions:
        for mode, _, label in modes:
            r = results[(m, mode)]
            pe = r.get("projection_error", {})
            c = r.get("centroidal", {})
            pl = c.get("planner_us", {})
            mpc = r.get("mpc", {})
            solves = "-" if not mpc.get("updates") else \
                f"{mpc.get('updates')} ({mpc.get('failures')})"
            total = "-" if pl.get("total_s") is None else \
                f"{pl['total_s']:.2f} s / {fmt(r.get('sim_time'), 1, 1)} s"
            print(f"| {m} | {label} | {pair(pe, 'planned_force', 'planned_moment', 4)} | "
                  f"{pair(pe, 'desired_force', 'desired_moment', 4)} | "
                  f"{pair(c, 'feedback_force', 'feedback_moment', 1)} | "
                  f"{fmt(c.get('com_acceleration'), 1, 3)} | "
                  f"{fmt(c.get('angular_momentum'), 1, 3)} | "
                  f"{us(pl.get('p50'))} / {us(pl.get('max'))} | {total} | "
                  f"{us(c.get('control_p50_us'))} | {solves} |")
        for kind in ("preview", "mpc"):
            p = PAPER.get(m, {}).get(kind)
            if p:
                label = "**paper**: " + ("preview" if kind == "preview" else "MPC [5]")
                print(f"| {m} | {label} | {p[0]} | {p[1]} | {p[2]} | {p[2]} | {p[2]} | {p[3]} | "
                      f"{p[4]} | {p[5]} | - |")
    print()
    print("| motion | planner | outcome | max tilt | max \\|c - c^d\\| | final \\|c - c^ref\\| | "
          "not-ok cycles | whole-body update p50 / max | MPC max KKT error |")
    print("|---|---|---|---|---|---|---|---|---|")
    for m in args.motions:
        for mode, _, label in modes:
            r = results[(m, mode)]
            up = r.get("update_us", {})
            mpc = r.get("mpc", {})
            kkt = mpc.get("max_kkt_error")
            outcome = r.get("outcome")
            if r.get("fell"):
                outcome += f" ({r.get('fall_reason')} at {r.get('fall_time')} s)"
            print(f"| {m} | {label} | {outcome} | {fmt(r.get('max_tilt_deg'))}° | "
                  f"{fmt(r.get('max_com_error'), 1e3, 1)} mm | "
                  f"{fmt(r.get('final_com_error'), 1e3, 1)} mm | {r.get('not_ok_cycles')} | "
                  f"{us(up.get('p50'))} / {us(up.get('max'))} | "
                  f"{'-' if not kkt else f'{kkt:.1e}'} |")
    if pushes:
        print()
        print("| walk_flat, push at 3.5 s | " + " | ".join(label for _, _, label in modes) + " |")
        print("|---|" + "---|" * len(modes))
        for name in ("forward", "sideways"):
            print(f"| {name} | " +
                  " | ".join(f"{pushes[(name, mode)]:.2f} m/s" for mode, _, _ in modes) + " |")


if __name__ == "__main__":
    main()
