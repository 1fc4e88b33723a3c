#!/usr/bin/python3
"""Sec. V-G on the humanoid in MuJoCo: each motion with the preview planner alone (the paper) and
with the constrained centroidal MPC feeding its references (mcpc-sim --mpc-rate, docs/mpc.md),
printed as a markdown table with the paper's figures beside ours.

    scripts/mpc_table.py [--sim build/tools/mcpc-sim] [--rate HZ] [--jobs 2] [--push] [MOTION ...]

MOTION: names under examples/motions (default: handrail_stairs ladder walk_flat
hands_support_swing). Columns from mcpc-sim's summary: outcome, mean projection error of the
planned and of the desired resultant wrench (force / moment), max tilt, max |c - c^d|, final
|c - c^ref|, the controller's update() p50 / max, and for the MPC its solves, time per solve
p50 / max and total against the simulated time.

--push: also the largest CoM velocity change survived on walk_flat (push at 3.5 s, in the right
foot's swing; forward +x and sideways +y), with and without the MPC, by the bisection of
scripts/push_study.py (|dv| in [0, 1.2] m/s to 1 cm/s, "survived" = mcpc-sim's exit status 0).
"""
import argparse
import concurrent.futures
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PAPER = {  # Sec. V-G: mean projection errors, planned / desired resultant (force N, moment N m)
    ("handrail_stairs", "preview"): "2.2 / 4.4, 3.7 / 4.7",
    ("handrail_stairs", "mpc"): "0 / 0, 0.42 / 0.52",
    ("ladder", "preview"): "0 / 0, 9.0 / 8.7",
    ("ladder", "mpc"): "0 / 0, 9.3 / 9.1",
}


def run(sim, motion, rate, out):
    cmd = [sim, os.path.join(ROOT, "examples", "motions", motion + ".yaml"), "--out", out,
           "--no-plots"]
    if rate > 0:
        cmd += ["--mpc-rate", str(rate)]
    p = subprocess.run(cmd, capture_output=True, text=True, check=False)
    try:
        return json.loads(p.stdout)
    except json.JSONDecodeError:
        return {"outcome": "error: " + (p.stderr.strip().splitlines() or ["?"])[-1]}


def largest_push(sim, rate, direction, out):
    motion = os.path.join(ROOT, "examples", "motions", "walk_flat.yaml")
    lo, hi = 0.0, 1.2
    while hi - lo > 0.01:
        v = 0.5 * (lo + hi)
        cmd = [sim, motion, "--out", out, "--no-plots", "--push",
               "3.5,%g,%g" % (v * direction[0], v * direction[1])]
        if rate > 0:
            cmd += ["--mpc-rate", str(rate)]
        ok = subprocess.run(cmd, capture_output=True, text=True, check=False).returncode == 0
        lo, hi = (v, hi) if ok else (lo, v)
    return lo


def fmt(x, scale=1.0, digits=2):
    return "-" if x is None else f"{scale * x:.{digits}f}"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sim", default=os.path.join(ROOT, "build", "tools", "mcpc-sim"))
    ap.add_argument("--rate", type=float, default=20.0)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--push", action="store_true", help="also the push bisection on walk_flat")
    ap.add_argument("motions", nargs="*",
                    default=["handrail_stairs", "ladder", "walk_flat", "hands_support_swing"])
    args = ap.parse_args()
    if not os.path.exists(args.sim):
        sys.exit(f"mpc_table: {args.sim} not found (build the mcpc-sim target)")
    with tempfile.TemporaryDirectory() as tmp:
        jobs = {}
        with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
            for m in args.motions:
                for mode, rate in (("preview", 0.0), ("mpc", args.rate)):
                    out = os.path.join(tmp, f"{m}_{mode}")
                    jobs[(m, mode)] = pool.submit(run, args.sim, m, rate, out)
        results = {k: f.result() for k, f in jobs.items()}
        pushes = {}
        if args.push:
            with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
                for name, d in (("forward", (1, 0)), ("sideways", (0, 1))):
                    for mode, rate in (("preview", 0.0), ("mpc", args.rate)):
                        out = os.path.join(tmp, f"push_{name}_{mode}")
                        pushes[(name, mode)] = pool.submit(largest_push, args.sim, rate, d, out)
            pushes = {k: f.result() for k, f in pushes.items()}
    print(f"| motion | planner | outcome | planned proj. f / n | desired proj. f / n | paper "
          f"(planned, desired) | max tilt | max \\|c - c^d\\| | final \\|c - c^ref\\| | update "
          f"p50 / max | MPC solves (failed) | MPC solve p50 / max | MPC total / sim time |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for m in args.motions:
        for mode in ("preview", "mpc"):
            r = results[(m, mode)]
            pe = r.get("projection_error", {})
            up = r.get("update_us", {})
            mpc = r.get("mpc", {})
            label = "preview" if mode == "preview" else f"MPC {args.rate:g} Hz + preview"
            mpc_cols = ("-", "-", "-")
            if mode == "mpc" and mpc:
                mpc_cols = (f"{mpc.get('updates')} ({mpc.get('failures')})",
                            f"{fmt(mpc.get('update_p50_us'), 1, 0)} / "
                            f"{fmt(mpc.get('update_max_us'), 1, 0)} us",
                            f"{fmt(mpc.get('total_s'), 1, 3)} s / {fmt(r.get('sim_time'), 1, 1)} s")
            print(f"| {m} | {label} | {r.get('outcome')} | "
                  f"{fmt(pe.get('planned_force'), 1, 3)} N / {fmt(pe.get('planned_moment'), 1, 3)} Nm | "
                  f"{fmt(pe.get('desired_force'), 1, 3)} N / {fmt(pe.get('desired_moment'), 1, 3)} Nm | "
                  f"{PAPER.get((m, mode), '-')} | {fmt(r.get('max_tilt_deg'))}° | "
                  f"{fmt(r.get('max_com_error'), 1e3, 1)} mm | "
                  f"{fmt(r.get('final_com_error'), 1e3, 1)} mm | "
                  f"{fmt(up.get('p50'), 1, 1)} / {fmt(up.get('max'), 1, 0)} us | "
                  f"{mpc_cols[0]} | {mpc_cols[1]} | {mpc_cols[2]} |")
    if pushes:
        print()
        print("| walk_flat, push at 3.5 s | preview | MPC %g Hz + preview |" % args.rate)
        print("|---|---|---|")
        for name in ("forward", "sideways"):
            print(f"| {name} | {pushes[(name, 'preview')]:.2f} m/s | "
                  f"{pushes[(name, 'mpc')]:.2f} m/s |")


if __name__ == "__main__":
    main()
