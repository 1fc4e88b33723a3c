# DRC-HUBO (KAIST / Drexel, DRC 2013-2015), from Debian's dart-doc package. Format: docs/robots.md.
name: drc_hubo
urdf: /usr/share/doc/dart/data/urdf/drchubo/drchubo.urdf

limbs:
  left_foot:
    end: {link: Body_LAR, position: [0.0305, 0.005, -0.1371], name: l_sole}
    contact: {size: [0.2126, 0.144]}
    ft: {link: Body_LAR, payload: subtree}
  right_foot:
    end: {link: Body_RAR, position: [0.0305, -0.005, -0.1371], name: r_sole}
    contact: {size: [0.2126, 0.144]}
    ft: {link: Body_RAR, payload: subtree}
  left_hand:
    end: {link: Body_LWR, position: [0.0385, 0, -0.0855], rpy_deg: [0, -90, 0], name: l_palm}
    contact: {size: [0.10, 0.065]}
    ft: {link: Body_LWR, payload: subtree}
    grasp: {link: Body_LWR, position: [0, 0, -0.12], name: l_grasp, width: 0.06}
  right_hand:
    end: {link: Body_RWR, position: [0.0385, 0, -0.0855], rpy_deg: [0, -90, 0], name: r_palm}
    contact: {size: [0.10, 0.065]}
    ft: {link: Body_RWR, payload: subtree}
    grasp: {link: Body_RWR, position: [0, 0, -0.12], name: r_grasp, width: 0.06}

imu: {link: Body_TSY, name: pelvis_imu}

lock: {
  LF11: 0, LF12: 0, LF13: 0, LF21: 0, LF22: 0, LF23: 0, LF31: 0, LF32: 0, LF33: 0,
  RF11: 0, RF12: 0, RF13: 0, RF21: 0, RF22: 0, RF23: 0, RF31: 0, RF32: 0, RF33: 0, RF41: 0,
  RF42: 0, RF43: 0,
  NKY: 0, NK1: 0, NK2: 0}

posture:
  joints:
    LEP: -0.3
    REP: -0.3
    LSR: 0.25
    RSR: -0.25
    LWP: -0.4
    RWP: -0.4
  crouch:
    com_height: 0.64
    direction: {LHP: -0.5, LKP: 1, LAP: -0.5, RHP: -0.5, RKP: 1, RAP: -0.5}

servos:
  - {joints: ["LH*", "RH*", "*KP", "LA*", "RA*"], like: leg}
  - {joints: [TSY], like: waist}
  - {joints: ["*SP", "*SR", "LSY", "RSY", "*EP"], like: arm}
  - {joints: ["*WY", "*WP", "*WR"], like: wrist}
