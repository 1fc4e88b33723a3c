# mcpc-robot's command-line contract: `check` prints what mcpc takes from a robot and exits 0 for
# the shipped descriptions, 2 naming the file, line and key for an inconsistent one; `mjcf` writes
# the generated model; bad usage exits 2.
# -DEXE=mcpc-robot -DROBOTS=examples/robots -DURDF=mcpc_humanoid.urdf -DWORK=scratch dir
function(run expect_code out_var err_var)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE code OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT code EQUAL expect_code)
    message(FATAL_ERROR "${ARGN}: exit ${code}, expected ${expect_code}\n${out}\n${err}")
  endif()
  set(${out_var} "${out}" PARENT_SCOPE)
  set(${err_var} "${err}" PARENT_SCOPE)
endfunction()
function(expect_in text what)
  string(FIND "${text}" "${what}" at)
  if(at LESS 0)
    message(FATAL_ERROR "expected '${what}' in:\n${text}")
  endif()
endfunction()

file(MAKE_DIRECTORY ${WORK})
# The humanoid: the numbers of docs/robot.md.
run(0 out err ${EXE} check ${ROBOTS}/mcpc_humanoid.yaml)
foreach(what "29 joints" "mass 105.000 kg (gain rule factor 1.0000)" "0.9487 m above the soles"
        "payload 0.600 kg [l_sole]" "payload 0.900 kg [r_hand]" "contact 0.240 x 0.140 m"
        "20.516" "planner inertia (15.000, 13.000, 3.500)" "no joint on a limit" "consistent")
  expect_in("${out}" "${what}")
endforeach()
# Atlas v3 (Debian's dart-doc): its URDF's numbers.
if(EXISTS /usr/share/doc/dart/data/sdf/atlas/atlas_v3_no_head.urdf)
  run(0 out err ${EXE} check ${ROBOTS}/atlas_v3.yaml)
  foreach(what "27 joints" "mass 146.554 kg" "payload 2.050 kg [l_foot]" "payload 2.509 kg [r_hand]"
          "contact 0.263 x 0.130 m" "1.0600 m above the soles" "feet 0.1780 m apart"
          "generated MuJoCo model" "consistent")
    expect_in("${out}" "${what}")
  endforeach()
  run(0 out err ${EXE} mjcf ${ROBOTS}/atlas_v3.yaml ${WORK}/atlas_v3.xml)
  file(READ ${WORK}/atlas_v3.xml xml)
  expect_in("${xml}" "<general name=\"l_leg_kny\" joint=\"l_leg_kny\"")
  expect_in("${xml}" "<force name=\"l_foot_force\" site=\"l_foot\"/>")
endif()
# DRC-HUBO (Debian's dart-doc): its URDF's numbers, the fingers and neck locked, its meshes found
# through package://drchubo/.
if(EXISTS /usr/share/doc/dart/data/urdf/drchubo/drchubo.urdf)
  run(0 out err ${EXE} check ${ROBOTS}/drc_hubo.yaml)
  foreach(what "27 joints (24 locked)" "mass 43.985 kg" "consistent")
    expect_in("${out}" "${what}")
  endforeach()
  run(0 out err ${EXE} mjcf ${ROBOTS}/drc_hubo.yaml ${WORK}/drc_hubo.xml)
  file(READ ${WORK}/drc_hubo.xml xml)
  expect_in("${xml}" "drchubo/meshes/convhull_LAR_merged.stl")
endif()
# Inconsistent: one ankle pitched in the posture tilts a sole (line 6: posture.joints).
file(WRITE ${WORK}/tilted.yaml "name: tilted
urdf: ${URDF}
limbs: {left_foot: {end: {link: l_sole}, contact: {size: [0.24, 0.14]}},
        right_foot: {end: {link: r_sole}, contact: {size: [0.24, 0.14]}}}
imu: {link: imu}
posture: {joints: {l_ankle_p: -0.3}}
mujoco: {model: x.xml, limb_geoms: {left_foot: [a], right_foot: [b]}}
")
run(2 out err ${EXE} check ${WORK}/tilted.yaml)
expect_in("${err}" "tilted.yaml:6: posture.joints.l_ankle_p: the posture leaves a sole tilted")
# Feet closer than a sole's width.
file(WRITE ${WORK}/narrow.yaml "name: narrow
urdf: ${URDF}
limbs: {left_foot: {end: {link: l_sole}, contact: {size: [0.24, 0.14]}},
        right_foot: {end: {link: r_sole}, contact: {size: [0.24, 0.14]}}}
imu: {link: imu}
motion_fit: {foot_spacing: 0.1}
mujoco: {model: x.xml, limb_geoms: {left_foot: [a], right_foot: [b]}}
")
run(2 out err ${EXE} check ${WORK}/narrow.yaml)
expect_in("${err}" "narrow.yaml:6: motion_fit: feet 0.100000 m apart overlap")
# An unknown link, named with its key.
file(WRITE ${WORK}/unknown.yaml "name: unknown
urdf: ${URDF}
limbs: {left_foot: {end: {link: l_sole}}, right_foot: {end: {link: r_soul}}}
imu: {link: imu}
")
run(2 out err ${EXE} check ${WORK}/unknown.yaml)
expect_in("${err}" "unknown.yaml:3: limbs.right_foot.end.link: 'r_soul' is not a link")
# The whole-body controller's limb-frame checks (issue 30, item 8): left and right F/T frames
# swapped, and an IMU on a sole, are inconsistent (walk_flat fell, 154 deg, with the first).
file(WRITE ${WORK}/swapped.yaml "name: swapped
urdf: ${URDF}
limbs: {left_foot: {end: {link: l_sole}, contact: {size: [0.24, 0.14]},
                    ft: {link: r_ankle_ft, payload: [r_sole]}},
        right_foot: {end: {link: r_sole}, contact: {size: [0.24, 0.14]},
                     ft: {link: l_ankle_ft, payload: [l_sole]}}}
imu: {link: imu}
mujoco: {model: x.xml, limb_geoms: {left_foot: [a], right_foot: [b]}}
")
run(2 out err ${EXE} check ${WORK}/swapped.yaml)
expect_in("${err}" "swapped.yaml: WholeBodyControllerParams.limbs[0].ft = 'r_ankle_ft' is not between")
file(WRITE ${WORK}/imu_on_sole.yaml "name: imu_on_sole
urdf: ${URDF}
limbs: {left_foot: {end: {link: l_sole}, contact: {size: [0.24, 0.14]}},
        right_foot: {end: {link: r_sole}, contact: {size: [0.24, 0.14]}}}
imu: {link: l_sole}
mujoco: {model: x.xml, limb_geoms: {left_foot: [a], right_foot: [b]}}
")
run(2 out err ${EXE} check ${WORK}/imu_on_sole.yaml)
expect_in("${err}" "WholeBodyControllerParams.estimator.imu_frame = 'l_sole' lies on limbs[0]")
# A posture on joint limits (the waist's yaw at its upper 1.0 rad, the straight knees and elbows
# at their lower 0) is consistent but said.
file(WRITE ${WORK}/on_limit.yaml "name: on_limit
urdf: ${URDF}
limbs: {left_foot: {end: {link: l_sole}, contact: {size: [0.24, 0.14]}},
        right_foot: {end: {link: r_sole}, contact: {size: [0.24, 0.14]}}}
imu: {link: imu}
posture: {joints: {waist_y: 1.0}}
mujoco: {model: x.xml, limb_geoms: {left_foot: [a], right_foot: [b]}}
")
run(0 out err ${EXE} check ${WORK}/on_limit.yaml)
expect_in("${out}" "joints on a limit in the posture:")
expect_in("${out}" " waist_y (1.0000)")
# Usage.
run(2 out err ${EXE})
run(2 out err ${EXE} check)
run(2 out err ${EXE} frobnicate ${ROBOTS}/mcpc_humanoid.yaml)
run(0 out err ${EXE} --help)
expect_in("${out}" "mcpc-robot check ROBOT.yaml")
