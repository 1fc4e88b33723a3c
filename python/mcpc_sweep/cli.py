"""mcpc-sweep: runs a sweep spec (docs/sweeps.md) into a table, or plots a table.

usage: mcpc-sweep SPEC.yaml [--out TABLE.csv] [--workers N] [--scheduler ADDRESS]
                            [--retry-failed] [--max-runs N] [--dry-run] [--quiet]
       mcpc-sweep plot TABLE.csv OUT.png [--title TITLE] [--panels COLUMN]
                                          [--against AXIS [--by COLUMNS]]
       mcpc-sweep tune SPEC.yaml [--out TABLE.csv] [--workers N] [--scheduler ADDRESS]
                                 [--budget RUNS] [--dry-run] [--quiet]

Exit status: 0 done (whatever the runs' outcomes), 2 a bad spec or command line, 130
interrupted (Ctrl-C; the table keeps the finished runs).
"""
import argparse
import json
import os
import sys


def _run(argv):
    p = argparse.ArgumentParser(prog="mcpc-sweep",
                                description="Runs a sweep spec (docs/sweeps.md).")
    p.add_argument("spec")
    p.add_argument("--out", help="the table (default: SPEC's name with .csv, here)")
    p.add_argument("--workers", type=int, help="local worker processes (default os.cpu_count())")
    p.add_argument("--scheduler", help="a Dask scheduler address (tcp://host:8786) instead")
    p.add_argument("--retry-failed", action="store_true",
                   help="redo the table's crashed and timed-out runs")
    p.add_argument("--max-runs", type=int, help="run at most N of the runs left")
    p.add_argument("--dry-run", action="store_true", help="check the spec, count its runs")
    p.add_argument("--quiet", action="store_true", help="no line per run on stderr")
    a = p.parse_args(argv)
    from . import SpecError, engine, expand, load_spec, sweep

    engine.pin_threads()
    try:
        spec = load_spec(a.spec)
    except (SpecError, OSError) as e:
        print(f"mcpc-sweep: {a.spec}: {e}", file=sys.stderr)
        return 2
    out = a.out or os.path.splitext(os.path.basename(a.spec))[0] + ".csv"
    if a.dry_run:
        print(json.dumps({"spec": a.spec, "runs": len(expand(spec)), "out": out}))
        return 0
    if a.workers is not None and a.workers < 1:
        print("mcpc-sweep: --workers: must be >= 1", file=sys.stderr)
        return 2

    def progress(rec):
        if not a.quiet:
            print(f"run {rec['run']} {rec['status']} {rec['wall_s']:.2f} s"
                  + (f": {rec['error']}" if rec["error"] else ""), file=sys.stderr)

    try:
        summary = sweep(spec, out, workers=a.workers, scheduler=a.scheduler,
                        retry_failed=a.retry_failed, max_runs=a.max_runs, progress=progress)
    except ValueError as e:  # a table of another spec
        print(f"mcpc-sweep: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"mcpc-sweep: interrupted; {out} keeps the finished runs, run again to resume",
              file=sys.stderr)
        return 130
    summary["out"] = out
    print(json.dumps(summary))
    return 0


def _plot(argv):
    p = argparse.ArgumentParser(prog="mcpc-sweep plot",
                                description="Polar map of the survived push per direction.")
    p.add_argument("table")
    p.add_argument("out")
    p.add_argument("--title")
    p.add_argument("--against", metavar="AXIS",
                   help="the success rate against AXIS (e.g. mass_error) instead of the map")
    p.add_argument("--panels", metavar="COLUMN",
                   help="the map: one panel per value of COLUMN (e.g. stabilizer)")
    p.add_argument("--by", metavar="COLUMNS",
                   help="with --against: the series, comma-separated columns (default: every "
                        "other varying parameter); the runs of the rest are pooled")
    a = p.parse_args(argv)
    from .plot import polar_map, rate_plot

    try:
        if a.against:
            by = [c for c in a.by.split(",") if c] if a.by is not None else None
            out = {"out": a.out, "rates": rate_plot(a.table, a.out, a.against, a.title, by)}
        else:
            out = {"out": a.out, "boundaries": polar_map(a.table, a.out, a.title, a.panels)}
    except (ValueError, OSError) as e:
        print(f"mcpc-sweep plot: {e}", file=sys.stderr)
        return 2
    print(json.dumps(out))
    return 0


def _tune(argv):
    p = argparse.ArgumentParser(prog="mcpc-sweep tune",
                                description="Searches a robot's gains (docs/sweeps.md, "
                                            "\"Gain tuning\").")
    p.add_argument("spec")
    p.add_argument("--out", help="the table (default: SPEC's name with .csv, here); the result "
                                 "goes beside it (STEM_result.yaml, STEM_robot.yaml)")
    p.add_argument("--workers", type=int, help="local worker processes (default os.cpu_count())")
    p.add_argument("--scheduler", help="a Dask scheduler address (tcp://host:8786) instead")
    p.add_argument("--budget", type=int, help="runs at most, in place of the spec's budget")
    p.add_argument("--dry-run", action="store_true",
                   help="check the spec, print its start and what the budget allows")
    p.add_argument("--quiet", action="store_true", help="no line per candidate on stderr")
    a = p.parse_args(argv)
    from . import SpecError, engine
    from .tuning import load_tune_spec, tune

    engine.pin_threads()
    try:
        spec = load_tune_spec(a.spec)
    except (SpecError, OSError) as e:
        print(f"mcpc-sweep tune: {a.spec}: {e}", file=sys.stderr)
        return 2
    if a.workers is not None and a.workers < 1:
        print("mcpc-sweep tune: --workers: must be >= 1", file=sys.stderr)
        return 2
    if a.budget is not None and a.budget < len(spec.runs):
        print(f"mcpc-sweep tune: --budget: must be >= the {len(spec.runs)} runs of a candidate",
              file=sys.stderr)
        return 2
    out = a.out or os.path.splitext(os.path.basename(a.spec))[0] + ".csv"
    if a.dry_run:
        budget = spec.budget if a.budget is None else a.budget
        print(json.dumps({"spec": a.spec, "runs_per_candidate": len(spec.runs),
                          "candidates": budget // len(spec.runs),
                          "start": {k: v["start"] for k, v in spec.variables.items()},
                          "out": out}))
        return 0

    def progress(i, point, score, failed):
        if not a.quiet:
            values = ", ".join(f"{k} {v:g}" for k, v in point.items())
            print(f"candidate {i}: {values}: score {score:.4g} ({failed} of {len(spec.runs)} "
                  "runs failed)", file=sys.stderr)

    try:
        result = tune(spec, out, workers=a.workers, scheduler=a.scheduler, budget=a.budget,
                      progress=progress)
    except ValueError as e:  # a table of another spec
        print(f"mcpc-sweep tune: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"mcpc-sweep tune: interrupted; {out} keeps the finished runs, run again to resume",
              file=sys.stderr)
        return 130
    print(json.dumps(result))
    return 0


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "plot":
        return _plot(argv[1:])
    if argv and argv[0] == "tune":
        return _tune(argv[1:])
    return _run(argv)
