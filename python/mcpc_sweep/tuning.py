"""Gain tuning (docs/sweeps.md, "Gain tuning"): a compass search, on a log scale, of a stated set
of gains of one robot (its feet's contact damping K_d, the centroidal feedback K_P / K_D of
eq. 11) for the best score over a stated set of full-body runs, within a budget of runs.

    import mcpc_sweep
    result = mcpc_sweep.tune("tune.yaml", "tune.csv", workers=2)

Every run is a row of the table (a sweep table: resuming replays the search from it without
running again what it holds); the result is written as the robot's parameters (a YAML snippet,
and the whole description with them) with the score before (the start) and after."""
import math
import os
import xml.etree.ElementTree as ET

import yaml

from . import engine, table
from .spec import (AXES, CONTROLLER_PREFIX, SpecError, _check_value, _fail, check_top_level,
                   load_yaml, read_spec_file, run_key)

TOP_KEYS = ["name", "robot", "runs", "search", "step", "min_step", "budget", "timeout"]
VARIABLE_KEYS = ["gain", "elements", "range", "start"]
# The gains a search may set: the robot description's key, or the motions' controller: keys.
GAINS = ["damping.foot_contact_kd", "controller.feedback_kp", "controller.feedback_kd"]
# Table II's contact-phase K_d (DampingGains::contact_phase), which a description without
# damping.foot_contact_kd gets times the gain rule.
TABLE_II_CONTACT_KD = [10000.0, 10000.0, 10000.0, 100.0, 100.0, 100.0]
# The feedback gains of the motion presets before a motion's explicit ones
# (sim::apply_controller_settings: default and wall Table III, ladder Sec. V).
PRESET_FEEDBACK = {
    "default": ([2000.0] * 3 + [0.0] * 3, [666.0] * 3 + [0.0] * 3),
    "wall": ([2000.0] * 3 + [0.0] * 3, [666.0] * 3 + [0.0] * 3),
    "ladder": ([3000.0] * 3 + [1000.0] * 3, [1000.0] * 3 + [333.0] * 3),
}
REFERENCE_MASS = 105.0  # [kg] the paper's robot: the gain rule s = m / 105 kg
# The metrics each run records (the score needs outcome, max_tilt_deg and sim_time).
METRICS = ["outcome", "survived", "fall_reason", "max_tilt_deg", "final_com_error",
           "max_com_error", "sim_time"]
FAILED_SCORE = -100.0  # a failed run scores in [-200, -100], a performed one in (-100, 0]
DIGITS = 4  # significant digits of the searched values (the table's and the result's)


def _number(key, v, positive=False):
    v = _check_value(key, "float", v)
    if positive and not v > 0:
        _fail(key, f"{v!r} must be > 0")
    return v


def _round(v):
    return float(f"{v:.{DIGITS}g}")


def gain_scale(urdf_path):
    """The gain rule's s = m / 105 kg, m the URDF's total mass rounded to the gram (as
    DescribedRobot::gain_scale)."""
    root = ET.parse(urdf_path).getroot()
    m = sum(float(e.get("value")) for e in root.findall("link/inertial/mass"))
    return round(m * 1000.0) / 1000.0 / REFERENCE_MASS


def _robot_doc(path):
    with open(path) as f:
        doc = load_yaml(f)
    if not isinstance(doc, dict) or not isinstance(doc.get("urdf"), str):
        _fail("robot", f"{path} is not a robot description (no urdf: key, docs/robots.md)")
    return doc


def _absolute(doc, base):
    """The description with its relative paths (urdf, mujoco.model) made absolute, so that a
    copy of it loads from any folder."""
    doc = dict(doc)
    doc["urdf"] = os.path.normpath(os.path.join(base, doc["urdf"]))
    if isinstance(doc.get("mujoco"), dict) and isinstance(doc["mujoco"].get("model"), str):
        doc["mujoco"] = dict(doc["mujoco"])
        doc["mujoco"]["model"] = os.path.normpath(os.path.join(base, doc["mujoco"]["model"]))
    return doc


def current_gains(robot_path, motion_paths):
    """The robot's current values of GAINS: the description's damping.foot_contact_kd (else
    Table II x the gain rule) and the motions' feedback gains (preset, then explicit values),
    None where the motions differ. The feedback gains are as a motion file writes them (the
    robot gets s times them)."""
    doc = _robot_doc(robot_path)
    kd = (doc.get("damping") or {}).get("foot_contact_kd")
    if kd is None:
        urdf = os.path.join(os.path.dirname(robot_path), doc["urdf"])
        s = gain_scale(urdf)
        kd = [s * v for v in TABLE_II_CONTACT_KD]
    out = {"damping.foot_contact_kd": [float(v) for v in kd]}
    for i, name in enumerate(("feedback_kp", "feedback_kd")):
        values = []
        for path in motion_paths:
            with open(path) as f:
                block = (load_yaml(f) or {}).get("controller") or {}
            v = list(PRESET_FEEDBACK.get(block.get("preset", "default"),
                                         PRESET_FEEDBACK["default"])[i])
            if name in block:
                v = [float(x) for x in block[name]]
            values.append(v)
        out[CONTROLLER_PREFIX + name] = values[0] if all(v == values[0] for v in values) else None
    return out


class TuneSpec:
    """A checked tune spec: the robot (as written, resolved), the runs (motion as written,
    resolved, axes), the variables (name -> gain, elements, (lo, hi), start), the search's step
    factors, the budget [runs] and the timeout [s per run]."""

    def __init__(self, **kw):
        self.__dict__.update(kw)

    def run_axes(self):
        names = []
        for r in self.runs:
            names += [k for k in r["params"] if k not in names]
        return names

    def gains(self):
        return [g for g in GAINS if any(v["gain"] == g for v in self.variables.values())]

    def columns(self):
        return (["run", "key", "robot", "motion", "candidate"] + self.run_axes() + self.gains() +
                ["status", "error"] + METRICS + ["score", "run_s", "wall_s"])


def load_tune_spec(path):
    """Reads and checks a tune spec file; raises SpecError naming the key."""
    return parse_tune_spec(*read_spec_file(path))


def _file(key, p, base):
    if not isinstance(p, str) or not p:
        _fail(key, f"{p!r} must be a file path")
    resolved = os.path.normpath(os.path.join(base, p))
    if not os.path.isfile(resolved):
        _fail(key, f"no file {resolved}")
    return resolved


def parse_tune_spec(spec, base):
    """Checks a tune spec already read (a dict); relative paths are relative to base."""
    name = check_top_level(spec, TOP_KEYS, "tune")
    if "robot" not in spec:
        _fail("robot", "required: the robot description file (docs/robots.md) to tune")
    robot = spec["robot"]
    robot_path = _file("robot", robot, base)
    _robot_doc(robot_path)

    runs = spec.get("runs")
    if not isinstance(runs, list) or not runs:
        _fail("runs", "required: a non-empty list of runs ({motion: FILE, axis: value, ...})")
    checked = []
    for i, r in enumerate(runs):
        key = f"runs[{i}]"
        if not isinstance(r, dict):
            _fail(key, "must be a mapping ({motion: FILE, axis: value, ...})")
        if "motion" not in r:
            _fail(f"{key}.motion", "required: the motion file")
        params = {}
        for k, v in r.items():
            if k == "motion":
                continue
            if isinstance(k, str) and k.startswith(CONTROLLER_PREFIX):
                _fail(f"{key}.{k}", "controller parameters are the motion file's or the search's")
            if k not in AXES:
                _fail(f"{key}.{k}", f"unknown axis (known: motion, {', '.join(AXES)})")
            params[k] = _check_value(f"{key}.{k}", AXES[k], v)
        if "push_speed" in params and params["push_speed"] < 0:
            _fail(f"{key}.push_speed", f"{params['push_speed']} must be >= 0")
        pushed = [k for k in ("push_speed", "push_direction_deg", "push_vertical") if k in params]
        if pushed and "push_time" not in params:
            _fail(f"{key}.{pushed[0]}", f"needs {key}.push_time")
        if "push_time" in params and "push_speed" not in params and "push_vertical" not in params:
            _fail(f"{key}.push_time", f"needs {key}.push_speed")
        if "stabilizer" in params and ("feedback" in params or "damping" in params):
            _fail(f"{key}.stabilizer", "not with feedback or damping (it sets both)")
        checked.append({"motion": r["motion"], "motion_path": _file(f"{key}.motion", r["motion"],
                                                                    base), "params": params})
    if len({run_key(robot, r["motion"], r["params"]) for r in checked}) != len(checked):
        _fail("runs", "a run given twice")

    current = current_gains(robot_path, sorted({r["motion_path"] for r in checked}))
    search = spec.get("search")
    if not isinstance(search, dict) or not search:
        _fail("search", "required: the gains to search, name -> {gain, elements, range, start}")
    variables, used = {}, {}
    for vname, v in search.items():
        key = f"search.{vname}"
        if not isinstance(v, dict):
            _fail(key, "must be a mapping {gain, elements, range, start}")
        for k in v:
            if k not in VARIABLE_KEYS:
                _fail(f"{key}.{k}", f"unknown key (known: {', '.join(VARIABLE_KEYS)})")
        gain = v.get("gain")
        if gain not in GAINS:
            _fail(f"{key}.gain", f"{gain!r} must be one of {', '.join(GAINS)}")
        el = v.get("elements", list(range(6)))
        if (not isinstance(el, list) or not el or len(set(map(repr, el))) != len(el) or
                any(isinstance(e, bool) or not isinstance(e, int) or not 0 <= e < 6 for e in el)):
            _fail(f"{key}.elements", f"{el!r} must be a list of distinct indices 0-5")
        for e in el:
            if (gain, e) in used:
                _fail(f"{key}.elements", f"{gain}[{e}] is searched by {used[(gain, e)]} too")
            used[(gain, e)] = key
        rng = v.get("range")
        if not isinstance(rng, list) or len(rng) != 2:
            _fail(f"{key}.range", f"{rng!r} must be [low, high] (> 0: a log scale)")
        lo = _number(f"{key}.range[0]", rng[0], positive=True)
        hi = _number(f"{key}.range[1]", rng[1], positive=True)
        if not lo < hi:
            _fail(f"{key}.range", f"{rng!r}: low must be < high")
        if "start" in v:
            start = _number(f"{key}.start", v["start"], positive=True)
        else:
            vec = current[gain]
            if vec is None:
                _fail(f"{key}.start", f"the motions' {gain} differ: give start")
            vals = {vec[e] for e in el}
            if len(vals) != 1:
                _fail(f"{key}.start", f"{gain}{el} are not equal now ({sorted(vals)}): give start")
            start = vals.pop()
            if not start > 0:
                _fail(f"{key}.start", f"{gain}{el} is {start:g} now, and a log scale needs > 0: "
                      "give start")
        if not lo <= start <= hi:
            _fail(f"{key}.start", f"{start:g} outside range [{lo:g}, {hi:g}]")
        variables[vname] = {"gain": gain, "elements": el, "range": (lo, hi), "start": start}
    for g in GAINS:
        if current[g] is None and any(v["gain"] == g for v in variables.values()):
            _fail("search", f"the motions' {g} differ: tune motions that agree on it")

    step = spec.get("step", 3.0)
    if _number("step", step) <= 1.0:
        _fail("step", f"{step!r} must be > 1 (the first search step's factor)")
    min_step = spec.get("min_step", 1.1)
    if _number("min_step", min_step) <= 1.0 or min_step > step:
        _fail("min_step", f"{min_step!r} must be > 1 and <= step (the last step's factor)")
    budget = spec.get("budget")
    if isinstance(budget, bool) or not isinstance(budget, int) or budget < len(checked):
        _fail("budget", f"{budget!r} must be an integer >= the {len(checked)} runs of a candidate")
    timeout = spec.get("timeout", 600)
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not timeout > 0:
        _fail("timeout", f"{timeout!r} must be > 0 [s] (per run)")
    return TuneSpec(name=name, robot=robot, robot_path=robot_path, runs=checked,
                    variables=variables, current=current, step=float(step),
                    min_step=float(min_step), budget=budget, timeout=float(timeout))


def compass_search(evaluate, start, bounds, step, min_step, max_evals):
    """Maximises a function of positive variables by a compass search on a log scale.

    evaluate(points) -> scores, for a batch of points (tuples, run together); start: the first
    point; bounds: (lo, hi) per variable; step: the first step's factor (> 1), min_step: the
    step factor below which it stops; max_evals: the most points evaluated. From the best point
    so far, one variable after the other: the points step times and 1/step times it are
    evaluated together, and the best of them is taken if it beats the current point strictly; a
    pass over every variable without a move takes the square root of the step. The points lie on
    the log grid start x step^(k / 2^j) (k, j integers; clipped to the bounds, rounded to DIGITS
    significant digits): a point met again by another path is the same point, evaluated once.
    A NaN score counts as -inf (a failure). Deterministic.
    Returns (best point, its score, [(point, score)] in evaluation order)."""
    cache, history = {}, []
    logs = [(math.log(lo), math.log(hi)) for lo, hi in bounds]

    def point(z):  # the log coordinates z_i = log x_i, clipped, as rounded values
        return tuple(_round(math.exp(min(max(v, lo), hi))) for v, (lo, hi) in zip(z, logs))

    def run(zs):
        points = [point(z) for z in zs]
        new = [p for p in dict.fromkeys(points) if p not in cache][:max_evals - len(history)]
        for p, s in zip(new, evaluate(new) if new else []):
            s = float(s)
            cache[p] = s if math.isfinite(s) else -math.inf
            history.append((p, cache[p]))
        return points

    z = tuple(min(max(math.log(v), lo), hi) for v, (lo, hi) in zip(start, logs))
    x = run([z])[0]
    best = cache[x]
    h = math.log(step)
    while len(history) < max_evals:
        moved = False
        for i, (lo, hi) in enumerate(logs):
            # Polls off the bounds are clipped to them; one beyond a bound it sits on is itself.
            zs = [z[:i] + (min(max(z[i] + sign * h, lo), hi),) + z[i + 1:] for sign in (1, -1)]
            zs = [w for w in zs if point(w) != x]
            for w, p in zip(zs, run(zs)):
                if p in cache and cache[p] > best:
                    z, x, best, moved = w, p, cache[p], True
            if len(history) >= max_evals:
                break
        if not moved:
            h /= 2
            if math.exp(h) < min_step:
                break
    return x, best, history


def run_score(status, metrics, full_time):
    """A run's score: -max tilt [deg] when it was performed (status ok, outcome performed, the
    tilt finite); else FAILED_SCORE - 100 (1 - f), f the fraction of the run simulated (0 when
    NaN): a later fall scores better than an earlier, any failure worse than any performed
    run (a performed run tilts less than the 30 deg counted as a fall)."""
    tilt = metrics.get("max_tilt_deg", math.nan)
    if status == "ok" and metrics.get("outcome") == "performed" and math.isfinite(tilt):
        return max(-tilt, FAILED_SCORE + 1e-9)
    t = metrics.get("sim_time", math.nan)
    f = min(max(t / full_time, 0.0), 1.0) if math.isfinite(t) and full_time > 0 else 0.0
    return FAILED_SCORE - 100.0 * (1.0 - f)


def _full_time(run):
    """[s] what a run simulates when it is not cut short by a fall (HumanoidSimOptions)."""
    if "duration" in run["params"]:
        return run["params"]["duration"]
    import mcpc

    m = mcpc.load_motion(run["motion_path"])
    return m.end_time - m.start_time + 1.5


def _vectors(ts, point):
    """The gain vectors (GAINS name -> 6 numbers) of a point of the search."""
    out = {}
    for (name, v), x in zip(ts.variables.items(), point):
        vec = out.setdefault(v["gain"], list(ts.current[v["gain"]] or [0.0] * 6))
        for e in v["elements"]:
            vec[e] = x
    return out


def _description(ts, kd):
    """The robot's description with absolute paths and damping.foot_contact_kd = kd (None: as
    it is)."""
    doc = _absolute(_robot_doc(ts.robot_path), os.path.dirname(ts.robot_path))
    if kd is not None:
        doc["damping"] = {"foot_contact_kd": [float(v) for v in kd]}
    return doc


def _cached(rows):
    """The table's finished runs: key -> (status, metrics) of its newest ok or error row."""
    out = {}
    for r in rows:
        if r["status"] not in ("ok", "error"):
            continue
        m = {"outcome": r["outcome"], "max_tilt_deg": table.number(r["max_tilt_deg"]),
             "sim_time": table.number(r["sim_time"])}
        out[r["key"]] = (r["status"], m)
    return out


def tune(spec_or_path, out, workers=None, scheduler=None, budget=None,
         fn=engine.run_humanoid_case, progress=None):
    """Runs the tune spec's search, appending its runs to the table `out` (the runs it already
    holds are taken from it, not run again: an interrupted tune resumes), and writes next to it
    STEM_result.yaml (the parameters found, with the scores) and STEM_robot.yaml (the robot's
    description with them); the candidates' descriptions go to STEM.robots/. budget: runs, in
    place of the spec's; fn: the run function (engine.run_humanoid_case); progress: called
    with (candidate index, point dict, score, runs failed). Returns a summary dict."""
    import time

    ts = spec_or_path if isinstance(spec_or_path, TuneSpec) else load_tune_spec(spec_or_path)
    budget = ts.budget if budget is None else budget
    stem = os.path.splitext(out)[0]
    robots_dir = stem + ".robots"
    columns = ts.columns()
    cache = _cached(table.read_rows(out, columns))
    writer = table.Writer(out, columns)
    full = [_full_time(r) for r in ts.runs]
    names = list(ts.variables)
    counters = {"candidates": 0, "runs": 0, "ran": 0, "statuses": {}}
    t0 = time.perf_counter()

    def robot_file(vectors):
        kd = vectors.get("damping.foot_contact_kd")
        if kd is None:
            return ts.robot_path
        path = os.path.join(robots_dir, run_key(ts.robot, "", {"kd": kd}) + ".yaml")
        if not os.path.exists(path):
            os.makedirs(robots_dir, exist_ok=True)
            with open(path + ".tmp", "w") as f:
                yaml.safe_dump(_description(ts, kd), f, sort_keys=False)
            os.replace(path + ".tmp", path)
        return path

    def evaluate(points):
        cases, results = [], {}
        for p in points:
            vectors = _vectors(ts, p)
            rpath = robot_file(vectors)
            cand = counters["candidates"]
            counters["candidates"] += 1
            for j, r in enumerate(ts.runs):
                params = dict(r["params"])
                params.update(vectors)
                key = run_key(ts.robot, r["motion"], params)
                c = {"run": counters["runs"], "key": key, "robot": ts.robot,
                     "motion": r["motion"], "robot_path": rpath, "motion_path": r["motion_path"],
                     "params": params, "metrics": METRICS, "candidate": cand, "index": j}
                counters["runs"] += 1
                if key in cache:
                    results[(cand, j)] = cache[key]
                else:
                    cases.append(c)
        if scheduler is None:
            records = engine.run_local(cases, fn, ts.timeout, workers)
        else:
            records = engine.run_dask(cases, fn, ts.timeout, scheduler)
        by_key = {c["key"]: c for c in cases}
        for rec in records:
            c = by_key[rec["key"]]
            s = run_score(rec["status"], rec["metrics"], full[c["index"]])
            row = dict(rec, params=dict(rec["params"], candidate=c["candidate"]),
                       metrics=dict(rec["metrics"], score=s))
            writer.write(row)
            counters["ran"] += 1
            counters["statuses"][rec["status"]] = counters["statuses"].get(rec["status"], 0) + 1
            results[(c["candidate"], c["index"])] = (rec["status"], rec["metrics"])
        scores = []
        first = counters["candidates"] - len(points)
        for k, p in enumerate(points):
            rs = [run_score(*results[(first + k, j)], full[j]) for j in range(len(ts.runs))]
            scores.append(min(rs))
            if progress:
                progress(first + k, dict(zip(names, p)), scores[-1],
                         sum(s <= FAILED_SCORE for s in rs))
        return scores

    try:
        start = tuple(v["start"] for v in ts.variables.values())
        bounds = [v["range"] for v in ts.variables.values()]
        best, best_score, history = compass_search(evaluate, start, bounds, ts.step,
                                                   ts.min_step, max(1, budget // len(ts.runs)))
    finally:
        writer.close()
    before = history[0]
    after_vectors = _vectors(ts, best)
    result = {"name": ts.name, "robot": ts.robot,
              "before": {"point": dict(zip(names, before[0])), "score": before[1]},
              "after": {"point": dict(zip(names, best)), "score": best_score,
                        "gains": after_vectors},
              "candidates": len(history), "runs": len(history) * len(ts.runs),
              "ran": counters["ran"], "statuses": counters["statuses"],
              "wall_s": time.perf_counter() - t0, "out": out,
              "result": stem + "_result.yaml", "description": stem + "_robot.yaml"}
    _write_result(ts, result, after_vectors)
    return result


def _flow(v):
    return "[" + ", ".join(f"{x:.{DIGITS + 2}g}" for x in v) + "]"


def _write_result(ts, result, vectors):
    """STEM_result.yaml: the gains found as the robot description's damping key and the motion
    files' controller: keys, the scores as comments; STEM_robot.yaml: the description with
    them (loads with mcpc-robot check)."""
    b, a = result["before"], result["after"]

    def at(point):
        return ", ".join(f"{k} {v:g}" for k, v in point.items())

    lines = [f"# mcpc-sweep tune {ts.name} (docs/sweeps.md, \"Gain tuning\"): robot {ts.robot}",
             f"# score before {b['score']:.4g} at the start ({at(b['point'])}),",
             f"# after {a['score']:.4g} at {at(a['point'])}: {result['candidates']} candidates, "
             f"{result['runs']} runs.",
             "# Score: the worst run's; a run performed scores -(max tilt [deg]), a failed one",
             "# -100 - 100 (1 - the fraction of it simulated)."]
    kd = vectors.get("damping.foot_contact_kd")
    if kd is not None:
        lines += ["# For the robot description (docs/robots.md):",
                  f"damping: {{foot_contact_kd: {_flow(kd)}}}"]
    ctrl = {k[len(CONTROLLER_PREFIX):]: v for k, v in vectors.items()
            if k.startswith(CONTROLLER_PREFIX)}
    if ctrl:
        lines += ["# For the motion files' controller: block (docs/motion.md), as a motion",
                  "# writes them (the robot gets the gain rule's s times them):",
                  "controller: {" + ", ".join(f"{k}: {_flow(v)}" for k, v in ctrl.items()) + "}"]
    with open(result["result"], "w") as f:
        f.write("\n".join(lines) + "\n")
    doc = _description(ts, kd)
    with open(result["description"], "w") as f:
        f.write(f"# {ts.robot} with the gains of mcpc-sweep tune {ts.name} "
                f"(score {b['score']:.4g} -> {a['score']:.4g})\n")
        yaml.safe_dump(doc, f, sort_keys=False)
