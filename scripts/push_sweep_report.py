#!/usr/bin/python3
"""Markdown tables from a push sweep's table (docs/sweeps.md, "A sweep of 2,048 runs").

    /usr/bin/python3 scripts/push_sweep_report.py TABLE.csv [--refine REFINE.csv]
        [--summary SUMMARY.json]

Prints the survived-push boundary (mcpc_sweep.plot.boundaries: the largest push speed below
which every run survived) per direction for each push time and stabilizer setting, the weakest
direction of each, the run counts and outcomes, the per-run cost from the table's run_s and
wall_s, and with --refine the boundary of the 1 cm/s refinement per direction. Needs the
mcpc_sweep package on PYTHONPATH (build/python). NaN metrics stay NaN; a run that did not finish
(crashed, timeout) makes its direction's boundary NaN.
"""
import argparse
import json
import math
import statistics
import sys

from mcpc_sweep.plot import boundaries, survived
from mcpc_sweep.table import number, read_rows


def fmt(v):
    return "NaN" if not math.isfinite(v) else f"{v:.2f}"


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("table")
    p.add_argument("--refine")
    p.add_argument("--summary", help="the sweep's JSON summary (mcpc-sweep's stdout)")
    a = p.parse_args(argv)
    rows = read_rows(a.table)
    if not rows:
        print(f"{a.table}: no runs", file=sys.stderr)
        return 2
    statuses = {}
    for r in rows:
        statuses[r["status"]] = statuses.get(r["status"], 0) + 1
    performed = sum(1 for r in rows if survived(r))
    print(f"{len(rows)} runs: statuses {statuses}; {performed} survived, "
          f"{len(rows) - performed} not")
    run_s = [number(r["run_s"]) for r in rows if r["status"] == "ok"]
    over = [number(r["wall_s"]) - number(r["run_s"]) for r in rows if r["status"] == "ok"]
    if run_s:
        print(f"run_s mean {statistics.mean(run_s):.3f} s, median {statistics.median(run_s):.3f} s;"
              f" wall_s - run_s mean {statistics.mean(over):.4f} s "
              f"({100 * statistics.mean(over) / statistics.mean(run_s):.1f} %)")
    if a.summary:
        s = json.load(open(a.summary))
        print(f"sweep: wall {s['wall_s']:.0f} s, {s['runs_per_s']:.3f} runs/s, "
              f"mean run {s['mean_run_s']:.3f} s, mean overhead {s['mean_overhead_s']:.4f} s")
    by_stab = {}
    for r in rows:
        by_stab.setdefault(r.get("stabilizer", ""), []).append(r)
    for stab, part in by_stab.items():
        b = boundaries(part)
        labels = list(b)
        by_dir = {l: dict(b[l]) for l in labels}
        dirs = sorted({d for l in labels for d in by_dir[l]})
        print(f"\nstabilizer={stab}: largest survived push [m/s] (grid step "
              f"{_step(part):.2f} m/s)\n")
        print("| direction [deg] | " + " | ".join(labels) + " |")
        print("|---|" + "---|" * len(labels))
        for d in dirs:
            print(f"| {d:g} | " + " | ".join(fmt(by_dir[l].get(d, math.nan)) for l in labels)
                  + " |")
        print("| weakest | " + " | ".join(_weakest(b[l]) for l in labels) + " |")
    if a.refine:
        ref = read_rows(a.refine)
        b = boundaries(ref)
        print("\nrefinement (1 cm/s): " + "; ".join(
            f"{label}: " + ", ".join(f"{d:g} deg {fmt(v)}" for d, v in pts)
            for label, pts in b.items()))
    return 0


def _step(rows):
    v = sorted({number(r["push_speed"]) for r in rows})
    return min(b - a for a, b in zip(v, v[1:])) if len(v) > 1 else math.nan


def _weakest(pts):
    finite = [(v, d) for d, v in pts if math.isfinite(v)]
    if not finite:
        return "NaN"
    v = min(x for x, _ in finite)
    return f"{fmt(v)} at " + ", ".join(f"{d:g}" for x, d in finite if x == v)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
