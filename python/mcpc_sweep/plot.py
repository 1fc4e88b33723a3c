"""Robustness maps from a sweep's table (matplotlib, Debian's python3-matplotlib)."""
import math
import os

from .table import number, read_rows

PUSH_AXES = ("push_speed", "push_direction_deg")


def survived(row):
    """A run counts as survived when it ran (status ok) and its outcome is performed."""
    if row.get("status") != "ok":
        return False
    if "survived" in row:
        return row["survived"] == "1"
    return row.get("outcome") == "performed"


def _label(row, varying):
    """A series label: the varying parameters, robot and motion files by their stems."""
    def value(c):
        v = row[c]
        if c in ("robot", "motion") and v:
            return os.path.splitext(os.path.basename(v))[0]
        return v
    return ", ".join(f"{c}={value(c)}" for c in varying) or "all runs"


def boundaries(rows):
    """The survived-push boundary: for each series (the rows' values of the parameters other
    than push_speed and push_direction_deg that vary) and each direction, the largest push speed
    below which every run of the sweep survived (0 if the smallest already fell; NaN if a run
    at or below it did not finish). Returns {series label: [(direction_deg, boundary), ...]}."""
    if not rows:
        return {}
    params = [c for c in _param_columns(rows[0]) if c not in PUSH_AXES]
    varying = [c for c in params if len({r[c] for r in rows}) > 1]
    groups = {}
    for r in rows:
        label = _label(r, varying)
        d = number(r.get("push_direction_deg", "0"))  # absent: the default, forward
        groups.setdefault(label, {}).setdefault(d, []).append(r)
    out = {}
    for label, by_dir in groups.items():
        pts = []
        for d in sorted(by_dir):
            best = 0.0
            for r in sorted(by_dir[d], key=lambda r: number(r["push_speed"])):
                if r["status"] in ("crashed", "timeout"):
                    best = math.nan
                    break
                if not survived(r):
                    break
                best = number(r["push_speed"])
            pts.append((d, best))
        out[label] = pts
    return out


def _param_columns(row):
    cols = list(row)
    return cols[2:cols.index("status")]  # robot, motion, the axes (spec.Spec.columns)


def polar_map(table_path, out_png, title=None, panels=None):
    """Writes the polar map of the survived-push boundary per direction (one line per series,
    e.g. per push time and stabilizer setting) of the table's runs. Returns boundaries().
    panels: a column (e.g. "stabilizer"): one map per value of it, side by side, each with the
    series of the other varying parameters; returns {"COLUMN=VALUE": boundaries(), ...}."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = read_rows(table_path)
    if not rows or "push_speed" not in rows[0]:
        raise ValueError(f"{table_path}: no runs with a push_speed column (axes.push_speed)")
    if panels is not None and panels not in rows[0]:
        raise ValueError(f"{table_path}: no column {panels} in the table (--panels)")
    if panels is None:
        parts = {None: rows}
    else:
        parts = {}
        for r in rows:
            parts.setdefault(f"{panels}={r[panels]}", []).append(r)
    maps = {name: boundaries(part) for name, part in parts.items()}
    top = max((v for b in maps.values() for pts in b.values() for _, v in pts
               if math.isfinite(v)), default=0.0)
    fig = plt.figure(figsize=(7 * len(maps) if panels else 7, 6))
    for k, (name, b) in enumerate(maps.items()):
        ax = fig.add_subplot(1, len(maps), k + 1, projection="polar")
        for label, pts in b.items():
            th = [math.radians(d) for d, _ in pts] + [math.radians(pts[0][0])]
            r = [v for _, v in pts] + [pts[0][1]]
            ax.plot(th, r, marker="o", markersize=3, label=label)
        ax.set_theta_zero_location("N")  # forward (+x) up, +y (left) to the left
        if top > 0.0:
            ax.set_ylim(0.0, 1.05 * top)  # the panels on one scale
        heading = title or "survived push [m/s] by direction (0 = forward, 90 = left)"
        ax.set_title(heading if name is None else f"{heading}\n{name}", fontsize=9)
        ax.legend(loc="upper left", bbox_to_anchor=(1.05, 1.0), fontsize=7)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return maps[None] if panels is None else maps


def rates(rows, axis, by=None):
    """The success rate against one parameter: for each series (the values of the columns `by`;
    default: every other varying parameter, push speed and direction included) and each value
    of `axis`, the fraction of its runs that survived (a crashed run counts as not survived).
    Returns {series label: [(value, rate, runs), ...]}."""
    if not rows:
        return {}
    for c in [axis] + list(by or []):
        if c not in rows[0]:
            raise ValueError(f"no column {c} in the table")
    params = list(by) if by is not None else [c for c in _param_columns(rows[0]) if c != axis]
    varying = [c for c in params if len({r[c] for r in rows}) > 1]
    groups = {}
    for r in rows:
        label = _label(r, varying)
        groups.setdefault(label, {}).setdefault(number(r[axis]), []).append(survived(r))
    return {label: [(v, sum(s) / len(s), len(s)) for v, s in sorted(by.items())]
            for label, by in groups.items()}


def rate_plot(table_path, out_png, axis, title=None, by=None):
    """Writes the success rate against `axis` (e.g. mass_error, noise_seed) of the table's runs,
    one line per series (rates()'s `by`); returns rates()."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rt = rates(read_rows(table_path), axis, by)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for label, pts in rt.items():
        ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=label)
    ax.set_xlabel(axis)
    ax.set_ylabel("survived (fraction of runs)")
    ax.set_ylim(-0.05, 1.05)
    ax.grid(True, alpha=0.3)
    ax.set_title(title or f"success rate against {axis}")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out_png, dpi=110, bbox_inches="tight")
    plt.close(fig)
    return rt
