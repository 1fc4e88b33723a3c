# The mcpc humanoid (scripts/gen_humanoid_model.py) as a robot description. Format: docs/robots.md.
# Its URDF has every frame as a link (sole and palm centres, F/T sensors, grasp frames, IMU), so
# the frames below name links with no pose; it brings its own MuJoCo model.
name: mcpc_humanoid
urdf: ../models/mcpc_humanoid.urdf

limbs:
  left_foot:
    end: {link: l_sole}                      # sole centre, z up (the contact normal)
    contact: {size: [0.24, 0.14]}
    ft: {link: l_ankle_ft, payload: [l_sole]}  # 0.06 m below the ankle axes; the sole plate
  right_foot:
    end: {link: r_sole}
    contact: {size: [0.24, 0.14]}
    ft: {link: r_ankle_ft, payload: [r_sole]}
  left_hand:
    end: {link: l_palm}                      # palm centre, z into the hand
    contact: {size: [0.09, 0.14]}
    ft: {link: l_wrist_ft, payload: [l_hand]}
    grasp: {link: l_grasp, width: 0.08}      # on the axis of a held bar, y along it
  right_hand:
    end: {link: r_palm}
    contact: {size: [0.09, 0.14]}
    ft: {link: r_wrist_ft, payload: [r_hand]}
    grasp: {link: r_grasp, width: 0.08}

imu: {link: imu}                             # chest, 0.2 m above the waist joints

# The nominal crouch (the MJCF keyframe "crouch"): CoM 0.9487 m above the soles.
posture:
  joints:
    l_hip_p: -0.42
    l_knee_p: 0.84
    l_ankle_p: -0.42
    l_shoulder_p: 0.15
    l_elbow_p: -0.6
    r_hip_p: -0.42
    r_knee_p: 0.84
    r_ankle_p: -0.42
    r_shoulder_p: 0.15
    r_elbow_p: -0.6
    l_shoulder_r: 0.2
    r_shoulder_r: -0.2

# The planner's I of eq. (6): the paper-era estimate the README's figures were measured with.
# The composite inertia in the crouch is (20.5, 18.5, 3.3) kg m^2 (mcpc-robot check); leave the
# key out to plan with it.
planner: {inertia: [15.0, 13.0, 3.5]}

# The motion files are written for this robot: walking CoM 0.95 m over the soles, feet 0.2 m
# apart, 0.24 x 0.14 m soles. Stating it keeps them as they are.
motion_fit: {com_height: 0.95, foot_spacing: 0.2}

mujoco:
  model: ../models/mcpc_humanoid_robot.xml
  limb_geoms:
    left_foot: [l_sole_geom]
    right_foot: [r_sole_geom]
    left_hand: [l_palm_geom, l_finger_geom]
    right_hand: [r_palm_geom, r_finger_geom]
  grasp_bodies: {left_hand: l_hand, right_hand: r_hand}
  contact_class: contact
