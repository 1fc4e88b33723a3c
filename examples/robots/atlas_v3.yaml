# Atlas v3 (Boston Dynamics, DRC 2013-2015), from Debian's dart-doc package: the URDF as it is
# shipped, nothing corrected (docs/robots.md, "Atlas v3"). Format: docs/robots.md.
name: atlas_v3
urdf: /usr/share/doc/dart/data/sdf/atlas/atlas_v3_no_head.urdf

limbs:
  left_foot:
    # The sole: a flat 0.263 x 0.130 m rectangle 0.081 m below the ankle axes, its centre
    # 0.048 m ahead of them (the l_foot mesh's lowest face).
    end: {link: l_foot, position: [0.048, 0, -0.081], name: l_sole}
    contact: {size: [0.263, 0.130]}
    ft: {link: l_foot, payload: subtree}   # at the ankle roll axis: the foot (2.05 kg) below it
  right_foot:
    end: {link: r_foot, position: [0.048, 0, -0.081], name: r_sole}
    contact: {size: [0.263, 0.130]}
    ft: {link: r_foot, payload: subtree}
  left_hand:
    # The hand is a mount (a 0.134 x 0.160 x 0.077 m block reaching 0.125 m along +y of l_hand,
    # no fingers): the palm is its -z face (facing out when the arm hangs in the posture), the
    # grasp frame on a bar held across it, 3 cm out, x along the block (the "fingers").
    end: {link: l_hand, position: [0, 0.045, -0.035], name: l_palm}
    contact: {size: [0.12, 0.14]}
    ft: {link: l_hand, payload: subtree}   # at the wrist flexion axis: the hand (2.51 kg)
    grasp: {link: l_hand, position: [0, 0.045, -0.065], rpy_deg: [0, 0, 90], name: l_grasp,
            width: 0.08}
    # The 2-axis wrist (wry a forearm roll, wrx the only flexion) cannot turn the palm about
    # its normal at will: where a motion leaves that rotation free (a palm on a wall, a hand
    # round a bar) the hand takes the one its posture gives. Held to the motion's frame on
    # scaffold_wall, the torso rolled 0.3 rad to give it, the pelvis moved 6 cm toward the wall
    # to keep the CoM, and the stance hip roll saturated at its 180 N m (a fall at 2.1 s).
    free_rotation: true
  right_hand:
    end: {link: r_hand, position: [0, -0.045, -0.035], name: r_palm}
    contact: {size: [0.12, 0.14]}
    ft: {link: r_hand, payload: subtree}
    grasp: {link: r_hand, position: [0, -0.045, -0.065], rpy_deg: [0, 0, -90], name: r_grasp,
            width: 0.08}
    free_rotation: true

imu: {link: pelvis, name: pelvis_imu}

posture:
  # Arms down at the sides (shoulder roll), elbows a little bent, forearms rolled a quarter turn
  # (palms facing out): off the limits the URDF's zero pose sits on (kny, elx, ely, wry). With the
  # upper arms rolled a quarter turn instead (ely 1.57, elbows bending forward) or the arms closer
  # to the body (shx -+1.45) walk_ramp ends 4 cm off: the free arms the IK moves for the CoM then
  # swing more.
  joints:
    l_arm_shx: -1.3
    r_arm_shx: 1.3
    l_arm_ely: 0.3
    r_arm_ely: 0.3
    l_arm_elx: 0.5
    r_arm_elx: -0.5
    l_arm_wry: 1.57
    r_arm_wry: 1.57
  # CoM 1.06 m over the soles (knees 0.55 rad): the URDF's knee effort is 220 N m, and a single
  # stance at 1.0 m (knee about 1 rad) needs about 260 N m: walk_flat sagged and fell at 3.5 s;
  # at 1.03 m walk_flat tilts 4.3 deg and walk_stairs falls.
  crouch:
    com_height: 1.06
    direction: {l_leg_hpy: -0.5, l_leg_kny: 1, l_leg_aky: -0.5,
                r_leg_hpy: -0.5, r_leg_kny: 1, r_leg_aky: -0.5}

# The paper's motions are written for the mcpc humanoid: its CoM 0.95 m high (Atlas walks at
# 1.06 m: +0.11 for the reference), its feet 0.2 m apart (Atlas: 0.178, the posture's). Its hand
# contacts sit where a 7-DoF arm with a 3-axis wrist reaches; Atlas's 6-DoF arms with a 2-axis wrist
# and its arms held out (the posture) reach walls and supports 0.15 m further back and 0.1 m
# further out, at the humanoid's heights (without the shift moving_floors finds no initial posture:
# the CoM 6.7 cm off with both palms on the walls).
# Grasped bars stay where the motion puts them: a ladder's hand rungs belong to the ladder its
# feet stand on (shifted with the walls, they sat 0.15 m behind the foot rungs and no initial
# posture reached them: the CoM 25 cm off).
motion_fit: {hand_forward_offset: -0.15, hand_height_offset: 0, hand_lateral_offset: 0.1,
             grasp_forward_offset: 0, grasp_lateral_offset: 0, grasp_height_offset: 0}

servos:
  - {joints: ["l_leg_*", "r_leg_*"], like: leg}
  - {joints: ["back_*"], like: waist}
  - {joints: ["*_arm_sh*", "*_arm_el*"], like: arm}
  - {joints: ["*_arm_wr*"], like: wrist}
