#!/usr/bin/python3
"""Plots the CSV of examples/planner_step.cpp: reference vs planned CoM and yaw, planned wrench.

    /usr/bin/python3 scripts/plot_planner_step.py out/planner_step.csv out/planner_step.png
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main(csv_path, png_path):
    d = np.genfromtxt(csv_path, delimiter=",", names=True)
    fig, axes = plt.subplots(3, 1, figsize=(9, 9), sharex=True)
    colors = {"x": "tab:red", "y": "tab:green", "z": "tab:blue"}
    ax = axes[0]
    for a in "xy":
        ax.plot(d["t"], d["ref_" + a], "--", color=colors[a], alpha=0.6, label=f"reference {a}")
        ax.plot(d["t"], d[a], color=colors[a], label=f"planned {a}")
    ax.set_ylabel("CoM [m]")
    ax.legend(ncol=2, fontsize=8)
    ax.set_title("6-DoF centroidal preview control (Table I defaults, 2 ms control, 5 ms horizon)")
    ax = axes[1]
    ax.plot(d["t"], d["ref_z"], "--", color=colors["z"], alpha=0.6, label="reference z")
    ax.plot(d["t"], d["z"], color=colors["z"], label="planned z")
    ax2 = ax.twinx()
    ax2.plot(d["t"], d["ref_yaw"], "--", color="tab:purple", alpha=0.6, label="reference yaw")
    ax2.plot(d["t"], d["yaw"], color="tab:purple", label="planned yaw")
    ax.set_ylabel("CoM z [m]")
    ax2.set_ylabel("yaw [rad]")
    ax.legend(loc="upper left", fontsize=8)
    ax2.legend(loc="lower left", fontsize=8)
    ax = axes[2]
    for a in "xyz":
        ax.plot(d["t"], d["f" + a], color=colors[a], label=f"resultant force {a}")
    ax.set_ylabel("planned resultant force [N]")
    ax.set_xlabel("time [s]")
    ax.legend(fontsize=8)
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(png_path, dpi=110)
    print(f"plot: {png_path}")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    main(sys.argv[1], sys.argv[2])
