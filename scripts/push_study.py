#!/usr/bin/python3
"""Largest CoM velocity change the humanoid survives, by bisection with mcpc-sim.

usage: /usr/bin/python3 scripts/push_study.py [BUILD_DIR] [OUT_DIR]

For standing (two feet, 4 s) and walking (walk_flat, the push in the right foot's swing at 3.5 s),
for a push forward (+x), backward (-x) and sideways (+y, toward the left foot), with the
centroidal feedback on and off (--no-feedback): bisection on |dv| in [0, 1.2] m/s to 1 cm/s.
"Survived" is mcpc-sim's verdict (exit 0: no fall, the motion ends standing). Also runs the
three walks with the controller's mass off by -10 % and +10 % and with sensor noise. Writes
OUT_DIR/push_study.json and OUT_DIR/push_study.png.
"""
import json
import os
import subprocess
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BUILD = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build")
OUT = sys.argv[2] if len(sys.argv) > 2 else os.path.join(ROOT, "out")
SIM = os.path.join(BUILD, "tools", "mcpc-sim")

STAND = """name: stand
description: "standing in double support"
defaults: {mu: 0.6, margin: 0.01, size: [0.24, 0.14]}
reference: {rule: support_centre, vertical_offset: 0.95}
contacts:
  lf0: {position: [0, 0.1, 0]}
  rf0: {position: [0, -0.1, 0]}
limbs:
  left_foot:
    - {start: 0, end: 4, contact: lf0}
  right_foot:
    - {start: 0, end: 4, contact: rf0}
"""


def run(motion, extra, out_dir):
    cmd = [SIM, motion, "--out", out_dir, "--no-plots"] + extra
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode == 2:
        sys.exit("mcpc-sim failed: %s\n%s" % (" ".join(cmd), p.stderr))
    return p.returncode == 0, json.loads(p.stdout.strip().splitlines()[-1])


def largest_push(motion, t, direction, feedback, out_dir):
    lo, hi = 0.0, 1.2
    while hi - lo > 0.01:
        v = 0.5 * (lo + hi)
        extra = ["--push", "%g,%g,%g" % (t, v * direction[0], v * direction[1])]
        if not feedback:
            extra.append("--no-feedback")
        ok, _ = run(motion, extra, out_dir)
        lo, hi = (v, hi) if ok else (lo, v)
    return lo


def main():
    os.makedirs(OUT, exist_ok=True)
    tmp = tempfile.mkdtemp(prefix="mcpc_push_")
    stand = os.path.join(tmp, "stand.yaml")
    with open(stand, "w") as f:
        f.write(STAND)
    walk = os.path.join(ROOT, "examples", "motions", "walk_flat.yaml")
    cases = {"standing": (stand, 0.5), "walking": (walk, 3.5)}
    directions = {"forward": (1, 0), "backward": (-1, 0), "sideways": (0, 1)}
    result = {"push": {}, "model_error": {}}
    for case, (motion, t) in cases.items():
        for name, d in directions.items():
            for fb in (True, False):
                key = "%s/%s/%s" % (case, name, "stabilizer" if fb else "no stabilizer")
                result["push"][key] = largest_push(motion, t, d, fb, tmp)
                print("%-40s %.2f m/s" % (key, result["push"][key]), flush=True)
    for m in ("walk_flat", "walk_stairs", "walk_ramp"):
        path = os.path.join(ROOT, "examples", "motions", m + ".yaml")
        for label, extra in (("mass -10 %", ["--mass-error", "-0.1"]),
                             ("mass +10 %", ["--mass-error", "0.1"]),
                             ("sensor noise", ["--noise"]),
                             ("no stabilizer", ["--no-feedback"])):
            ok, summary = run(path, extra, tmp)
            result["model_error"]["%s/%s" % (m, label)] = summary
            print("%-12s %-14s fell %-5s tilt %.2f deg final %.4f m" % (
                m, label, summary["fell"], summary["max_tilt_deg"], summary["final_com_error"]),
                flush=True)
    with open(os.path.join(OUT, "push_study.json"), "w") as f:
        json.dump(result, f, indent=1)

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, case in zip(axes, cases):
        names = list(directions)
        on = [result["push"]["%s/%s/stabilizer" % (case, n)] for n in names]
        off = [result["push"]["%s/%s/no stabilizer" % (case, n)] for n in names]
        x = range(len(names))
        ax.bar([i - 0.2 for i in x], on, 0.4, label="stabilizer on (eq. 11)")
        ax.bar([i + 0.2 for i in x], off, 0.4, label="stabilizer off")
        ax.set_xticks(list(x))
        ax.set_xticklabels(names)
        ax.set_title(case + (" (push at 0.5 s)" if case == "standing" else
                             " (push at 3.5 s, single support)"))
        ax.grid(axis="y", alpha=0.3)
    axes[0].set_ylabel("largest CoM velocity change survived [m/s]")
    axes[0].legend()
    fig.suptitle("mcpc humanoid in MuJoCo, controller on encoders, F/T and IMU only")
    fig.tight_layout()
    fig.savefig(os.path.join(OUT, "push_study.png"), dpi=90)


if __name__ == "__main__":
    main()
