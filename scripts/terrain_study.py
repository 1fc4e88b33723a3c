#!/usr/bin/env python3
"""Uneven floors the controller does not know (docs/results.md, "Uneven floors").

Runs `mcpc-sim MOTION --terrain SEED,HEIGHT,TILT` for seeds 1..N and prints markdown tables:

  check   each motion on one terrain (default +-2 cm / +-3 deg), one row per seed;
  limits  the largest HEIGHT (TILT 0), the largest TILT (HEIGHT 0) and the largest scale k of
          (k HEIGHT, k TILT) that a motion survives for every seed, with and without damping
          control (--no-damping), by bisection.

A run survives when mcpc-sim reports "performed" (no fall, the whole run, final |c - c^ref| within
5 cm, every figure finite) and the base tilted at most 5 deg. For one seed the terrain scales
linearly with HEIGHT and TILT (the random draws do not depend on them), so the bisection searches
along one family of floors per seed.

  /usr/bin/python3 scripts/terrain_study.py check walk_flat walk_stairs
  /usr/bin/python3 scripts/terrain_study.py limits walk_flat
"""
import argparse
import concurrent.futures
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MAX_TILT_DEG = 5.0  # a run that tilts more did not walk "without falling"


def run(sim, motion, seed, height, tilt, damping, out_dir):
    """One mcpc-sim run: its JSON summary plus 'survived'."""
    path = os.path.join(ROOT, "examples", "motions", motion + ".yaml")
    cmd = [sim, path, "--out", out_dir, "--no-plots", "--terrain",
           "%d,%.6g,%.6g" % (seed, height, tilt)]
    if not damping:
        cmd.append("--no-damping")
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    if p.returncode == 2 or not p.stdout.strip():
        sys.exit("terrain_study: %s failed with status %d" % (" ".join(cmd), p.returncode))
    r = json.loads(p.stdout)
    tilt_ok = r["max_tilt_deg"] is not None and r["max_tilt_deg"] <= MAX_TILT_DEG
    r["survived"] = p.returncode == 0 and tilt_ok
    return r


class Runner:
    def __init__(self, sim, jobs):
        self.sim = sim
        self.jobs = jobs
        self.tmp = tempfile.mkdtemp(prefix="terrain_study_")

    def seeds(self, motion, seeds, height, tilt, damping, stop_at_failure):
        """Results per seed (in order); with stop_at_failure, stops after the first failure."""
        results = {}
        with concurrent.futures.ThreadPoolExecutor(max_workers=self.jobs) as pool:
            pending = list(seeds)
            while pending:
                batch, pending = pending[:self.jobs], pending[self.jobs:]
                futures = {}
                for s in batch:
                    d = os.path.join(self.tmp, "s%d" % s)
                    os.makedirs(d, exist_ok=True)
                    futures[s] = pool.submit(run, self.sim, motion, s, height, tilt, damping, d)
                for s in batch:
                    results[s] = futures[s].result()
                if stop_at_failure and not all(results[s]["survived"] for s in batch):
                    break
        return [results[s] for s in seeds if s in results]


def fmt_fall(r):
    if r["outcome"] == "fell":
        return "fell at %.2f s (%s)" % (r["fall_time"], r["fall_reason"])
    if r["outcome"] != "performed":
        return r["outcome"]
    return "tilt above 5 deg" if not r["survived"] else "no"


def check(runner, args):
    print("| motion | seed | fell | max tilt [deg] | final \\|c - c^ref\\| [mm] | "
          "max \\|c^a_est - c\\| [mm] | peak foot force L / R [N] |")
    print("|---|---|---|---|---|---|---|")
    for motion in args.motions:
        rs = runner.seeds(motion, list(range(1, args.seeds + 1)), args.height, args.tilt,
                          not args.no_damping, False)
        for seed, r in enumerate(rs, start=1):
            pf = r["peak_normal_force"]
            print("| %s | %d | %s | %.2f | %.1f | %.1f | %.0f / %.0f |" % (
                motion, seed, fmt_fall(r), r["max_tilt_deg"], 1000 * r["final_com_error"],
                1000 * r["max_estimate_error"], pf["left_foot"], pf["right_foot"]))
        ok = sum(r["survived"] for r in rs)
        print("| %s | all | %d of %d survive | %.2f (max) | %.1f (max) | %.1f (max) | |" % (
            motion, ok, len(rs), max(r["max_tilt_deg"] for r in rs),
            1000 * max(r["final_com_error"] for r in rs),
            1000 * max(r["max_estimate_error"] for r in rs)))
        sys.stdout.flush()


def limits(runner, args):
    seeds = list(range(1, args.seeds + 1))

    def survives(motion, h, t, damping):
        rs = runner.seeds(motion, seeds, h, t, damping, True)
        ok = len(rs) == len(seeds) and all(r["survived"] for r in rs)
        first = next((s for s, r in zip(seeds, rs) if not r["survived"]), None)
        why = "" if ok else "seed %d: %s" % (first, fmt_fall(rs[seeds.index(first)]))
        print("  %s h=%.4f m t=%.3f deg damping=%s: %s %s" % (
            motion, h, t, damping, "survives" if ok else "fails", why), file=sys.stderr)
        sys.stderr.flush()
        return ok, why

    def bisect(motion, point, hi, limit, resolution, damping):
        """Largest s in [0, limit] with point(s) survived (assumed monotonic), and the failure
        just above it."""
        lo, why_hi = 0.0, ""
        while True:
            ok, why = survives(motion, *point(hi), damping)
            if not ok:
                why_hi = why
                break
            lo = hi
            if hi >= limit:
                return lo, "survives the largest allowed value"
            hi = min(limit, 2.0 * hi)
        while hi - lo > resolution:
            mid = 0.5 * (lo + hi)
            ok, why = survives(motion, *point(mid), damping)
            if ok:
                lo = mid
            else:
                hi, why_hi = mid, why
        return lo, "fails at %.4g: %s" % (hi, why_hi)

    print("| motion | damping control | largest HEIGHT (TILT 0) [mm] | largest TILT (HEIGHT 0) "
          "[deg] | largest k of (k %.0f mm, k %.0f deg) |" % (1000 * args.height, args.tilt))
    print("|---|---|---|---|---|")
    notes = []
    for motion in args.motions:
        for damping in (True, False):
            h, why_h = bisect(motion, lambda s: (s, 0.0), 0.04, 0.2, 0.001, damping)
            t, why_t = bisect(motion, lambda s: (0.0, s), 4.0, 30.0, 0.25, damping)
            k, why_k = bisect(motion, lambda s: (s * args.height, s * args.tilt), 1.0,
                              min(0.2 / args.height, 30.0 / args.tilt), 0.05, damping)
            label = "on (Table II)" if damping else "off (K_f = 0)"
            print("| %s | %s | %.0f | %.2f | %.2f (%.0f mm, %.1f deg) |" % (
                motion, label, 1000 * h, t, k, 1000 * k * args.height, k * args.tilt))
            sys.stdout.flush()
            notes.append("%s, damping %s: height %s; tilt %s; scale %s" % (
                motion, "on" if damping else "off", why_h, why_t, why_k))
    print()
    for n in notes:
        print("- " + n)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("mode", choices=["check", "limits"])
    ap.add_argument("motions", nargs="+", help="names under examples/motions")
    ap.add_argument("--sim", default=os.path.join(ROOT, "build", "tools", "mcpc-sim"))
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--height", type=float, default=0.02, help="[m] (check; limits: the k scale)")
    ap.add_argument("--tilt", type=float, default=3.0, help="[deg] (check; limits: the k scale)")
    ap.add_argument("--no-damping", action="store_true", help="check: damping control off")
    ap.add_argument("--jobs", type=int, default=1, help="runs in parallel")
    args = ap.parse_args()
    if not os.path.exists(args.sim):
        sys.exit("terrain_study: %s not found (cmake --build build --target mcpc-sim)" % args.sim)
    runner = Runner(args.sim, max(1, args.jobs))
    (check if args.mode == "check" else limits)(runner, args)


if __name__ == "__main__":
    main()
