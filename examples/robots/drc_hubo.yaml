# DRC-HUBO (KAIST / Drexel, DARPA Robotics Challenge 2013-2015), from Debian's dart-doc package:
# the URDF as it is shipped, nothing corrected. Format: docs/robots.md.
#
# What the URDF says (and is kept): 43.985 kg, root link Body_TSY (the pelvis), 51 revolute joints
# of which 21 are fingers (3 on the left hand, 4 on the right: the hands are not mirror images)
# and 3 the neck; every joint's effort is 100 N m (fingers and neck 10 N m), legs included; LF32
# has no <axis> (URDF default x). The meshes are referenced as package://drchubo/meshes/...:
# mcpc finds them through the package.xml beside the URDF (docs/robots.md).
#
# mcpc-sim --robot examples/robots/drc_hubo.yaml MOTION.yaml (results: docs/robots.md, "A third
# robot from the docs alone"): walk_flat, walk_ramp, walk_stairs, moving_floors performed (0.83 /
# 0.88 / 2.70 / 4.87 deg, final CoM 1.9 / 5.7 / 12.1 / 20.5 mm), walk_flat under --noise too
# (seeds 1-3); scaffold_wall falls at 5.77 s (the right hand, RSR on its range, meets its wall
# 0.16 s early); handrail_stairs performed (14.1 deg, 37.9 mm: the knees on their 100 N m for
# 0.41 s), ladder falls at 3.84 s (a hand meets its rung early, LKP on its 100 N m; both had a
# grip slip at 1.27 / 1.31 s while the palm boxes below pushed into the held bars, which now
# collide with nothing while held: docs/mujoco.md, "Grasps"); hands_support_swing: no initial posture (the fit puts the CoM 0.29 m over the feet).
name: drc_hubo
urdf: /usr/share/doc/dart/data/urdf/drchubo/drchubo.urdf

limbs:
  left_foot:
    # The sole, measured on the foot mesh (scripts/measure_sole.py, the lowest plane of
    # convhull_LAR_merged.stl, whose visual origin is the identity): a flat face 0.1371 m below
    # the ankle axes (LAP and LAR share their origin), x from -0.0758 to 0.1368 and y from -0.067
    # to 0.077 m (0.0300 m^2 of faces, 98 % of that rectangle): 0.2126 x 0.144 m, centred 0.0305 m
    # ahead of the ankle and 5 mm outward. The right foot (convhull_RAR_merged.stl) is its mirror.
    end: {link: Body_LAR, position: [0.0305, 0.005, -0.1371], name: l_sole}
    contact: {size: [0.2126, 0.144]}
    ft: {link: Body_LAR, payload: subtree}   # at the ankle roll axis: the foot (1.068 kg) below
  right_foot:
    end: {link: Body_RAR, position: [0.0305, -0.005, -0.1371], name: r_sole}
    contact: {size: [0.2126, 0.144]}
    ft: {link: Body_RAR, payload: subtree}
  # The hands (optional: without them the robot walks, and the motions with hand contacts are
  # refused naming limbs.left_hand).
  left_hand:
    # The hand is a small block (Body_LWR: 0.075 x 0.088 x 0.091 m) with two fingers at
    # x = +0.023 and a thumb at x = -0.023 of the LWR frame, all bending about its y axis. Its
    # +x face (x = 0.0385, 0.065 m along y, z from -0.0355 to -0.0786: measure_sole.py --axis=+x)
    # faces outward when the arm hangs (LWR's x is the world's +y for the left hand, -y for the
    # right); the palm contact is that face extended over the straight fingers' proximal
    # phalanges, 0.10 m along the arm, z into the hand (-x of LWR). The grasp frame is on a bar
    # held between the fingers and the thumb (x = 0), 0.12 m down the hand (the fingers' bases are
    # at z = -0.0755, their tips at -0.18), y along LWR's y (the fingers' spread, 0.065 m: width
    # 0.06), z up the hand.
    end: {link: Body_LWR, position: [0.0385, 0, -0.0855], rpy_deg: [0, -90, 0], name: l_palm}
    contact: {size: [0.10, 0.065]}
    ft: {link: Body_LWR, payload: subtree}   # at the last wrist axis: hand and fingers, 0.622 kg
    grasp: {link: Body_LWR, position: [0, 0, -0.12], name: l_grasp, width: 0.06}
  right_hand:
    end: {link: Body_RWR, position: [0.0385, 0, -0.0855], rpy_deg: [0, -90, 0], name: r_palm}
    contact: {size: [0.10, 0.065]}
    ft: {link: Body_RWR, payload: subtree}   # 0.672 kg: four fingers
    grasp: {link: Body_RWR, position: [0, 0, -0.12], name: r_grasp, width: 0.06}

imu: {link: Body_TSY, name: pelvis_imu}

# Fingers and neck locked straight (0 is inside every one of their ranges); `lock` takes joint
# names only, no `*` patterns (servos do). 27 joints remain: 12 leg, 1 waist (TSY), 14 arm.
lock: {
  LF11: 0, LF12: 0, LF13: 0, LF21: 0, LF22: 0, LF23: 0, LF31: 0, LF32: 0, LF33: 0,
  RF11: 0, RF12: 0, RF13: 0, RF21: 0, RF22: 0, RF23: 0, RF31: 0, RF32: 0, RF33: 0, RF41: 0,
  RF42: 0, RF43: 0,
  NKY: 0, NK1: 0, NK2: 0}

posture:
  # Shoulders abducted 0.25 rad (hands 0.44 m out of the feet's middle) and elbows bent 0.3 rad:
  # with the arms hanging (hands 0.27 m out, 0.35-0.40 m above the soles) the IK, moving the free
  # arms for the CoM, put the right palm's box over the swing foot (y = -0.145, z = 0.31) and the
  # foot's box met it at 1.34 s of walk_stairs (reported as "'right_foot_contact' touched the
  # environment"). Wrists bent 0.4 rad (LWP/RWP): at 0 the wrist's yaw axes LWY and LWR are
  # aligned; bent, scaffold_wall's right hand reaches its wall 0.7 s later.
  joints:
    LEP: -0.3
    REP: -0.3
    LSR: 0.25
    RSR: -0.25
    LWP: -0.4
    RWP: -0.4
  # CoM 0.64 m over the soles (knees 1.29 rad, hips -0.66, ankles -0.62); legs straight it is
  # 0.737 m. At 0.70 walk_flat and walk_ramp pass but walk_stairs falls (3.60 s; 0.68: 7.1 s):
  # the swing foot, pitched 2 deg with the base, strikes the 0.12 m stair 4 mm early at 1.62 s
  # (1-1.5 kN), the knee RKP sits on its 100 N m effort and the robot leaves the ground for 30 ms.
  # Lower, the legs have more travel: 0.64 climbs (the strike still saturates RKP for 0.17 s).
  crouch:
    com_height: 0.64
    direction: {LHP: -0.5, LKP: 1, LAP: -0.5, RHP: -0.5, RKP: 1, RAP: -0.5}

# No motion_fit: the defaults (CoM 0.64 m, feet 0.187 m apart, hand contacts 0.31 m lower) are
# the best measured. Walls moved in (hand_lateral_offset < 0) are not possible: a negative value
# moves them out by its magnitude (scaffold_wall's wall plates 0.1 m further out for both -0.1
# and +0.1: centres at +-0.665 m instead of +-0.565).

# The humanoid's classes scaled by the gain rule (43.985 / 105 = 0.4189). Leg kp doubled
# (25000, kd 250: kd dt / armature 0.99) walk_flat falls at 5.6 s.
servos:
  - {joints: ["LH*", "RH*", "*KP", "LA*", "RA*"], like: leg}
  - {joints: [TSY], like: waist}
  - {joints: ["*SP", "*SR", "LSY", "RSY", "*EP"], like: arm}   # "*SY" would also match TSY
  - {joints: ["*WY", "*WP", "*WR"], like: wrist}

# The feet's contact-phase damper: Table II's linear K_d by the gain rule (1e4 x 0.4189), the
# rotational K_d 400 N m s/rad instead of the rule's 41.9 (the paper's 100 for its 105 kg robot).
# At 41.9 the feet's roll compliance let the lateral sway grow step by step: walk_flat tilted
# 2.08 deg, and with --noise fell at 5.9-6.7 s (seeds 1-3), its roll doubling each step; at 100
# (the paper's value, unscaled) it fell at 9.4-9.7 s. Measured over 42-1260 (docs/robots.md).
damping: {foot_contact_kd: [4189, 4189, 4189, 400, 400, 400]}
