"""mcpc_sweep: parameter sweeps of full-body runs of mcpc (docs/sweeps.md).

    import mcpc_sweep
    summary = mcpc_sweep.sweep("spec.yaml", "table.csv")               # local process pool
    summary = mcpc_sweep.sweep("spec.yaml", "table.csv", scheduler="tcp://host:8786")  # Dask
    result = mcpc_sweep.tune("tune.yaml", "tune.csv")                   # gain tuning

A spec names the robots, motions, axes (pushes, mass error, sensor noise, terrain, stabilizer,
controller parameters), the sampling and the metrics; each run is one mcpc.run_humanoid call in
a worker process and one row of the table; a sweep resumes where its table ends.
"""
import time

from . import engine, spec, table
from .spec import SpecError, expand, load_spec, parse_spec
from .tuning import compass_search, load_tune_spec, parse_tune_spec, tune

__all__ = ["SpecError", "compass_search", "expand", "load_spec", "load_tune_spec", "parse_spec",
           "parse_tune_spec", "sweep", "tune"]

RETRY_STATUSES = ("crashed", "timeout")


def sweep(spec_or_path, out, workers=None, scheduler=None, retry_failed=False, max_runs=None,
          fn=engine.run_humanoid_case, progress=None):
    """Runs the spec's runs that the table `out` does not hold yet and appends their rows.

    workers: local processes (default os.cpu_count()); scheduler: a Dask scheduler address (or
    distributed.Client) instead of the local pool; retry_failed: also redo the table's crashed
    and timed-out runs (their old rows stay, the newest row of a key counts); max_runs: run at
    most this many now; fn: the run function (case -> metrics dict, engine.run_humanoid_case);
    progress: called with each record. Returns a summary dict (runs, skipped, done, statuses,
    wall_s, runs_per_s, mean run_s and overhead_s = wall_s - run_s per run)."""
    s = spec_or_path if isinstance(spec_or_path, spec.Spec) else load_spec(spec_or_path)
    runs = expand(s)
    columns = s.columns()
    writer = table.Writer(out, columns)
    last = {}
    for r in table.read_rows(out, columns):
        last[r["key"]] = r["status"]
    todo, seen = [], set()
    for c in runs:
        if c["key"] in seen:
            continue  # a point given twice (e.g. equal values of an axis)
        seen.add(c["key"])
        st = last.get(c["key"])
        if st is None or (retry_failed and st in RETRY_STATUSES):
            todo.append(c)
    skipped = len(seen) - len(todo)
    if max_runs is not None:
        todo = todo[:max_runs]
    t0 = time.perf_counter()
    statuses, run_s, wall_s = {}, 0.0, 0.0
    try:
        if scheduler is None:
            records = engine.run_local(todo, fn, s.timeout, workers)
        else:
            records = engine.run_dask(todo, fn, s.timeout, scheduler)
        for rec in records:
            writer.write(rec)
            statuses[rec["status"]] = statuses.get(rec["status"], 0) + 1
            if rec["status"] in ("ok", "error"):
                run_s += rec["run_s"]
                wall_s += rec["wall_s"]
            if progress:
                progress(rec)
    finally:
        writer.close()
    elapsed = time.perf_counter() - t0
    n = len(todo)
    timed = statuses.get("ok", 0) + statuses.get("error", 0)
    return {"runs": len(seen), "skipped": skipped, "done": n, "statuses": statuses,
            "wall_s": elapsed, "runs_per_s": n / elapsed if elapsed > 0 and n else 0.0,
            "mean_run_s": run_s / timed if timed else float("nan"),
            "mean_overhead_s": (wall_s - run_s) / timed if timed else float("nan")}
