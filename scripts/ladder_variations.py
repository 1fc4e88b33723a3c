#!/usr/bin/python3
"""Runs the ladder the repo does not ship (issue 28, docs/results.md) full body with mcpc-sim.

    /usr/bin/python3 scripts/ladder_variations.py [--sim build/tools/mcpc-sim] [--jobs 2]
        [--only NAME,NAME] [--out DIR] [--markdown]

Variations of examples/motions/ladder.yaml, made by scripts/transform_motion.py:
  - the whole scene turned by 0, 45, ..., 315 deg about the vertical and moved 1000 m away,
  - every time scaled by 0.8, 1.2, 1.5 (phases, settle times, the hold at the end),
  - four-rung climbs with rung spacings 0.18 and 0.25 m (gen_motions.ladder).
Prints one line per run (fall or not, max base tilt, final |c - c^ref|) and, with --markdown, the
table of docs/results.md. Exit status 1 when a run falls or breaks the issue's bounds (tilt
<= 5 deg, final CoM within 5 cm).
"""
import argparse
import concurrent.futures
import json
import math
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
LADDER = os.path.join(ROOT, "examples", "motions", "ladder.yaml")
TRANSFORM = os.path.join(HERE, "transform_motion.py")
MAX_TILT_DEG = 5.0
MAX_FINAL_COM = 0.05


def variations():
    v = []
    for k in range(8):
        yaw = 45 * k
        a = math.radians(yaw + 30)  # 1000 m from the origin, in a direction that is not an axis
        v.append(("yaw %d deg, 1000 m away" % yaw,
                  ["--yaw=%d" % yaw,
                   "--translate=%.6f,%.6f,0" % (1000 * math.cos(a), 1000 * math.sin(a))]))
    for f in (0.8, 1.2, 1.5):
        v.append(("timing x%.1f" % f, ["--retime", str(f)]))
    for s in (0.18, 0.25):
        v.append(("4 rungs, %d mm spacing" % round(1000 * s), ["--ladder", "%s,4" % s]))
    return v


def run(sim, label, args, workdir):
    name = "".join(c if c.isalnum() else "_" for c in label)
    path = os.path.join(workdir, name + ".yaml")
    cmd = [sys.executable, TRANSFORM] + ([LADDER] if "--ladder" not in args else []) + [path]
    subprocess.run(cmd + args, check=True)
    out = subprocess.run([sim, path, "--out", os.path.join(workdir, name), "--no-plots"],
                         capture_output=True, text=True)
    if out.returncode not in (0, 1, 3, 4):  # mcpc-sim: 2 is bad input
        return label, None, out.stderr.strip()
    return label, json.loads(out.stdout), ""


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sim", default=os.path.join(ROOT, "build", "tools", "mcpc-sim"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--only", default="", help="comma-separated substrings of the labels")
    ap.add_argument("--out", default=None, help="keep the files and logs here")
    ap.add_argument("--markdown", action="store_true")
    args = ap.parse_args()
    todo = variations()
    if args.only:
        keys = args.only.split(",")
        todo = [t for t in todo if any(k in t[0] for k in keys)]
    workdir = args.out or tempfile.mkdtemp(prefix="mcpc_ladder_")
    os.makedirs(workdir, exist_ok=True)
    results = {}
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        futures = [pool.submit(run, args.sim, label, a, workdir) for label, a in todo]
        for f in concurrent.futures.as_completed(futures):
            label, r, err = f.result()
            results[label] = (r, err)
    bad = False
    rows = []
    for label, _ in todo:
        r, err = results[label]
        if r is None:
            rows.append((label, "error: " + err, "", ""))
            bad = True
            continue
        if r.get("diverged"):
            fell = "simulation diverged"
        elif r["fell"]:
            fell = "fell at %.2f s (%s)" % (r["fall_time"], r["fall_reason"])
        else:
            fell = "no"
        ok = fell == "no" and r["max_tilt_deg"] <= MAX_TILT_DEG and \
            r["final_com_error"] <= MAX_FINAL_COM
        bad = bad or not ok
        rows.append((label, fell, "%.2f" % r["max_tilt_deg"],
                     "%.1f" % (1000 * r["final_com_error"])))
    if args.markdown:
        print("| Variation | Fall | Max tilt [deg] | Final \\|c - c^ref\\| [mm] |")
        print("|---|---|---|---|")
        for row in rows:
            print("| %s | %s | %s | %s |" % row)
    else:
        for row in rows:
            print("%-28s %-40s tilt %6s  final %6s mm" % row)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
