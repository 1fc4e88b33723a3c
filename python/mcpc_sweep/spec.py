"""The sweep spec (docs/sweeps.md): a YAML file naming the robots, the motions, the axes to vary,
the sampling and the metrics. load_spec() checks it and every error names the key
(SpecError: "axes.push_speed: ..."); expand() lists its runs."""
import hashlib
import itertools
import json
import math
import os

import re

import yaml


class _Loader(yaml.SafeLoader):
    """PyYAML's safe loader with YAML 1.2's floats: 1e4 and 5E-3 (no dot) are numbers, as
    yaml-cpp (mcpc's own loader) and the motion and robot files read them; YAML 1.1's resolver
    made them strings."""


_Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*)(?:\.[0-9_]*)?[eE][-+]?[0-9]+$"), list("-+0123456789"))


def load_yaml(stream):
    """yaml.safe_load with YAML 1.2 floats (_Loader)."""
    return yaml.load(stream, Loader=_Loader)

# The axes a spec may vary, each one run_humanoid option (or a pair of them, see
# humanoid_kwargs), with its kind: "float" (finite), "seed" (integer >= 0) or "bool".
AXES = {
    "push_time": "float",  # [s] time of the push (needs push_speed)
    "push_speed": "float",  # [m/s] horizontal CoM velocity change, >= 0
    "push_direction_deg": "float",  # [deg] its direction about z, 0 = +x (forward), 90 = +y
    "push_vertical": "float",  # [m/s] its vertical part
    "mass_error": "float",  # the controller plans with (1 + mass_error) m
    "noise_seed": "seed",  # sensor noise on, with this seed
    "sensor_noise": "bool",  # sensor noise on / off (seed: noise_seed, else 1)
    "terrain_seed": "seed",  # uneven floor: seed, largest height [m] and tilt [deg]
    "terrain_height": "float",
    "terrain_tilt_deg": "float",
    "feedback": "bool",  # eq. (11) centroidal feedback on / off
    "damping": "bool",  # eq. (15) damping control on / off
    "stabilizer": "bool",  # both of them on / off
    "duration": "float",  # [s] simulated from the motion's start; absent: its end + 1.5 s
}
# Controller parameters by their documented names: the keys of a motion file's `controller:`
# block (docs/motion.md), e.g. controller.feedback_kp. The motion loader checks name and value.
CONTROLLER_PREFIX = "controller."
# The outcome metrics of a run (docs/sweeps.md); a spec without `metrics` records all of them.
METRICS = [
    "outcome",  # performed | fell | not_performed | diverged
    "survived",  # 1: performed (no fall, the whole run, final CoM within 5 cm, all finite)
    "fell",
    "fall_reason",
    "diverged",
    "reached_end",
    "max_tilt_deg",  # [deg] base tilt (ground truth)
    "final_com_error",  # [m] |c - c^ref| at the end (ground truth)
    "max_com_error",  # [m]
    "max_estimate_error",  # [m] largest |c_estimated - c_true|
    "zmp_rms_error",  # [m] RMS of the horizontal |ZMP measured - desired| where measured
    "zmp_undefined_cycles",  # cycles without a measured ZMP (no foot carrying weight)
    "not_ok",  # cycles whose controller status was not ok
    "holding",  # cycles holding the last command
    "sim_time",  # [s] simulated
]
TOP_KEYS = ["name", "robots", "motions", "axes", "fixed", "sampling", "metrics", "timeout"]
SAMPLING_KEYS = ["method", "samples", "seed"]


class SpecError(ValueError):
    """An invalid spec; the message starts with the offending key."""


def _fail(key, message):
    raise SpecError(f"{key}: {message}")


def _check_value(key, kind, v):
    if kind == "bool":
        if not isinstance(v, bool):
            _fail(key, f"{v!r} must be true or false")
        return v
    if kind == "seed":
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            _fail(key, f"{v!r} must be an integer >= 0")
        return v
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        _fail(key, f"{v!r} must be a finite number")
    return float(v)


def _axis_values(key, kind, raw, random):
    """The axis as ("values", [...]) or, random sampling only, ("uniform", lo, hi)."""
    if isinstance(raw, list):
        if not raw:
            _fail(key, "an empty list of values")
        return ("values", [raw_value(key, kind, v, i) for i, v in enumerate(raw)])
    if isinstance(raw, dict):
        if len(raw) != 1:
            _fail(key, "a mapping of exactly one of linspace, uniform, values")
        (form, arg), = raw.items()
        if form == "values":
            return _axis_values(key, kind, arg, random)
        if kind != "float":
            _fail(f"{key}.{form}", "only numeric axes take linspace / uniform")
        if form == "linspace":
            if (not isinstance(arg, list) or len(arg) != 3 or isinstance(arg[2], bool)
                    or not isinstance(arg[2], int) or arg[2] < 1):
                _fail(f"{key}.linspace", f"{arg!r} must be [first, last, count >= 1]")
            a = _check_value(f"{key}.linspace[0]", "float", arg[0])
            b = _check_value(f"{key}.linspace[1]", "float", arg[1])
            n = arg[2]
            # Rounded to 12 digits: 0.1, not 0.09999999999999999, in the table.
            return ("values", [a if n == 1 else float(f"{a + (b - a) * i / (n - 1):.12g}")
                               for i in range(n)])
        if form == "uniform":
            if not random:
                _fail(f"{key}.uniform", "only with sampling.method: random")
            if not isinstance(arg, list) or len(arg) != 2:
                _fail(f"{key}.uniform", f"{arg!r} must be [low, high]")
            a = _check_value(f"{key}.uniform[0]", "float", arg[0])
            b = _check_value(f"{key}.uniform[1]", "float", arg[1])
            if not a < b:
                _fail(f"{key}.uniform", f"{arg!r}: low must be < high")
            return ("uniform", a, b)
        _fail(f"{key}.{form}", "unknown form (linspace, uniform, values)")
    return ("values", [raw_value(key, kind, raw, None)])


def raw_value(key, kind, v, index):
    k = key if index is None else f"{key}[{index}]"
    if kind is None:  # a controller parameter: the motion loader checks it
        return v
    return _check_value(k, kind, v)


def _paths(spec, key, base, default):
    raw = spec.get(key, default)
    if isinstance(raw, str):
        raw = [raw]
    if not isinstance(raw, list) or not raw:
        _fail(key, "a file path or a non-empty list of them")
    out = []
    for i, p in enumerate(raw):
        if not isinstance(p, str):
            _fail(f"{key}[{i}]", f"{p!r} must be a file path")
        resolved = "" if p == "" else os.path.normpath(os.path.join(base, p))
        if resolved and not os.path.isfile(resolved):
            _fail(f"{key}[{i}]", f"no file {resolved}")
        out.append((p, resolved))
    return out


def with_controller(motion_text, overrides, source):
    """The motion file's text with its `controller:` keys set from overrides (name -> value)."""
    if not overrides:
        return motion_text
    doc = load_yaml(motion_text)
    block = dict(doc.get("controller") or {})
    block.update(overrides)
    doc["controller"] = block
    return yaml.safe_dump(doc, sort_keys=False)


class Spec:
    """A checked spec: robots and motions as (as written, resolved path), axes in spec order as
    name -> ("values", [...]) | ("uniform", lo, hi), the sampling and the metrics."""

    def __init__(self, name, robots, motions, axes, method, samples, seed, metrics, timeout):
        self.name, self.robots, self.motions, self.axes = name, robots, motions, axes
        self.method, self.samples, self.seed = method, samples, seed
        self.metrics, self.timeout = metrics, timeout

    def columns(self):
        """The table's columns: identity, parameters, status, metrics, times."""
        return (["run", "key", "robot", "motion"] + list(self.axes) + ["status", "error"] +
                self.metrics + ["run_s", "wall_s"])


def read_spec_file(path):
    """A spec file's YAML (load_yaml) and its folder; SpecError when it is not YAML."""
    try:
        with open(path) as f:
            spec = load_yaml(f)
    except yaml.YAMLError as e:
        raise SpecError(f"{path}: not YAML: {e}") from None
    return spec, os.path.dirname(os.path.abspath(path))


def check_top_level(spec, known, default_name):
    """What every spec starts with: a mapping of known keys, a string name (returned)."""
    if not isinstance(spec, dict):
        _fail("spec", "must be a mapping")
    for k in spec:
        if k not in known:
            _fail(k, f"unknown key (known: {', '.join(known)})")
    name = spec.get("name", default_name)
    if not isinstance(name, str):
        _fail("name", f"{name!r} must be a string")
    return name


def load_spec(path):
    """Reads and checks a spec file; raises SpecError naming the key."""
    return parse_spec(*read_spec_file(path))


def parse_spec(spec, base):
    """Checks a spec already read (a dict); relative paths are relative to base."""
    name = check_top_level(spec, TOP_KEYS, "sweep")
    robots = _paths(spec, "robots", base, [""])
    if "motions" not in spec:
        _fail("motions", "required: the motion file(s) to run")
    motions = _paths(spec, "motions", base, None)

    sampling = spec.get("sampling", {"method": "grid"})
    if not isinstance(sampling, dict):
        _fail("sampling", "must be a mapping (method, samples, seed)")
    for k in sampling:
        if k not in SAMPLING_KEYS:
            _fail(f"sampling.{k}", f"unknown key (known: {', '.join(SAMPLING_KEYS)})")
    method = sampling.get("method", "grid")
    if method not in ("grid", "random"):
        _fail("sampling.method", f"{method!r} must be grid or random")
    samples = sampling.get("samples")
    seed = sampling.get("seed", 0)
    if method == "random":
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            _fail("sampling.samples", f"{samples!r} must be an integer >= 1 (random sampling)")
    elif samples is not None:
        _fail("sampling.samples", "only with method: random")
    _check_value("sampling.seed", "seed", seed)

    axes = {}
    for section in ("axes", "fixed"):
        block = spec.get(section, {})
        if not isinstance(block, dict):
            _fail(section, "must be a mapping of axis names")
        for k, raw in block.items():
            key = f"{section}.{k}"
            if not isinstance(k, str):
                _fail(key, "axis names are strings")
            if k in axes:
                _fail(key, "given twice (axes and fixed)")
            if k.startswith(CONTROLLER_PREFIX) and len(k) > len(CONTROLLER_PREFIX):
                kind = None
            elif k in AXES:
                kind = AXES[k]
            else:
                _fail(key, f"unknown axis (known: {', '.join(AXES)}, controller.<key>)")
            if section == "fixed":  # one value, as it is (a list is a controller gain vector)
                axes[k] = ("values", [raw_value(key, kind, raw, None)])
            else:
                axes[k] = _axis_values(key, kind, raw, method == "random")
            if kind is None and axes[k][0] != "values":
                _fail(key, "controller parameters take values")
            if k == "push_speed" and axes[k][0] == "values":
                for i, v in enumerate(axes[k][1]):
                    if v < 0:
                        _fail(f"{key}[{i}]", f"{v} must be >= 0 (direction: push_direction_deg)")
    push = [k for k in ("push_speed", "push_direction_deg", "push_vertical") if k in axes]
    if push and "push_time" not in axes:
        _fail(f"axes.{push[0]}", "needs axes.push_time")
    if "push_time" in axes and "push_speed" not in axes and "push_vertical" not in axes:
        _fail("axes.push_time", "needs axes.push_speed")
    if "stabilizer" in axes:
        for k in ("feedback", "damping"):
            if k in axes:
                _fail(f"axes.{k}", "not with axes.stabilizer (which sets both)")

    metrics = spec.get("metrics", list(METRICS))
    if not isinstance(metrics, list) or not metrics:
        _fail("metrics", "a non-empty list of metric names")
    for i, m in enumerate(metrics):
        if m not in METRICS:
            _fail(f"metrics[{i}]", f"unknown metric {m!r} (known: {', '.join(METRICS)})")
    if len(set(metrics)) != len(metrics):
        _fail("metrics", "a metric named twice")
    timeout = spec.get("timeout", 600)
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) or not timeout > 0:
        _fail("timeout", f"{timeout!r} must be > 0 [s] (per run)")

    out = Spec(name, robots, motions, axes, method, samples, seed, metrics, float(timeout))
    _check_controller(out)
    return out


def _check_controller(spec):
    """Loads every motion with every controller value, so that a bad name or value fails now,
    naming the axis, rather than in every run."""
    names = [k for k in spec.axes if k.startswith(CONTROLLER_PREFIX)]
    if not names:
        return
    import mcpc

    for _, path in spec.motions:
        with open(path) as f:
            text = f.read()
        for k in names:
            for i, v in enumerate(spec.axes[k][1]):
                try:
                    mcpc.load_motion_string(
                        with_controller(text, {k[len(CONTROLLER_PREFIX):]: v}, path), path)
                except ValueError as e:
                    _fail(f"axes.{k}[{i}]", f"{v!r} rejected by the motion loader: {e}")


def run_key(robot, motion, params):
    """A run's identity in the table: a hash of what it ran (robot and motion as written)."""
    text = json.dumps({"robot": robot, "motion": motion, "params": params}, sort_keys=True)
    return hashlib.sha1(text.encode()).hexdigest()[:16]


def expand(spec):
    """The runs of a spec, in order: dicts with run (index), key, robot, motion (as written),
    robot_path, motion_path (resolved) and params (axis -> value, spec order)."""
    names = list(spec.axes)
    if spec.method == "grid":
        points = [dict(zip(names, p))
                  for p in itertools.product(*(spec.axes[k][1] for k in names))]
    else:
        import numpy as np

        rng = np.random.default_rng(spec.seed)
        points = []
        for _ in range(spec.samples):
            p = {}
            for k in names:
                a = spec.axes[k]
                if a[0] == "uniform":
                    p[k] = float(rng.uniform(a[1], a[2]))
                else:
                    p[k] = a[1][int(rng.integers(len(a[1])))]
            points.append(p)
    runs = []
    for robot, robot_path in spec.robots:
        for motion, motion_path in spec.motions:
            for p in points:
                runs.append({"run": len(runs), "key": run_key(robot, motion, p), "robot": robot,
                             "motion": motion, "robot_path": robot_path,
                             "motion_path": motion_path, "params": p,
                             "metrics": spec.metrics})
    return runs
