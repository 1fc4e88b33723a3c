#!/usr/bin/python3
"""Makes a motion file the repo does not ship from one it does, by changes that should not matter.

    /usr/bin/python3 scripts/transform_motion.py IN.yaml OUT.yaml [--yaw DEG] [--translate X,Y,Z]
        [--retime FACTOR] [--shift-time S] [--name NAME]
    /usr/bin/python3 scripts/transform_motion.py --ladder SPACING,RUNGS OUT.yaml [...same options]

--yaw DEG         turns the whole scene about the world z axis through the origin: every contact
                  position and orientation, moving-contact amplitudes (world vectors), swing
                  mid_offsets (world vectors), the ladder rule's centre and direction and the
                  Euler keyframes' yaw (ZYX: R' = Rz(a) Rz(y) Ry(p) Rx(r) = Rz(y + a) Ry(p) Rx(r),
                  exact).
--translate X,Y,Z moves it (after turning): contact positions and the ladder centre (x, y).
--retime FACTOR   multiplies every time by FACTOR: phase starts and ends, Euler keyframe times
                  and the periods of moving contacts (so each contact moves the same way within
                  its phases; pass --keep-periods to keep the periods).
--shift-time S    adds S to every time (phases, keyframes; moving-contact phases are shifted so
                  the surfaces are where they were at the same point of the motion).
--name NAME       renames the motion (nothing may depend on the name).
--ladder S,N      writes the ladder of scripts/gen_motions.py with rung spacing S [m] climbing N
                  rungs first, and transforms that.

Every key of the format (docs/motion.md, src/io/motion_file.cpp) is handled; a key this script
does not know is an error, so the format cannot grow past it silently. Numbers are written with
repr() (17 significant digits), so a far translation keeps the geometry to the double's precision.
Only the standard library, PyYAML and scripts/gen_motions.py are used.
"""
import argparse
import io
import math
import os
import sys

import yaml

HERE = os.path.dirname(os.path.abspath(__file__))

ROOT_KEYS = {"name", "description", "centroidal_only", "controller", "defaults", "reference",
             "contacts", "limbs"}
DEFAULT_KEYS = {"mu", "margin", "size", "swing_height", "grasp_radius", "grasp_width",
                "grasp_points"}
REFERENCE_KEYS = {"rule", "vertical_offset", "inward_offset", "ladder_centre", "ladder_forward",
                  "ladder_behind", "ladder_forward_offset", "ladder_offset_on_hand_swing_only",
                  "euler_keyframes"}
# free_rotation names the contact's own axis (a surface's normal, a bar's axis): it turns with the
# contact, so it is copied as it is, like the lengths.
CONTACT_KEYS = {"kind", "position", "rpy", "rpy_deg", "mu", "margin", "size", "centre",
                "vertices", "radius", "width", "points_around", "moving", "free_rotation"}
MOVING_KEYS = {"translation", "rotation_deg", "period", "phase_deg"}
PHASE_KEYS = {"start", "end", "contact", "swing"}
SWING_KEYS = {"height", "mid_offset"}


class Transform:
    def __init__(self, yaw_deg=0.0, translate=(0.0, 0.0, 0.0), retime=1.0, shift_time=0.0,
                 keep_periods=False):
        if not retime > 0.0:
            raise ValueError("--retime must be > 0")
        self.yaw = math.radians(yaw_deg)
        self.c, self.s = math.cos(self.yaw), math.sin(self.yaw)
        self.translate = [float(v) for v in translate]
        self.retime = float(retime)
        self.shift = float(shift_time)
        self.keep_periods = keep_periods

    def rot(self, v):
        """Rz(yaw) v for a 2- or 3-vector (a world direction)."""
        x, y = float(v[0]), float(v[1])
        out = [self.c * x - self.s * y, self.s * x + self.c * y]
        return out + [float(v[2])] if len(v) == 3 else out

    def point(self, v):
        """Rz(yaw) v + translation for a world point (2D: the horizontal part)."""
        r = self.rot(v)
        return [r[i] + self.translate[i] for i in range(len(r))]

    def time(self, t):
        return self.retime * float(t) + self.shift


def check(mapping, allowed, where):
    if not isinstance(mapping, dict):
        raise SystemExit("%s: must be a map" % where)
    unknown = set(mapping) - allowed
    if unknown:
        raise SystemExit("%s: keys this script does not know: %s" % (where, sorted(unknown)))


def contact(c, tf, where):
    check(c, CONTACT_KEYS, where)
    out = dict(c)
    out["position"] = tf.point(c["position"])
    if tf.yaw != 0.0:
        if "rpy" in c:
            r = [float(a) for a in c["rpy"]]
            out["rpy"] = [r[0], r[1], r[2] + tf.yaw]
        else:
            r = [float(a) for a in c.get("rpy_deg", [0, 0, 0])]
            out["rpy_deg"] = [r[0], r[1], r[2] + math.degrees(tf.yaw)]
    if "moving" in c:
        m = c["moving"]
        check(m, MOVING_KEYS, where + ".moving")
        mo = dict(m)
        if "translation" in m:
            mo["translation"] = tf.rot(m["translation"])
        if "rotation_deg" in m:  # an axis-angle vector in the world frame
            mo["rotation_deg"] = tf.rot(m["rotation_deg"])
        period = float(m["period"])
        new_period = period if tf.keep_periods else tf.retime * period
        mo["period"] = new_period
        # s = sin(2 pi t / T + phase): the motion at t' = retime t + shift is the original's at t
        # when 2 pi t' / T' + phase' = 2 pi t / T + phase.
        phase = math.radians(float(m.get("phase_deg", 0.0)))
        if not tf.keep_periods:
            phase -= 2.0 * math.pi * tf.shift / new_period
        mo["phase_deg"] = math.degrees(math.remainder(phase, 2.0 * math.pi))
        out["moving"] = mo
    return out


def transform(doc, tf, name=None):
    check(doc, ROOT_KEYS, "(root)")
    out = dict(doc)
    if name is not None:
        out["name"] = name
    if "defaults" in doc:
        check(doc["defaults"], DEFAULT_KEYS, "defaults")  # lengths and counts: invariant
    if "reference" in doc:
        ref = doc["reference"]
        check(ref, REFERENCE_KEYS, "reference")
        r = dict(ref)
        if "ladder_centre" in ref:
            r["ladder_centre"] = tf.point(ref["ladder_centre"])
        elif tf.yaw != 0.0 or any(tf.translate[:2]):
            r["ladder_centre"] = tf.point([0.0, 0.0])  # the default (0, 0) moves too
        if "ladder_forward" in ref:
            r["ladder_forward"] = tf.rot(ref["ladder_forward"])
        elif tf.yaw != 0.0:
            r["ladder_forward"] = tf.rot([1.0, 0.0])
        if "euler_keyframes" in ref:
            ks = []
            for i, k in enumerate(ref["euler_keyframes"]):
                check(k, {"t", "rpy", "rpy_deg"}, "reference.euler_keyframes[%d]" % i)
                kk = dict(k)
                kk["t"] = tf.time(k["t"])
                if "rpy" in k:
                    e = [float(a) for a in k["rpy"]]
                    kk["rpy"] = [e[0], e[1], e[2] + tf.yaw]
                else:
                    e = [float(a) for a in k.get("rpy_deg", [0, 0, 0])]
                    kk["rpy_deg"] = [e[0], e[1], e[2] + math.degrees(tf.yaw)]
                ks.append(kk)
            r["euler_keyframes"] = ks
        out["reference"] = r
    if "contacts" in doc:
        out["contacts"] = {n: contact(c, tf, "contacts." + n) for n, c in doc["contacts"].items()}
    limbs = {}
    for limb, phases in doc["limbs"].items():
        new = []
        for i, ph in enumerate(phases):
            where = "limbs.%s[%d]" % (limb, i)
            check(ph, PHASE_KEYS, where)
            p = dict(ph)
            p["start"], p["end"] = tf.time(ph["start"]), tf.time(ph["end"])
            if "contact" in ph and isinstance(ph["contact"], dict):
                p["contact"] = contact(ph["contact"], tf, where + ".contact")
            if "swing" in ph and isinstance(ph["swing"], dict):
                check(ph["swing"], SWING_KEYS, where + ".swing")
                s = dict(ph["swing"])
                if "mid_offset" in s:
                    s["mid_offset"] = tf.rot(s["mid_offset"])
                p["swing"] = s
            new.append(p)
        limbs[limb] = new
    out["limbs"] = limbs
    return out


class Dumper(yaml.SafeDumper):
    pass


def _float(dumper, v):
    if v == int(v) and abs(v) < 1e15:  # 0.0 -> 0, 1000.0 -> 1000 (the loader takes both)
        return dumper.represent_int(int(v))
    return dumper.represent_scalar("tag:yaml.org,2002:float", repr(v))


Dumper.add_representer(float, _float)


def dump(doc):
    """Block style for the top levels, flow style for each contact and phase (as the shipped
    files are written)."""
    buf = io.StringIO()
    buf.write("# Written by scripts/transform_motion.py. Format: docs/motion.md\n")
    for key in ("name", "description", "centroidal_only"):
        if key in doc:
            buf.write(yaml.dump({key: doc[key]}, Dumper=Dumper, width=1 << 20, sort_keys=False))
    for key in ("controller", "defaults", "reference"):
        if key in doc:
            buf.write(yaml.dump({key: doc[key]}, Dumper=Dumper, default_flow_style=True,
                                width=1 << 20, sort_keys=False).replace("{" + key + ": ", key + ": ", 1)[:-2]
                      + "\n")
    if "contacts" in doc:
        buf.write("contacts:\n")
        for n, c in doc["contacts"].items():
            buf.write("  " + yaml.dump({n: c}, Dumper=Dumper, default_flow_style=True,
                                       width=1 << 20, sort_keys=False)[1:-2] + "\n")
    buf.write("limbs:\n")
    for limb, phases in doc["limbs"].items():
        buf.write("  %s:\n" % limb)
        for p in phases:
            buf.write("    - " + yaml.dump(p, Dumper=Dumper, default_flow_style=True,
                                           width=1 << 20, sort_keys=False).strip() + "\n")
    return buf.getvalue()


def ladder_source(spacing, rungs):
    sys.path.insert(0, HERE)
    import gen_motions  # noqa: E402 (the generator of the shipped files)
    buf = io.StringIO()
    gen_motions.ladder(spacing=spacing, rungs=rungs, out=buf)
    return buf.getvalue()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("files", nargs="+", help="IN.yaml OUT.yaml, or OUT.yaml with --ladder "
                    "('-': stdout)")
    ap.add_argument("--yaw", type=float, default=0.0, help="turn about z [deg]")
    ap.add_argument("--translate", default="0,0,0", help="X,Y,Z [m]")
    ap.add_argument("--retime", type=float, default=1.0, help="time factor")
    ap.add_argument("--shift-time", type=float, default=0.0, help="time offset [s]")
    ap.add_argument("--keep-periods", action="store_true",
                    help="with --retime: keep the periods of moving contacts")
    ap.add_argument("--name", default=None, help="new motion name")
    ap.add_argument("--ladder", default=None, help="SPACING,RUNGS: generate a ladder first")
    args = ap.parse_args(argv)
    if args.ladder is not None:
        if len(args.files) != 1:
            raise SystemExit("--ladder S,N takes one file, the output")
        spacing, rungs = args.ladder.split(",")
        text = ladder_source(float(spacing), int(rungs))
    else:
        if len(args.files) != 2:
            raise SystemExit("give IN.yaml OUT.yaml (or --ladder S,N OUT.yaml)")
        with open(args.files[0]) as f:
            text = f.read()
    out_path = args.files[-1]
    translate = [float(v) for v in args.translate.split(",")]
    if len(translate) != 3:
        raise SystemExit("--translate: X,Y,Z")
    tf = Transform(args.yaw, translate, args.retime, args.shift_time, args.keep_periods)
    result = dump(transform(yaml.safe_load(text), tf, args.name))
    if out_path == "-":
        sys.stdout.write(result)
    else:
        with open(out_path, "w") as f:
            f.write(result)


if __name__ == "__main__":
    main()
