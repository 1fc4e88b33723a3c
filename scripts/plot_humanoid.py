#!/usr/bin/python3
"""Paper-style plots (Fig. 3) of a full-body run written by mcpc-sim (or run_humanoid).

usage: /usr/bin/python3 scripts/plot_humanoid.py RUN.csv OUT.png

(A) CoM x and y: reference, planned, desired and actual (ground truth) with the estimate;
(B) ZMP x and y: planned (w^p), desired (distributed w_i^d) and measured (F/T sensors);
(C) vertical force of each limb in contact, desired against measured; (D) base tilt.
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    d = np.genfromtxt(sys.argv[1], delimiter=",", names=True)
    t = d["t"]
    fig, ax = plt.subplots(3, 2, figsize=(12, 9), sharex=True)
    for col, axis in enumerate("xy"):
        a = ax[0, col]
        a.plot(t, d["com_ref_" + axis], "k--", lw=1, label="reference $c^{ref}$")
        a.plot(t, d["com_planned_" + axis], "C0", lw=1.5, label="planned $c^p$")
        a.plot(t, d["com_desired_" + axis], "C2", lw=1, label="desired $c^d$")
        a.plot(t, d["com_true_" + axis], "C3", lw=1.5, label="actual $c^a$ (ground truth)")
        a.plot(t, d["com_estimated_" + axis], "C3:", lw=1, label="estimate")
        a.set_ylabel("CoM %s [m]" % axis)
        a = ax[1, col]
        a.plot(t, d["zmp_planned_" + axis], "C0", lw=1.5, label="planned")
        a.plot(t, d["zmp_desired_" + axis], "C2", lw=1, label="desired")
        a.plot(t, d["zmp_measured_" + axis], "C3", lw=1, alpha=0.8, label="measured (F/T)")
        a.set_ylabel("ZMP %s [m]" % axis)
    ax[0, 0].legend(fontsize=8)
    ax[1, 0].legend(fontsize=8)
    a = ax[2, 0]
    limbs = ["left_foot", "right_foot", "left_hand", "right_hand"]
    for i, limb in enumerate(limbs):
        mask = (d["contact_mask"].astype(int) >> i) & 1
        if not mask.any():
            continue
        des = np.where(mask, d[limb + "_desired_fz"], np.nan)
        mea = np.where(mask, d[limb + "_measured_fz"], np.nan)
        a.plot(t, des, "C%d" % i, lw=1.5, label=limb + " desired")
        a.plot(t, mea, "C%d" % i, lw=0.8, alpha=0.7, ls="--", label=limb + " measured")
    a.set_ylabel("limb normal force $f_z$ [N]")
    a.set_xlabel("time [s]")
    a.legend(fontsize=7, ncol=2)
    a = ax[2, 1]
    a.plot(t, d["tilt_deg"], "C4")
    a.set_ylabel("base tilt [deg]")
    a.set_xlabel("time [s]")
    fig.suptitle("%s: full-body run in MuJoCo (controller sees encoders, F/T, IMU)"
                 % sys.argv[1].split("/")[-1].replace(".csv", ""))
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=90)


if __name__ == "__main__":
    main()
