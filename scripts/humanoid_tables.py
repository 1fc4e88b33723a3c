#!/usr/bin/python3
"""The full-body tables of docs/results.md, regenerated with mcpc-sim (paper Sec. V, Fig. 4, Sec. V-F, V-G).

usage: /usr/bin/python3 scripts/humanoid_tables.py [BUILD_DIR] [OUT_DIR] [--jobs N]

Runs every full-body motion of examples/motions on the humanoid in MuJoCo (the controller sees
only encoders, F/T and IMU), then walk_flat and handrail_stairs again with the IK's angular
momentum task (--angular-momentum-task), and prints three Markdown tables:
  1. per motion: result, max base tilt, final |c - c^ref|, max |c - c^d|, F/T RMS per limb and
     the peak hand normal force (ground truth), against the paper's figures;
  2. Sec. V-F: mean |I_base w - I w|, |I_all qdot - I w| and |I w - I alphadot| without and
     with the angular momentum task (paper: 0.044, 3.1 -> 0.011, 0.0051 kg m^2/s);
  3. Sec. V-G: mean projection errors of the planned and the desired resultant wrenches for
     handrail_stairs and ladder (paper: 2.2 N / 4.4 N m and 0; 3.7 N / 4.7 N m and 9.0 N /
     8.7 N m).
Writes OUT_DIR/humanoid_tables.json (every run's JSON) and OUT_DIR/<motion>_filmstrip.png.
"""
import argparse
import concurrent.futures
import json
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
parser = argparse.ArgumentParser(description="full-body tables of docs/results.md")
parser.add_argument("build", nargs="?", default=os.path.join(ROOT, "build"))
parser.add_argument("out", nargs="?", default=os.path.join(ROOT, "out", "humanoid"))
parser.add_argument("--jobs", type=int, default=2, help="simulations at a time")
parser.add_argument("--from-json", help="print the tables of a saved humanoid_tables.json")
ARGS = parser.parse_args()
BUILD, OUT, JOBS = ARGS.build, ARGS.out, ARGS.jobs
SIM = os.path.join(BUILD, "tools", "mcpc-sim")
MOTIONS = ["walk_flat", "walk_stairs", "walk_ramp", "scaffold_wall", "handrail_stairs", "ladder",
           "hands_support_swing", "moving_floors"]
PAPER_FIG = {"walk_flat": "3", "walk_stairs": "-", "walk_ramp": "-", "scaffold_wall": "4A",
             "handrail_stairs": "4B", "ladder": "4C", "hands_support_swing": "4D",
             "moving_floors": "4E"}


def run(name, extra):
    motion = os.path.join(ROOT, "examples", "motions", name + ".yaml")
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [SIM, motion, "--out", tmp, "--no-plots"] + extra
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode == 2:
            return {"motion": name, "error": p.stderr.strip().splitlines()[-1]}
        r = json.loads(p.stdout.strip().splitlines()[-1])
        film = os.path.join(tmp, name + "_filmstrip.png")
        if not extra and os.path.exists(film):
            shutil.copy(film, os.path.join(OUT, name + "_filmstrip.png"))
        return r


def fmt(v, unit="", digits=1, scale=1.0):
    return ("%." + str(digits) + "f%s") % (v * scale, unit)


def main():
    if ARGS.from_json:
        with open(ARGS.from_json) as f:
            saved = json.load(f)
        plain, task = saved["runs"], saved["angular_momentum_task"]
    else:
        if not os.path.exists(SIM):
            sys.exit("no %s: build it first (cmake --build %s --target mcpc-sim)" % (SIM, BUILD))
        os.makedirs(OUT, exist_ok=True)
        jobs = [(m, []) for m in MOTIONS]
        jobs += [(m, ["--angular-momentum-task"]) for m in ("walk_flat", "handrail_stairs")]
        with concurrent.futures.ThreadPoolExecutor(max_workers=JOBS) as ex:
            results = list(ex.map(lambda j: run(*j), jobs))
        plain = {m: r for (m, e), r in zip(jobs, results) if not e}
        task = {m: r for (m, e), r in zip(jobs, results) if e}
        with open(os.path.join(OUT, "humanoid_tables.json"), "w") as f:
            json.dump({"runs": plain, "angular_momentum_task": task}, f, indent=1)

    print("| Motion | Fig. | Result | Max tilt | Final \\|c − c^ref\\| | Max \\|c − c^d\\| |"
          " F/T RMS feet L, R / hands L, R | Peak hand normal force L / R |")
    print("|---|---|---|---|---|---|---|---|")
    for m in MOTIONS:
        r = plain[m]
        if "error" in r:
            print("| `%s` | %s | cannot run: %s | | | | | |" % (m, PAPER_FIG[m], r["error"]))
            continue
        ok = (not r["fell"] and r["max_tilt_deg"] <= 5.0 and r["final_com_error"] <= 0.05)
        result = ("**passes**" if ok else
                  ("falls at %.1f s: %s" % (r["fall_time"], r["fall_reason"]) if r["fell"]
                   else "outside the bounds"))
        w = r["wrench_rms"]
        pn = r["peak_normal_force"]
        hands = "%.0f / %.0f N" % (pn["left_hand"], pn["right_hand"])
        if pn["left_hand"] == 0 and pn["right_hand"] == 0:
            hands = "-"
        print("| `%s` | %s | %s | %s | %s | %s | %.0f, %.0f / %.0f, %.0f N | %s |" % (
            m, PAPER_FIG[m], result, fmt(r["max_tilt_deg"], "°", 2),
            fmt(r["final_com_error"], " mm", 1, 1e3), fmt(r["max_com_error"], " mm", 1, 1e3),
            w["left_foot"], w["right_foot"], w["left_hand"], w["right_hand"], hands))
    print()
    print("| Sec. V-F, mean [kg m²/s] | \\|I_base ω − I ω\\| | \\|I_all q̇ − I ω\\| |"
          " with the angular momentum task: robot / IK command | \\|I ω − I α̇\\| |")
    print("|---|---|---|---|---|")
    for m in ("walk_flat", "handrail_stairs"):
        a, b = plain[m].get("angular_momentum"), task[m].get("angular_momentum")
        if a is None or b is None:
            continue
        print("| `%s` | %.3f | %.2f (IK command %.2f) | %.3f / %.3f | %.4f |" % (
            m, a["base_vs_model"], a["all_vs_model"], a["all_vs_model_commanded"],
            b["all_vs_model"], b["all_vs_model_commanded"], a["model_vs_euler_rate"]))
    print("| paper (walking and handrail stairs) | 0.044 | 3.1 | 0.011 | 0.0051 |")
    print()
    print("| Sec. V-G, mean | planned \\|w^p − w^p'\\| force / moment |"
          " desired resultant force / moment |")
    print("|---|---|---|")
    paper = {"handrail_stairs": ("2.2 N / 4.4 N m", "3.7 N / 4.7 N m"),
             "ladder": ("0 / 0", "9.0 N / 8.7 N m")}
    for m in ("handrail_stairs", "ladder"):
        p = plain[m].get("projection_error")
        if p is None:
            continue
        fell = " (until the fall)" if plain[m]["fell"] else ""
        print("| `%s`%s | %.2g N / %.2g N m | %.2g N / %.2g N m |" % (
            m, fell, p["planned_force"], p["planned_moment"], p["desired_force"],
            p["desired_moment"]))
        print("| paper, `%s` | %s | %s |" % (m, paper[m][0], paper[m][1]))


if __name__ == "__main__":
    main()
