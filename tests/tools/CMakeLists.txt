# mcpc-gains command-line contract: JSON keys and sizes, exit code 2 on bad or missing arguments.
if(TARGET mcpc-gains)
  add_test(NAME mcpc_gains_cli
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:mcpc-gains>
                   -DFIXTURE=${PROJECT_SOURCE_DIR}/tests/fixtures/math/dare_cases.txt
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_mcpc_gains.cmake)
endif()

# mcpc-latency command-line contract: JSON keys, ordered percentiles, deterministic replays,
# exit codes 0 / 1 / 2 / 3, a coarse guard on the --repeat worst case, and the whole body's worst
# cycle within 3 x its median on the ladder (issue 31).
if(TARGET mcpc-latency)
  if(TARGET mcpc_mujoco)
    set(mcpc_latency_whole_body ON)
  else()
    set(mcpc_latency_whole_body OFF)
  endif()
  add_test(NAME mcpc_latency_cli
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:mcpc-latency>
                   -DWHOLE_BODY=${mcpc_latency_whole_body}
                   -DMOTION=${PROJECT_SOURCE_DIR}/examples/motions/walk_flat.yaml
                   -DLADDER=${PROJECT_SOURCE_DIR}/examples/motions/ladder.yaml
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_mcpc_latency.cmake)
endif()

# mcpc-sim against hostile motion names and file names (issue 30, item 1): no shell, no path
# outside --out, an unwritable --out refused before the run.
if(TARGET mcpc-sim)
  add_test(NAME mcpc_sim_hostile_names
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:mcpc-sim>
                   -DMOTION=${PROJECT_SOURCE_DIR}/examples/motions/walk_flat.yaml
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/hostile_names
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_mcpc_sim_names.cmake)
endif()

# mcpc-sim's exit codes, pure-JSON stdout and bounded inputs (issue 30, items 5 and 9).
if(TARGET mcpc-sim)
  add_test(NAME mcpc_sim_outcomes
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:mcpc-sim>
                   -DMOTION=${PROJECT_SOURCE_DIR}/examples/motions/walk_flat.yaml
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/sim_outcomes
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_mcpc_sim_outcomes.cmake)
endif()

# mcpc-robot: check and mjcf on the shipped descriptions, exit 2 naming the key otherwise.
if(TARGET mcpc-robot)
  add_test(NAME mcpc_robot_cli
           COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:mcpc-robot>
                   -DROBOTS=${PROJECT_SOURCE_DIR}/examples/robots
                   -DURDF=${PROJECT_SOURCE_DIR}/examples/models/mcpc_humanoid.urdf
                   -DWORK=${CMAKE_CURRENT_BINARY_DIR}/mcpc_robot
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_mcpc_robot.cmake)
endif()

# The README's ladder claims beyond the shipped file (issue 31: every README figure asserted),
# the ends of its ranges: retimed by 1.5 (0.8 is test_humanoid_invariance's) and four-rung
# ladders at 0.18 and 0.25 m spacing are performed (no fall, tilt <= 5 deg, final CoM within
# 5 cm), as scripts/ladder_variations.py runs them; three full-body runs, about 10 s. (Debian's
# python3, with PyYAML for scripts/transform_motion.py.)
find_program(MCPC_SYSTEM_PYTHON python3 HINTS /usr/bin)
if(TARGET mcpc-sim AND MCPC_SYSTEM_PYTHON)
  add_test(NAME ladder_variations
           COMMAND ${MCPC_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/ladder_variations.py
                   --sim $<TARGET_FILE:mcpc-sim> --jobs 1 --only "timing x1.5,4 rungs"
                   --out ${CMAKE_CURRENT_BINARY_DIR}/ladder_variations)
  set_tests_properties(ladder_variations PROPERTIES LABELS full_body)
endif()
