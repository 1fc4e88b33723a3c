#!/usr/bin/python3
"""Plots the CSV of one scenario example (walk_flat, ladder, cartwheel, ...) in the style of
Figs. 3, 5, 6 and 7 of Murooka et al. (RA-L 2022), plus the per-stage timing of Table IV.

    /usr/bin/python3 scripts/plot_scenario.py out/walk_flat.csv out/walk_flat.png

Layout (one PNG):
  left column : gait diagram (contact_mask), (A) CoM x/y/z and base Euler angles,
                (B) ZMP x/y + ZMP margin when the ZMP columns have data and the hands are never
                in contact, otherwise the resultant force (planned / projected / desired) and
                the projection error |w_p - w_p'|
  right column: gait diagram, (C) contact force per limb in its contact frame (desired dashed,
                actual solid; normal force fz bold, tangential fx / fy light), (D) median timing
                per control stage
Only numpy and matplotlib are needed.
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

LIMBS = ["left_foot", "right_foot", "left_hand", "right_hand"]
LIMB_SHORT = {"left_foot": "LF", "right_foot": "RF", "left_hand": "LH", "right_hand": "RH"}
LIMB_COLOR = {
    "left_foot": "tab:blue",
    "right_foot": "tab:red",
    "left_hand": "tab:green",
    "right_hand": "tab:purple",
}
AXIS_COLOR = {"x": "tab:red", "y": "tab:green", "z": "tab:blue"}
STAGES = [
    ("t_reference", "reference"),
    ("t_preview", "preview control"),
    ("t_projection", "wrench projection"),
    ("t_distribution", "wrench distribution"),
    ("t_feedback", "wrench feedback"),
    ("t_damping", "damping control"),
]
# Style per signal source (Fig. 3 / 5 convention: reference dashed, planned, desired, actual).
SRC_STYLE = {
    "ref": dict(color="0.35", ls="--", lw=1.2),
    "planned": dict(color="tab:blue", ls="-", lw=1.4),
    "projected": dict(color="tab:cyan", ls="-.", lw=1.2),
    "desired": dict(color="tab:green", ls="--", lw=1.2),
    "actual": dict(color="tab:orange", ls="-", lw=1.0),
}


class Data:
    """Column access by name; missing columns read as NaN."""

    def __init__(self, path):
        raw = np.genfromtxt(path, delimiter=",", names=True, dtype=float, invalid_raise=False)
        raw = np.atleast_1d(raw)
        self.names = set(raw.dtype.names or ())
        self.raw = raw
        self.n = len(raw)

    def __call__(self, name):
        if name in self.names:
            return np.asarray(self.raw[name], dtype=float)
        return np.full(self.n, np.nan)

    def has(self, name):
        return name in self.names and bool(np.any(np.isfinite(self(name))))


def runs(flag):
    """(start index, end index exclusive) of the runs where flag is True."""
    flag = np.asarray(flag, dtype=bool)
    if flag.size == 0:
        return []
    d = np.diff(np.concatenate(([0], flag.astype(int), [0])))
    return list(zip(np.nonzero(d == 1)[0], np.nonzero(d == -1)[0]))


def span(t, i0, i1):
    """Time span of the samples i0..i1-1 (each sample covers half a period either side)."""
    dt = np.median(np.diff(t)) if t.size > 1 else 0.0
    return t[i0] - 0.5 * dt, t[i1 - 1] + 0.5 * dt


def plot_if(ax, t, y, label, **style):
    if np.any(np.isfinite(y)):
        ax.plot(t, y, label=label, **style)
        return True
    return False


def add_switch_lines(ax, switch_times):
    for ts in switch_times:
        ax.axvline(ts, color="0.8", lw=0.6, zorder=0)


def gait_diagram(ax, t, mask, title):
    """Gait diagram: one row per limb (LF top), filled bar where the limb is in contact."""
    for row, limb in enumerate(LIMBS):
        on = ((mask >> row) & 1).astype(bool)
        bars = [(lambda s: (s[0], s[1] - s[0]))(span(t, i0, i1)) for i0, i1 in runs(on)]
        y = len(LIMBS) - 1 - row
        ax.broken_barh(bars, (y + 0.15, 0.7), facecolors=LIMB_COLOR[limb], alpha=0.55)
    ax.set_yticks(range(len(LIMBS)))
    ax.set_yticklabels([LIMB_SHORT[lb] for lb in reversed(LIMBS)], fontsize=7)
    ax.set_ylim(0, len(LIMBS))
    ax.tick_params(axis="x", labelbottom=False)
    ax.set_title(title, fontsize=9, loc="left")
    ax.grid(axis="x", color="0.9", lw=0.5)


def min_span(ax, span_min, nonneg=False):
    """Widen the y range to at least span_min and disable the offset notation, so that numerical noise
    is not blown up to fill the panel."""
    lo, hi = ax.get_ylim()
    if hi - lo < span_min:
        mid = 0.5 * (lo + hi)
        if nonneg:
            ax.set_ylim(-0.05 * span_min, 0.95 * span_min)
        else:
            ax.set_ylim(mid - 0.5 * span_min, mid + 0.5 * span_min)
    ax.ticklabel_format(axis="y", useOffset=False)


def legend(ax, **kw):
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        kw.setdefault("fontsize", 7)
        kw.setdefault("ncol", len(handles))
        kw.setdefault("loc", "best")
        ax.legend(handles, labels, framealpha=0.8, handlelength=2.2, **kw)


def com_panels(axes, d, t, switch_times):
    for ax, a in zip(axes, "xyz"):
        plot_if(ax, t, d("com_ref_" + a), "reference", drawstyle="steps-post", **SRC_STYLE["ref"])
        plot_if(ax, t, d("com_actual_" + a), "actual", **dict(SRC_STYLE["actual"], lw=2.4, alpha=0.6))
        plot_if(ax, t, d("com_planned_" + a), "planned", **SRC_STYLE["planned"])
        ax.set_ylabel(f"CoM {a} [m]", fontsize=8)
        add_switch_lines(ax, switch_times)
        err = np.abs(d("com_actual_" + a) - d("com_planned_" + a))
        if np.any(np.isfinite(err)):
            k = int(np.nanargmax(err))
            ax.text(
                0.995,
                0.04,
                f"max |actual-planned| = {1000 * err[k]:.1f} mm @ {t[k]:.2f} s",
                transform=ax.transAxes,
                ha="right",
                va="bottom",
                fontsize=6.5,
                color="0.3",
            )
        ax.margins(y=0.15)
        min_span(ax, 0.02)
    axes[0].set_title("(A) CoM (world frame)", fontsize=9, loc="left")
    legend(axes[0], loc="upper left")


def euler_panel(ax, d, t, switch_times):
    for a in "xyz":
        c = AXIS_COLOR[a]
        plot_if(ax, t, d("euler_ref_" + a), None, color=c, ls="--", lw=1.0, alpha=0.6, drawstyle="steps-post")
        plot_if(ax, t, d("euler_actual_" + a), None, color=c, lw=2.4, alpha=0.3)
        plot_if(ax, t, d("euler_planned_" + a), f"{a}", color=c, lw=1.1)
    ax.set_ylabel("base Euler [rad]", fontsize=8)
    ax.plot([], [], color="0.3", ls="--", label="ref")
    ax.plot([], [], color="0.3", lw=2.4, alpha=0.3, label="actual")
    add_switch_lines(ax, switch_times)
    legend(ax, loc="upper left", ncol=5)
    ax.margins(y=0.15)
    min_span(ax, 0.02)


def zmp_panels(axes, d, t, switch_times):
    for ax, a in zip(axes[:2], "xy"):
        plot_if(ax, t, d("zmp_actual_" + a), "actual", **dict(SRC_STYLE["actual"], lw=2.2, alpha=0.6))
        plot_if(ax, t, d("zmp_planned_" + a), "planned", **SRC_STYLE["planned"])
        plot_if(ax, t, d("zmp_projected_" + a), "projected", **SRC_STYLE["projected"])
        plot_if(ax, t, d("zmp_desired_" + a), "desired", **SRC_STYLE["desired"])
        ax.set_ylabel(f"ZMP {a} [m]", fontsize=8)
        add_switch_lines(ax, switch_times)
        ax.margins(y=0.15)
    axes[0].set_title("(B) ZMP (from the resultant wrenches)", fontsize=9, loc="left")
    legend(axes[0], loc="upper left")
    ax = axes[2]
    ax.axhline(0.0, color="k", lw=0.8)
    plot_if(ax, t, 1000 * d("zmp_planned_margin"), "planned", **SRC_STYLE["planned"])
    plot_if(ax, t, 1000 * d("zmp_projected_margin"), "projected", **SRC_STYLE["projected"])
    for name, lbl in (("zmp_planned_margin", "planned"), ("zmp_projected_margin", "projected")):
        m = d(name)
        if np.any(np.isfinite(m)):
            k = int(np.nanargmin(m))
            ax.plot(t[k], 1000 * m[k], "v", color=SRC_STYLE[lbl]["color"], ms=4)
    ax.set_ylabel("ZMP margin [mm]\n(+ inside)", fontsize=8)
    add_switch_lines(ax, switch_times)
    legend(ax, loc="lower left")


def force_panels(axes, d, t, switch_times):
    ax = axes[0]
    for a, alpha in (("x", 1.0), ("y", 0.45)):
        for src in ("planned", "projected", "desired"):
            st = dict(SRC_STYLE[src])
            st["alpha"] = alpha
            if a == "y":
                st["lw"] = 0.9
            plot_if(ax, t, d(f"{src}_f{a}"), f"{src} f{a}", **st)
    ax.set_ylabel("resultant fx, fy [N]", fontsize=8)
    ax.set_title("(B) resultant force (world frame, gravity removed)", fontsize=9, loc="left")
    legend(ax, loc="upper left", ncol=3)
    ax = axes[1]
    for src in ("planned", "projected", "desired"):
        plot_if(ax, t, d(f"{src}_fz"), src, **SRC_STYLE[src])
    ax.set_ylabel("resultant fz [N]", fontsize=8)
    legend(ax, loc="upper left")
    ax = axes[2]
    fp = np.stack([d(f"planned_f{a}") - d(f"projected_f{a}") for a in "xyz"])
    npj = np.stack([d(f"planned_n{a}") - d(f"projected_n{a}") for a in "xyz"])
    ef = np.sqrt(np.sum(fp**2, axis=0))
    en = np.sqrt(np.sum(npj**2, axis=0))
    mean_ef = np.nanmean(ef) if np.any(np.isfinite(ef)) else np.nan
    mean_en = np.nanmean(en) if np.any(np.isfinite(en)) else np.nan
    plot_if(ax, t, ef, f"|f_p - f_p'| [N] (mean {mean_ef:.1f})", color="tab:blue", lw=1.0)
    plot_if(ax, t, en, f"|n_p - n_p'| [Nm] (mean {mean_en:.1f})", color="tab:red", lw=1.0)
    ax.set_ylabel("projection\nerror", fontsize=8)
    legend(ax, loc="upper left")
    for ax, span_min in zip(axes, (2.0, 2.0, 0.5)):
        add_switch_lines(ax, switch_times)
        ax.margins(y=0.12)
        min_span(ax, span_min, nonneg=ax is axes[2])


def limb_panel(ax, d, t, limb, mask_bit, has_actual, switch_times):
    on = ((d.mask >> mask_bit) & 1).astype(bool)
    for i0, i1 in runs(on):
        t0, t1 = span(t, i0, i1)
        ax.axvspan(t0, t1, color=LIMB_COLOR[limb], alpha=0.07, lw=0)
    for a in "xyz":
        c = AXIS_COLOR[a]
        normal = a == "z"
        lw_act = 1.6 if normal else 0.9
        alpha = 1.0 if normal else 0.5
        if has_actual:
            plot_if(ax, t, d(f"{limb}_actual_f{a}"), None, color=c, lw=lw_act, alpha=alpha)
        plot_if(ax, t, d(f"{limb}_desired_f{a}"), None, color=c if not has_actual else "k",
                ls="--", lw=0.9 if has_actual else lw_act, alpha=alpha)
    ax.axhline(0.0, color="0.6", lw=0.5)
    ax.set_ylabel(f"{LIMB_SHORT[limb]} force [N]", fontsize=8)
    ax.text(0.005, 0.96, limb.replace("_", " "), transform=ax.transAxes, va="top", fontsize=8,
            color=LIMB_COLOR[limb], fontweight="bold",
            bbox=dict(facecolor="white", edgecolor="none", alpha=0.7, pad=1))
    fz = d(f"{limb}_desired_fz")
    if np.any(np.isfinite(fz)):
        k = int(np.nanargmax(fz))
        ax.text(0.995, 0.03, f"max desired fz = {fz[k]:.0f} N @ {t[k]:.2f} s", transform=ax.transAxes,
                va="bottom", ha="right", fontsize=6.5, color="0.3",
                bbox=dict(facecolor="white", edgecolor="none", alpha=0.7, pad=1))
    add_switch_lines(ax, switch_times)
    ax.margins(y=0.08)
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi + 0.22 * (hi - lo))  # headroom for the limb name and the legend


def limb_legend(ax, has_actual):
    for a in "xyz":
        lw = 1.6 if a == "z" else 0.9
        alpha = 1.0 if a == "z" else 0.5
        ax.plot([], [], color=AXIS_COLOR[a], lw=lw, alpha=alpha,
                ls="-" if has_actual else "--", label=f"f{a}" + (" (normal)" if a == "z" else ""))
    if has_actual:
        ax.plot([], [], color="k", ls="--", lw=0.9, label="desired")
        ax.plot([], [], color="0.4", ls="-", lw=1.4, label="actual")
    legend(ax, loc="upper center", ncol=5)


def timing_panel(ax, d):
    meds, labels = [], []
    for col, lbl in STAGES:
        v = d(col)
        meds.append(np.nanmedian(v) if np.any(np.isfinite(v)) else np.nan)
        labels.append(lbl)
    tot = d("t_total")
    tot_med = np.nanmedian(tot) if np.any(np.isfinite(tot)) else np.nansum(meds)
    tot_max = np.nanmax(tot) if np.any(np.isfinite(tot)) else np.nan
    y = np.arange(len(meds))[::-1]
    vals = np.nan_to_num(np.array(meds))
    ax.barh(y, vals, color="tab:gray", alpha=0.7, height=0.6)
    for yi, v in zip(y, meds):
        pct = f" ({100 * v / tot_med:.0f} %)" if tot_med and np.isfinite(v) else ""
        ax.text(v if np.isfinite(v) else 0, yi, f" {v:.1f}{pct}", va="center", fontsize=7)
    ax.set_yticks(y)
    ax.set_yticklabels(labels, fontsize=7)
    ax.set_xlim(0, max(1e-3, np.nanmax(vals)) * 1.45)
    ax.set_xlabel("median computation time per control cycle [us]", fontsize=8)
    p99 = np.nanpercentile(tot, 99) if np.any(np.isfinite(tot)) else np.nan
    ax.set_title(f"(D) timing: total median {tot_med:.1f} us, 99 % {p99:.1f} us, max {tot_max:.0f} us",
                 fontsize=9, loc="left")
    ax.tick_params(axis="x", labelsize=7)


def main(csv_path, png_path):
    d = Data(csv_path)
    name = os.path.splitext(os.path.basename(csv_path))[0]
    t = d("t")
    if d.n == 0 or not np.any(np.isfinite(t)):
        raise SystemExit(f"plot: no data in {csv_path}")
    mask_f = d("contact_mask")
    d.mask = np.where(np.isfinite(mask_f), mask_f, 0).astype(int)
    switch_idx = np.nonzero(np.diff(d.mask))[0] + 1
    switch_times = [0.5 * (t[i - 1] + t[i]) for i in switch_idx]

    ever = {}
    for bit, limb in enumerate(LIMBS):
        in_mask = bool(np.any((d.mask >> bit) & 1))
        fz = d(f"{limb}_desired_fz")
        ever[limb] = in_mask or bool(np.nanmax(np.abs(fz), initial=0.0) > 1.0)
    limbs_used = [lb for lb in LIMBS if ever[lb]]
    # Actual wrenches are "available" when some limb actually measured more than 1 N.
    act = np.concatenate([np.abs(d(f"{lb}_actual_f{a}")) for lb in LIMBS for a in "xyz"])
    has_actual = bool(np.nanmax(act, initial=0.0) > 1.0)
    hands_used = ever["left_hand"] or ever["right_hand"]
    zmp_mode = d.has("zmp_planned_y") and not hands_used

    fig = plt.figure(figsize=(13, 12.5), dpi=100)
    left = fig.add_gridspec(8, 1, left=0.065, right=0.485, top=0.93, bottom=0.05, hspace=0.22,
                            height_ratios=[0.45, 1, 1, 1, 0.8, 1, 1, 0.7])
    n_limb = max(1, len(limbs_used))
    # The right gait diagram gets the same height as the left one, so that both line up.
    gait_pos = left[0].get_position(fig)
    ax_gait_r = fig.add_axes([0.565, gait_pos.y0, 0.985 - 0.565, gait_pos.height])
    right = fig.add_gridspec(n_limb, 1, left=0.565, right=0.985, top=gait_pos.y0 - 0.035, bottom=0.3,
                             hspace=0.22)
    right_t = fig.add_gridspec(1, 1, left=0.64, right=0.985, top=0.23, bottom=0.05)
    ax_gait_l = fig.add_subplot(left[0])
    ax_l = [fig.add_subplot(left[i], sharex=ax_gait_l) for i in range(1, 8)]
    ax_gait_r.sharex(ax_gait_l)
    ax_r = [fig.add_subplot(right[i], sharex=ax_gait_l) for i in range(n_limb)]
    ax_time = fig.add_subplot(right_t[0])

    gait_diagram(ax_gait_l, t, d.mask, "contact state")
    gait_diagram(ax_gait_r, t, d.mask, "contact state")
    com_panels(ax_l[0:3], d, t, switch_times)
    euler_panel(ax_l[3], d, t, switch_times)
    if zmp_mode:
        zmp_panels(ax_l[4:7], d, t, switch_times)
    else:
        force_panels(ax_l[4:7], d, t, switch_times)

    if limbs_used:
        for ax, limb in zip(ax_r, limbs_used):
            limb_panel(ax, d, t, limb, LIMBS.index(limb), has_actual, switch_times)
        note = "" if has_actual else "; desired only (no actual data)"
        ax_r[0].set_title("(C) contact force per limb (limb-end frame, z = normal" + note + ")", fontsize=9,
                          loc="left")
        limb_legend(ax_r[0], has_actual)
    else:
        ax_r[0].text(0.5, 0.5, "no limb in contact", ha="center", va="center", transform=ax_r[0].transAxes)
        ax_r[0].set_title("(C) contact force per limb", fontsize=9, loc="left")

    for ax in ax_l[:-1] + ax_r[:-1]:
        ax.tick_params(axis="x", labelbottom=False)
    for ax in ax_l + ax_r:
        ax.tick_params(labelsize=7)
        ax.grid(color="0.92", lw=0.5)
    for ax in (ax_l[-1], ax_r[-1]):
        ax.set_xlabel("time [s]", fontsize=8)
        ax.tick_params(axis="x", labelbottom=True)
    if t.size > 1 and t[-1] > t[0]:
        ax_gait_l.set_xlim(t[0] - 0.5 * (t[1] - t[0]), t[-1])
    timing_panel(ax_time, d)

    bad = int(np.sum(np.nan_to_num(d("status"), nan=0.0) != 0))
    sub = f"{t[-1] - t[0]:.2f} s, {d.n} cycles"
    if bad:
        sub += f", {bad} cycles with status != 0"
    fig.suptitle(f"{name}  ({sub})", fontsize=13, fontweight="bold", y=0.975)
    fig.text(0.5, 0.948, "reference dashed gray, planned blue, projected cyan, desired green dashed, actual orange;"
             " thin vertical lines = contact switches", ha="center", fontsize=8, color="0.3")
    os.makedirs(os.path.dirname(os.path.abspath(png_path)), exist_ok=True)
    fig.savefig(png_path)
    plt.close(fig)
    print(f"plot: {png_path}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: /usr/bin/python3 scripts/plot_scenario.py <in.csv> <out.png>")
    main(sys.argv[1], sys.argv[2])
