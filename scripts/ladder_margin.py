#!/usr/bin/python3
"""Closed-loop margins of the ladder's one-hand phases (issue 28), full body with mcpc-sim.

    /usr/bin/python3 scripts/ladder_margin.py [--sim build/tools/mcpc-sim] [--motion FILE]

For the shipped ladder (or --motion) it finds, by bisection on whether the run ends standing:
  - the largest CoM velocity change survived when pushed in the middle of the right hand's first
    swing (the left hand alone holds), backward (away from the ladder) and sideways;
  - the fastest uniform timing survived (the smallest --retime factor: shorter one-hand phases,
    faster swings), and the slowest (the longest one-hand phases), up to 2.5.
A bisection assumes the outcome is monotonic in the parameter; it reports the bracket.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def stands(sim, motion, extra):
    with tempfile.TemporaryDirectory() as d:
        r = subprocess.run([sim, motion, "--out", d, "--no-plots"] + extra, capture_output=True,
                           text=True)
    if r.returncode not in (0, 1, 3, 4):  # mcpc-sim: 2 is bad input
        raise SystemExit(r.stderr)
    d = json.loads(r.stdout)
    return not d["fell"] and not d.get("diverged", False)


def bisect(ok, lo, hi, steps):
    """ok(lo) is assumed true; returns the bracket [last ok, first failing] after `steps`."""
    if ok(hi):
        return hi, None
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        if ok(mid):
            lo = mid
        else:
            hi = mid
    return lo, hi


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sim", default=os.path.join(ROOT, "build", "tools", "mcpc-sim"))
    ap.add_argument("--motion", default=os.path.join(ROOT, "examples", "motions", "ladder.yaml"))
    ap.add_argument("--steps", type=int, default=5)
    args = ap.parse_args()
    doc = yaml.safe_load(open(args.motion))
    swing = [p for p in doc["limbs"]["right_hand"] if "swing" in p][0]
    t_push = 0.5 * (float(swing["start"]) + float(swing["end"]))
    c = doc["reference"]["ladder_forward"]
    n = (c[0] ** 2 + c[1] ** 2) ** 0.5
    back = (-c[0] / n, -c[1] / n)
    side = (-c[1] / n, c[0] / n)
    if not stands(args.sim, args.motion, []):
        print("the motion itself falls: no margin")
        return 1
    for label, (dx, dy) in (("backward", back), ("sideways", side)):
        def ok(v, dx=dx, dy=dy):
            return stands(args.sim, args.motion,
                          ["--push", "%.4f,%.4f,%.4f" % (t_push, v * dx, v * dy)])
        lo, hi = bisect(ok, 0.0, 0.8, args.steps)
        print("push %-8s at %.2f s: survives %.3f m/s, falls at %s" %
              (label, t_push, lo, "%.3f m/s" % hi if hi is not None else "none up to 0.8"))

    def retimed(f):
        with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as tmp:
            path = tmp.name
        subprocess.run([sys.executable, os.path.join(HERE, "transform_motion.py"), args.motion,
                        path, "--retime", str(f)], check=True)
        try:
            return stands(args.sim, path, [])
        finally:
            os.unlink(path)
    lo, hi = bisect(lambda f: retimed(1.0 / f), 1.0, 2.0, args.steps)  # speed-up factor
    print("faster timing: survives x%.3f, falls at %s" %
          (1.0 / lo, "x%.3f" % (1.0 / hi) if hi is not None else "none down to x0.5"))
    lo, hi = bisect(retimed, 1.0, 2.5, args.steps)
    print("slower timing: survives x%.3f, falls at %s" %
          (lo, "x%.3f" % hi if hi is not None else "none up to x2.5"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
