#!/usr/bin/python3
"""Plans a motion with the mcpc Python module and plots it.

Loads a motion file (default: examples/motions/walk_flat.yaml), samples its CoM reference on the
planner's horizon grid, runs the centroidal preview planner (eq. 3-7) through it, and plots the
reference, the plan and the planned contact force (Fig. 3 style). Also runs the motion on the
centroidal plant (sim::run_scenario) and overlays the actual CoM.

  PYTHONPATH=build/python /usr/bin/python3 examples/python/plan_motion.py [motion.yaml] [out.png]

With an installed mcpc, PYTHONPATH=<prefix>/lib/python3/dist-packages (see README "Python").
"""
import pathlib
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import mcpc  # noqa: E402

HORIZON_DT = 0.005  # planner horizon sampling period (Table I)
CONTROL_DT = 0.002  # control period (Sec. V-A)


def main():
    root = pathlib.Path(__file__).resolve().parents[2]
    path = sys.argv[1] if len(sys.argv) > 1 else str(root / "examples/motions/walk_flat.yaml")
    out = sys.argv[2] if len(sys.argv) > 2 else "plan_motion.png"
    motion = mcpc.load_motion(path)
    t0, t1 = motion.start_time, motion.end_time + 1.0
    # Row i of the reference is the sample at t0 + i * HORIZON_DT; plan() starts its clock at 0.
    grid = t0 + np.arange(int((t1 - t0 + 2.0) / HORIZON_DT) + 1) * HORIZON_DT
    reference = motion.reference_com(grid)
    steps = int((t1 - t0) / CONTROL_DT)
    plan = mcpc.plan(reference, steps, reference[0])
    run = mcpc.run_scenario(motion)
    log = run["log"]

    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for i, axis in enumerate("xy"):
        ax = axes[i]
        ax.plot(grid - t0, reference[:, i], "k--", lw=1, label="reference $c^{ref}$")
        ax.plot(plan["t"], plan["com"][:, i], label="plan $c^p$ (mcpc.plan)")
        ax.plot(log["t"] - t0, log["com_actual"][:, i], ":", label="actual $c^a$ (plant)")
        ax.set_ylabel(f"CoM {axis} [m]")
        ax.legend(loc="best", fontsize=8)
    axes[2].plot(plan["t"], plan["contact_wrench"][:, 2], label="planned contact force $f_z$")
    axes[2].axhline(105.0 * mcpc.GRAVITY, color="k", lw=0.5, label="m g")
    axes[2].set_ylabel("force [N]")
    axes[2].set_xlabel("time [s]")
    axes[2].legend(loc="best", fontsize=8)
    fig.suptitle(f"{motion.name}: max |c^a - c^d| {1e3 * run['max_tracking_error']:.2f} mm")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    print(f"plan_motion: {motion.name}, {steps} planner steps, wrote {out}")


if __name__ == "__main__":
    main()
