#!/usr/bin/python3
"""Generates the mcpc humanoid ("mcpc_humanoid") as a URDF and an MJCF from ONE description.

The robot is an HRP-5P-like humanoid written for mcpc (HRP-5P's own model is not public):
about 105 kg, 1.8 m, CoM about 0.95 m high in the nominal crouch, 6-DoF legs, 7-DoF arms,
3 waist joints (yaw, pitch, roll), 6-axis F/T sensor frames at both ankles and wrists and an
IMU frame on the chest.

Both files are written from the tables below, so they cannot drift; tests/robot/test_model_files.cpp
loads both and checks that masses, inertias, joint names, axes and limits agree.

Usage:  /usr/bin/python3 scripts/gen_humanoid_model.py   (writes examples/models/mcpc_humanoid.*)

Files: mcpc_humanoid.urdf (mcpc's RobotModel), mcpc_humanoid.xml (MuJoCo: floor, light and the
robot, for the model tests) and mcpc_humanoid_robot.xml (MuJoCo: the robot alone, no floor, no
light; mcpc::sim::make_scene_xml embeds it into scenes generated from a motion).

Conventions
- Link frames: x forward, y left, z up at the zero configuration (all joints 0 = straight legs,
  arms hanging). Joint frames coincide with their child link frames (URDF convention).
- Contact frames (l_sole, r_sole, l_palm, r_palm): the z axis is the contact normal pointing from
  the contact surface into the limb, so a flat contact has the frame's z equal to the environment's
  surface normal. Grasp frames (l_grasp, r_grasp): origin on the axis of a grasped rung, y along it
  (the ContactSpec grasp convention), z from the bar towards the palm, x towards the finger tips.
- F/T sensor frames (l_ankle_ft, ...): MuJoCo's force/torque sensors report the force of the
  parent body on the child body in the site frame. The sensor site sits on the jointless body
  below it (sole plate, hand), so only that body's mass is "below the sensor".
"""

import math
import os
import sys
import xml.etree.ElementTree as ET

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
OUT_DIR = os.path.join(ROOT, "examples", "models")
NAME = "mcpc_humanoid"


# ----------------------------------------------------------------------------------------------
# Small helpers
# ----------------------------------------------------------------------------------------------
def rpy_to_matrix(rpy):
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def matrix_to_quat_wxyz(m):
    t = np.trace(m)
    if t > 0.0:
        s = math.sqrt(t + 1.0) * 2.0
        q = [0.25 * s, (m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = math.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k]) * 2.0
        q = [0.0, 0.0, 0.0, 0.0]
        q[0] = (m[k, j] - m[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (m[j, i] + m[i, j]) / s
        q[1 + k] = (m[k, i] + m[i, k]) / s
    q = np.array(q)
    return q / np.linalg.norm(q)


def box_inertia(mass, sx, sy, sz):
    """Inertia [kg m^2] of a solid box of full side lengths sx, sy, sz [m] about its centre."""
    return np.diag([mass * (sy * sy + sz * sz) / 12.0,
                    mass * (sx * sx + sz * sz) / 12.0,
                    mass * (sx * sx + sy * sy) / 12.0])


def cyl_inertia(mass, radius, length):
    """Inertia of a solid cylinder along z."""
    ixx = mass * (3.0 * radius * radius + length * length) / 12.0
    return np.diag([ixx, ixx, 0.5 * mass * radius * radius])


def tilted(inertia, rpy):
    """Inertia with principal axes rotated by rpy (gives realistic non-zero products of inertia)."""
    r = rpy_to_matrix(rpy)
    return r @ inertia @ r.T


def fmt(v):
    return " ".join(repr(float(x)) for x in v)


# ----------------------------------------------------------------------------------------------
# The single source description
# ----------------------------------------------------------------------------------------------
class Link:
    def __init__(self, name, parent=None, joint=None, jtype="fixed", axis=(0, 0, 0), xyz=(0, 0, 0),
                 rpy=(0, 0, 0), mass=0.0, com=(0, 0, 0), inertia=None, limit=None, group=None,
                 boxes=(), capsule=None, site=False, ft=False):
        self.name, self.parent, self.joint, self.jtype = name, parent, joint, jtype
        self.axis, self.xyz, self.rpy = np.array(axis, float), np.array(xyz, float), np.array(rpy, float)
        self.mass, self.com = mass, np.array(com, float)
        self.inertia = np.zeros((3, 3)) if inertia is None else np.array(inertia, float)
        self.limit = limit  # (lower [rad], upper [rad], velocity [rad/s], effort [N m])
        self.group = group  # actuator group (gains, armature, damping)
        self.boxes = boxes  # collision boxes: (name, pos, half sizes, rpy)
        self.capsule = capsule  # visual capsule (from, to, radius) in link frame
        self.site = site  # massless frame (URDF link without inertial, MJCF site)
        # F/T sensor frame: its single child link is the body "below the sensor"; in the MJCF the
        # sensor site is placed in that child body (MuJoCo measures the child's interaction with
        # its parent), and the child body is attached to the sensor frame's parent body.
        self.ft = ft


# Actuator groups: PD gains of the position servo (kp [N m/rad], kd [N m s/rad]), rotor inertia
# reflected through the reduction (armature [kg m^2]) and viscous joint damping [N m s/rad].
# Legs: 30000 / 300 (damping ratio 0.8 with the armature). With the earlier 8000 / 250 (a 31 ms
# lag) a swing foot ran 3 cm below and 2 cm ahead of its path at lift-off and its toe caught the
# 120 mm stair riser in walk_stairs; the stiffer servo keeps it within a few mm, as a
# high-reduction position servo of a humanoid does. Explicit stability at 2 ms: kd dt / I = 0.5.
GROUPS = {
    "leg": dict(kp=30000.0, kd=300.0, armature=1.2, damping=20.0),
    "waist": dict(kp=6000.0, kd=200.0, armature=1.0, damping=20.0),
    "arm": dict(kp=1500.0, kd=40.0, armature=0.3, damping=5.0),
    "wrist": dict(kp=500.0, kd=10.0, armature=0.08, damping=1.0),
}

LEG_UP = 0.42  # thigh length [m]
LEG_LOW = 0.40  # shank length [m]
ANKLE_H = 0.10  # ankle axis above the sole [m]
FOOT = (0.24, 0.14)  # sole length x width [m]


def rpy_of_columns(x, y, z):
    """URDF rpy (R = Rz(yaw) Ry(pitch) Rx(roll)) of the rotation with columns x, y, z."""
    r = [[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]]
    pitch = math.asin(max(-1.0, min(1.0, -r[2][0])))
    if abs(math.cos(pitch)) > 1e-9:
        roll = math.atan2(r[2][1], r[2][2])
        yaw = math.atan2(r[1][0], r[0][0])
    else:  # gimbal lock: put everything into yaw
        roll = 0.0
        yaw = math.atan2(-r[0][1], r[1][1])
    return (roll, pitch, yaw)


def build():
    L = []
    # Pelvis: the floating base.
    L.append(Link("pelvis", mass=14.0, com=(0.0, 0.0, 0.02),
                  inertia=tilted(box_inertia(14.0, 0.22, 0.32, 0.18), (0.0, 0.03, 0.0)),
                  capsule=((0, -0.1, 0), (0, 0.1, 0), 0.09)))
    # Waist: yaw, pitch, roll about one point 0.12 m above the pelvis origin.
    L.append(Link("waist_y_link", "pelvis", "waist_y", "revolute", (0, 0, 1), (0, 0, 0.12),
                  mass=1.5, com=(0, 0, -0.01), inertia=cyl_inertia(1.5, 0.07, 0.06),
                  limit=(-1.0, 1.0, 3.0, 300.0), group="waist"))
    L.append(Link("waist_p_link", "waist_y_link", "waist_p", "revolute", (0, 1, 0),
                  mass=1.5, com=(0, 0, 0.0), inertia=box_inertia(1.5, 0.08, 0.12, 0.08),
                  limit=(-0.5, 1.2, 3.0, 400.0), group="waist"))
    # Chest: torso, head, batteries, computers (HRP-5P carries its battery in the chest).
    chest_m = 27.0
    L.append(Link("chest", "waist_p_link", "waist_r", "revolute", (1, 0, 0),
                  mass=chest_m, com=(-0.02, 0.0, 0.20),
                  inertia=tilted(box_inertia(chest_m, 0.30, 0.42, 0.56), (0.0, 0.05, 0.0)),
                  limit=(-0.5, 0.5, 3.0, 400.0), group="waist",
                  capsule=((0, 0, 0.05), (0, 0, 0.52), 0.16)))
    L.append(Link("imu", "chest", xyz=(0.0, 0.0, 0.20), site=True))

    for side, s in (("l", 1.0), ("r", -1.0)):
        # ---- leg: hip yaw, hip roll, hip pitch, knee pitch, ankle pitch, ankle roll
        L.append(Link(f"{side}_hip_y_link", "pelvis", f"{side}_hip_y", "revolute", (0, 0, 1),
                      (0, s * 0.10, -0.08), mass=1.6, com=(0, 0, -0.03),
                      inertia=cyl_inertia(1.6, 0.06, 0.08),
                      limit=(-0.6 if s > 0 else -1.0, 1.0 if s > 0 else 0.6, 4.0, 200.0), group="leg"))
        L.append(Link(f"{side}_hip_r_link", f"{side}_hip_y_link", f"{side}_hip_r", "revolute",
                      (1, 0, 0), (0, 0, -0.08), mass=2.2, com=(0, 0, 0),
                      inertia=box_inertia(2.2, 0.10, 0.10, 0.10),
                      limit=(-0.4 if s > 0 else -0.8, 0.8 if s > 0 else 0.4, 4.0, 400.0), group="leg"))
        L.append(Link(f"{side}_hip_p_link", f"{side}_hip_r_link", f"{side}_hip_p", "revolute",
                      (0, 1, 0), mass=9.0, com=(0.01, s * 0.005, -0.16),
                      inertia=tilted(cyl_inertia(9.0, 0.08, LEG_UP), (s * 0.04, 0.03, 0.0)),
                      limit=(-2.2, 0.8, 5.0, 500.0), group="leg",
                      capsule=((0, 0, -0.04), (0, 0, -LEG_UP + 0.04), 0.07)))
        L.append(Link(f"{side}_knee_p_link", f"{side}_hip_p_link", f"{side}_knee_p", "revolute",
                      (0, 1, 0), (0, 0, -LEG_UP), mass=5.0, com=(0.0, 0.0, -0.15),
                      inertia=tilted(cyl_inertia(5.0, 0.06, LEG_LOW), (0.0, -0.02, 0.0)),
                      limit=(0.0, 2.6, 6.0, 600.0), group="leg",
                      capsule=((0, 0, -0.04), (0, 0, -LEG_LOW + 0.04), 0.055)))
        L.append(Link(f"{side}_ankle_p_link", f"{side}_knee_p_link", f"{side}_ankle_p", "revolute",
                      (0, 1, 0), (0, 0, -LEG_LOW), mass=0.8, com=(0, 0, 0),
                      inertia=box_inertia(0.8, 0.06, 0.06, 0.06),
                      limit=(-1.4, 1.0, 5.0, 400.0), group="leg"))
        L.append(Link(f"{side}_ankle_r_link", f"{side}_ankle_p_link", f"{side}_ankle_r", "revolute",
                      (1, 0, 0), mass=2.0, com=(0.01, 0, -0.03),
                      inertia=box_inertia(2.0, 0.16, 0.10, 0.05),
                      limit=(-0.6, 0.6, 5.0, 250.0), group="leg"))
        # F/T sensor 0.06 m below the ankle axis; the sole plate (0.6 kg) hangs below it.
        L.append(Link(f"{side}_ankle_ft", f"{side}_ankle_r_link", xyz=(0, 0, -0.06), site=True,
                      ft=True))
        L.append(Link(f"{side}_sole", f"{side}_ankle_ft", xyz=(0.02, 0, -ANKLE_H + 0.06), mass=0.6,
                      com=(0, 0, 0.01), inertia=box_inertia(0.6, FOOT[0], FOOT[1], 0.02),
                      boxes=((f"{side}_sole_geom", (0, 0, 0.01), (FOOT[0] / 2, FOOT[1] / 2, 0.01),
                              (0, 0, 0)),)))

        # ---- arm: shoulder pitch, roll, yaw, elbow pitch, wrist yaw, pitch, roll
        L.append(Link(f"{side}_shoulder_p_link", "chest", f"{side}_shoulder_p", "revolute",
                      (0, 1, 0), (0.0, s * 0.24, 0.36), mass=1.8, com=(0, s * 0.02, 0),
                      inertia=cyl_inertia(1.8, 0.06, 0.10),
                      limit=(-3.1, 1.0, 4.0, 200.0), group="arm"))
        L.append(Link(f"{side}_shoulder_r_link", f"{side}_shoulder_p_link", f"{side}_shoulder_r",
                      "revolute", (1, 0, 0), mass=1.4, com=(0, 0, -0.03),
                      inertia=box_inertia(1.4, 0.09, 0.09, 0.10),
                      limit=(-0.3 if s > 0 else -2.8, 2.8 if s > 0 else 0.3, 4.0, 200.0),
                      group="arm"))
        L.append(Link(f"{side}_shoulder_y_link", f"{side}_shoulder_r_link", f"{side}_shoulder_y",
                      "revolute", (0, 0, 1), (0, 0, -0.14), mass=2.0, com=(0, 0, -0.06),
                      inertia=tilted(cyl_inertia(2.0, 0.05, 0.18), (0.02 * s, 0.0, 0.0)),
                      limit=(-2.0, 2.0, 4.0, 120.0), group="arm",
                      capsule=((0, 0, 0.10), (0, 0, -0.12), 0.05)))
        L.append(Link(f"{side}_elbow_p_link", f"{side}_shoulder_y_link", f"{side}_elbow_p",
                      "revolute", (0, 1, 0), (0, 0, -0.16), mass=1.3, com=(0, 0, -0.05),
                      inertia=cyl_inertia(1.3, 0.045, 0.12),
                      limit=(-2.6, 0.0, 4.0, 120.0), group="arm",
                      capsule=((0, 0, 0.0), (0, 0, -0.10), 0.045)))
        L.append(Link(f"{side}_wrist_y_link", f"{side}_elbow_p_link", f"{side}_wrist_y", "revolute",
                      (0, 0, 1), (0, 0, -0.12), mass=1.0, com=(0, 0, -0.07),
                      inertia=cyl_inertia(1.0, 0.04, 0.14),
                      limit=(-2.5, 2.5, 5.0, 60.0), group="wrist",
                      capsule=((0, 0, 0.0), (0, 0, -0.14), 0.04)))
        L.append(Link(f"{side}_wrist_p_link", f"{side}_wrist_y_link", f"{side}_wrist_p", "revolute",
                      (0, 1, 0), (0, 0, -0.16), mass=0.4, com=(0, 0, 0),
                      inertia=box_inertia(0.4, 0.05, 0.05, 0.05),
                      limit=(-2.0, 2.0, 5.0, 60.0), group="wrist"))
        L.append(Link(f"{side}_wrist_r_link", f"{side}_wrist_p_link", f"{side}_wrist_r", "revolute",
                      (1, 0, 0), mass=0.5, com=(0, 0, -0.02),
                      inertia=box_inertia(0.5, 0.06, 0.06, 0.04),
                      limit=(-2.0, 2.0, 5.0, 60.0), group="wrist"))
        # F/T sensor 0.04 m below the wrist axes; the hand (0.9 kg) hangs below it. The hand is a
        # palm plate whose face looks to the body side (-y for the left hand) with the fingers
        # straight below it, flush with the palm faces, so that the palm can lie flat on a wall
        # or a table. Grasps of rungs and rails are welds in the simulation (mcpc/mujoco/grasp.hpp),
        # not a finger mechanism.
        L.append(Link(f"{side}_wrist_ft", f"{side}_wrist_r_link", xyz=(0, 0, -0.04), site=True,
                      ft=True))
        L.append(Link(f"{side}_hand", f"{side}_wrist_ft", xyz=(0, 0, -0.01), mass=0.9,
                      com=(0, -s * 0.01, -0.07),
                      inertia=tilted(box_inertia(0.9, 0.09, 0.04, 0.14), (0.0, 0.0, 0.0)),
                      boxes=((f"{side}_palm_geom", (0, 0, -0.07), (0.045, 0.01, 0.07), (0, 0, 0)),
                             (f"{side}_finger_geom", (0, 0, -0.175), (0.045, 0.01, 0.035),
                              (0, 0, 0)))))
        L.append(Link(f"{side}_palm", f"{side}_hand", xyz=(0, -s * 0.01, -0.07),
                      rpy=(-s * math.pi / 2, 0, 0), site=True))
        # Grasp frame, the ContactSpec grasp convention: origin on the axis of a held bar of up to
        # 0.02 m radius (1 cm in front of the palm), y along the bar, z from the bar towards the
        # palm (out of the bar into the hand, like a surface contact's normal, so that a swing
        # or an approach leaves and meets the bar along z), x from the wrist towards the finger
        # tips. A rung or rail with z up is held from above, palm down. Columns in hand axes:
        # x = -z_h, y = -s x_h, z = s y_h.
        L.append(Link(f"{side}_grasp", f"{side}_hand", xyz=(0, -s * 0.04, -0.10),
                      rpy=rpy_of_columns((0, 0, -1), (-s, 0, 0), (0, s, 0)), site=True))
    return L


# Nominal crouch: knees bent so the CoM is about 0.95 m high, arms slightly abducted and bent.
CROUCH = {
    "l_hip_p": -0.42, "l_knee_p": 0.84, "l_ankle_p": -0.42,
    "r_hip_p": -0.42, "r_knee_p": 0.84, "r_ankle_p": -0.42,
    "l_shoulder_p": 0.15, "l_shoulder_r": 0.20, "l_elbow_p": -0.6,
    "r_shoulder_p": 0.15, "r_shoulder_r": -0.20, "r_elbow_p": -0.6,
}


# ----------------------------------------------------------------------------------------------
# Kinematics in Python (for the keyframe: pelvis height that puts the soles on the floor, and for
# printing the mass properties)
# ----------------------------------------------------------------------------------------------
def axis_rotation(axis, angle):
    a = axis / np.linalg.norm(axis)
    k = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * k @ k


def forward(links, q):
    poses = {}
    for l in links:
        if l.parent is None:
            poses[l.name] = (np.eye(3), np.zeros(3))
            continue
        rp, pp = poses[l.parent]
        r = rp @ rpy_to_matrix(l.rpy)
        p = pp + rp @ l.xyz
        if l.jtype == "revolute":
            r = r @ axis_rotation(l.axis, q.get(l.joint, 0.0))
        poses[l.name] = (r, p)
    return poses


def mass_properties(links, q):
    poses = forward(links, q)
    m = sum(l.mass for l in links)
    c = sum(l.mass * (poses[l.name][1] + poses[l.name][0] @ l.com) for l in links) / m
    return m, c, poses


# ----------------------------------------------------------------------------------------------
# URDF
# ----------------------------------------------------------------------------------------------
def write_urdf(links, path):
    robot = ET.Element("robot", name=NAME)
    robot.append(ET.Comment(" Generated by scripts/gen_humanoid_model.py - do not edit by hand. "))
    for l in links:
        link = ET.SubElement(robot, "link", name=l.name)
        if not l.site:
            inertial = ET.SubElement(link, "inertial")
            ET.SubElement(inertial, "origin", xyz=fmt(l.com), rpy="0 0 0")
            ET.SubElement(inertial, "mass", value=repr(float(l.mass)))
            i = l.inertia
            ET.SubElement(inertial, "inertia", ixx=repr(i[0, 0]), ixy=repr(i[0, 1]), ixz=repr(i[0, 2]),
                          iyy=repr(i[1, 1]), iyz=repr(i[1, 2]), izz=repr(i[2, 2]))
        for (gname, pos, half, rpy) in l.boxes:
            col = ET.SubElement(link, "collision", name=gname)
            ET.SubElement(col, "origin", xyz=fmt(pos), rpy=fmt(rpy))
            geom = ET.SubElement(col, "geometry")
            ET.SubElement(geom, "box", size=fmt(2.0 * np.array(half)))
        if l.parent is None:
            continue
        joint = ET.SubElement(robot, "joint", name=l.joint if l.joint else f"{l.name}_fixed",
                              type=l.jtype)
        ET.SubElement(joint, "parent", link=l.parent)
        ET.SubElement(joint, "child", link=l.name)
        ET.SubElement(joint, "origin", xyz=fmt(l.xyz), rpy=fmt(l.rpy))
        if l.jtype == "revolute":
            g = GROUPS[l.group]
            ET.SubElement(joint, "axis", xyz=fmt(l.axis))
            lo, hi, vel, eff = l.limit
            ET.SubElement(joint, "limit", lower=repr(lo), upper=repr(hi), velocity=repr(vel),
                          effort=repr(eff))
            ET.SubElement(joint, "dynamics", damping=repr(g["damping"]), friction="0.0")
    ET.indent(robot)
    ET.ElementTree(robot).write(path, encoding="utf-8", xml_declaration=True)


# ----------------------------------------------------------------------------------------------
# MJCF
# ----------------------------------------------------------------------------------------------
def write_mjcf(links, path, base_height, environment=True):
    """MJCF of the robot; with `environment` also the floor plane, its material and a light."""
    mj = ET.Element("mujoco", model=NAME)
    mj.append(ET.Comment(" Generated by scripts/gen_humanoid_model.py - do not edit by hand. "))
    ET.SubElement(mj, "compiler", angle="radian", inertiafromgeom="false")
    ET.SubElement(mj, "option", timestep="0.002", gravity="0 0 -9.80665", cone="elliptic",
                  integrator="Euler")
    default = ET.SubElement(mj, "default")
    ET.SubElement(default, "geom", contype="0", conaffinity="0", rgba="0.7 0.7 0.75 1")
    col = ET.SubElement(default, "default", attrib={"class": "contact"})
    ET.SubElement(col, "geom", contype="1", conaffinity="1", condim="6", friction="1.0 0.02 0.001",
                  solref="0.005 1", solimp="0.95 0.99 0.001", rgba="0.3 0.3 0.8 1")
    if environment:
        asset = ET.SubElement(mj, "asset")
        ET.SubElement(asset, "texture", name="grid", type="2d", builtin="checker", width="512",
                      height="512", rgb1="0.2 0.3 0.4", rgb2="0.3 0.4 0.5")
        ET.SubElement(asset, "material", name="grid", texture="grid", texrepeat="4 4")
    world = ET.SubElement(mj, "worldbody")
    if environment:
        ET.SubElement(world, "light", pos="0 0 4", dir="0 0 -1", directional="true")
        ET.SubElement(world, "geom", name="floor", type="plane", size="10 10 0.1", material="grid",
                      contype="1", conaffinity="1", condim="6", friction="1.0 0.02 0.001")

    bodies = {}
    by_name = {l.name: l for l in links}
    for l in links:
        if l.ft:
            continue  # written with its child body below
        if l.parent is not None and by_name[l.parent].ft:
            # Child of an F/T frame: attach to the frame's parent body, with the composed pose.
            ft = by_name[l.parent]
            r_ft = rpy_to_matrix(ft.rpy)
            r = r_ft @ rpy_to_matrix(l.rpy)
            pos = ft.xyz + r_ft @ l.xyz
            body = ET.SubElement(bodies[ft.parent], "body", name=l.name, pos=fmt(pos),
                                 quat=fmt(matrix_to_quat_wxyz(r)))
            # The sensor site in this body: the F/T frame's pose relative to the child body.
            r_child = rpy_to_matrix(l.rpy)
            ET.SubElement(body, "site", name=ft.name, pos=fmt(-(r_child.T @ l.xyz)),
                          quat=fmt(matrix_to_quat_wxyz(r_child.T)), size="0.01")
        elif l.parent is None:
            body = ET.SubElement(world, "body", name=l.name, pos=f"0 0 {base_height!r}")
            ET.SubElement(body, "freejoint", name="root")
        elif l.site:
            parent = bodies[l.parent]
            q = matrix_to_quat_wxyz(rpy_to_matrix(l.rpy))
            ET.SubElement(parent, "site", name=l.name, pos=fmt(l.xyz), quat=fmt(q), size="0.01")
            continue
        else:
            parent = bodies[l.parent]
            q = matrix_to_quat_wxyz(rpy_to_matrix(l.rpy))
            body = ET.SubElement(parent, "body", name=l.name, pos=fmt(l.xyz), quat=fmt(q))
            if l.jtype == "revolute":
                g = GROUPS[l.group]
                lo, hi, _, _ = l.limit
                ET.SubElement(body, "joint", name=l.joint, type="hinge", axis=fmt(l.axis),
                              limited="true", range=f"{lo!r} {hi!r}", armature=repr(g["armature"]),
                              damping=repr(g["damping"]))
        i = l.inertia
        ET.SubElement(body, "inertial", pos=fmt(l.com), mass=repr(float(l.mass)),
                      fullinertia=fmt([i[0, 0], i[1, 1], i[2, 2], i[0, 1], i[0, 2], i[1, 2]]))
        for (gname, pos, half, rpy) in l.boxes:
            q = matrix_to_quat_wxyz(rpy_to_matrix(rpy))
            ET.SubElement(body, "geom", attrib={"class": "contact"}, name=gname, type="box",
                          pos=fmt(pos), size=fmt(half), quat=fmt(q))
        if l.capsule is not None:
            a, b, r = l.capsule
            ET.SubElement(body, "geom", type="capsule", fromto=fmt(list(a) + list(b)), size=repr(r),
                          mass="0")
        bodies[l.name] = body

    actuator = ET.SubElement(mj, "actuator")
    for l in links:
        if l.jtype != "revolute":
            continue
        g = GROUPS[l.group]
        lo, hi, _, eff = l.limit
        # Position servo with PD: force = kp * ctrl - kp * q - kd * qdot (affine bias).
        ET.SubElement(actuator, "general", name=l.joint, joint=l.joint, ctrllimited="true",
                      ctrlrange=f"{lo!r} {hi!r}", forcelimited="true", forcerange=f"{-eff!r} {eff!r}",
                      gainprm=f"{g['kp']!r}", biastype="affine",
                      biasprm=f"0 {-g['kp']!r} {-g['kd']!r}")

    sensor = ET.SubElement(mj, "sensor")
    for side in ("l", "r"):
        for ft in ("ankle_ft", "wrist_ft"):
            ET.SubElement(sensor, "force", name=f"{side}_{ft}_force", site=f"{side}_{ft}")
            ET.SubElement(sensor, "torque", name=f"{side}_{ft}_torque", site=f"{side}_{ft}")
    ET.SubElement(sensor, "framequat", name="imu_quat", objtype="site", objname="imu")
    ET.SubElement(sensor, "gyro", name="imu_gyro", site="imu")
    ET.SubElement(sensor, "accelerometer", name="imu_acc", site="imu")

    # MuJoCo orders qpos depth-first through the body tree (children in document order).
    children = {}
    for l in links:
        children.setdefault(l.parent, []).append(l)
    joints = []

    def visit(link):
        if link.jtype == "revolute":
            joints.append(link)
        for c in children.get(link.name, []):
            visit(c)

    visit(links[0])
    qpos = [0.0, 0.0, base_height, 1.0, 0.0, 0.0, 0.0] + [CROUCH.get(l.joint, 0.0) for l in joints]
    ctrl = [CROUCH.get(l.joint, 0.0) for l in links if l.jtype == "revolute"]  # actuator order
    keyframe = ET.SubElement(mj, "keyframe")
    ET.SubElement(keyframe, "key", name="crouch", qpos=fmt(qpos), ctrl=fmt(ctrl))
    ET.indent(mj)
    ET.ElementTree(mj).write(path, encoding="utf-8", xml_declaration=False)


def main():
    links = build()
    names = [l.name for l in links]
    assert len(set(names)) == len(names)
    os.makedirs(OUT_DIR, exist_ok=True)
    m, c, poses = mass_properties(links, CROUCH)
    sole_z = poses["l_sole"][1][2]
    base_height = -sole_z  # pelvis height that puts the soles on z = 0 in the crouch
    m0, c0, poses0 = mass_properties(links, {})
    top = poses0["chest"][1][2] + 0.62 - poses0["l_sole"][1][2]
    write_urdf(links, os.path.join(OUT_DIR, NAME + ".urdf"))
    write_mjcf(links, os.path.join(OUT_DIR, NAME + ".xml"), base_height)
    write_mjcf(links, os.path.join(OUT_DIR, NAME + "_robot.xml"), base_height, environment=False)
    ndof = sum(1 for l in links if l.jtype == "revolute")
    print(f"{NAME}: {ndof} joints, mass {m:.3f} kg, height {top:.3f} m, "
          f"crouch CoM {c[2] + base_height:.4f} m above the soles (pelvis at {base_height:.4f} m), "
          f"straight-leg CoM {c0[2] - poses0['l_sole'][1][2]:.4f} m", file=sys.stderr)


if __name__ == "__main__":
    main()
