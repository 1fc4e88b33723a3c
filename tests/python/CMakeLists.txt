# Python tests (pytest from Debian: python3-pytest) of the module in the build tree; the
# consumer_deb test runs them again on the module installed from the Debian package.
if(NOT TARGET mcpc_python)
  return()
endif()
set(env "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "MCPC_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
if(TARGET planner_step)
  list(APPEND env "MCPC_PLANNER_STEP=$<TARGET_FILE:planner_step>")
endif()
if(TARGET mcpc-robot)
  list(APPEND env "MCPC_ROBOT_TOOL=$<TARGET_FILE:mcpc-robot>")
endif()
file(GLOB MCPC_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
foreach(test ${MCPC_PYTHON_TESTS})
  get_filename_component(name ${test} NAME_WE)
  add_test(NAME python_${name}
           COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${test}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python_${name} PROPERTIES ENVIRONMENT "${env}")
endforeach()
# The example script plans walk_flat and writes its plot.
add_test(NAME python_example_plan_motion
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/plan_motion.py
                 ${PROJECT_SOURCE_DIR}/examples/motions/walk_flat.yaml
                 ${CMAKE_CURRENT_BINARY_DIR}/plan_motion.png)
set_tests_properties(python_example_plan_motion PROPERTIES ENVIRONMENT "${env}")
# The CLI from the build tree (its path to mcpc_sweep) checks the example sweep specs.
foreach(spec_runs IN ITEMS push_walk_flat:192 push_phases_walk_flat:192 model_error_walk_flat:66
                         push_2048_walk_flat:2048 push_refine_walk_flat:75 push_gains_walk_flat:396
                         gains_paper_motions:28 push_gains_refine_walk_flat:44)
  string(REPLACE ":" ";" parts ${spec_runs})
  list(GET parts 0 spec)
  list(GET parts 1 runs)
  add_test(NAME mcpc_sweep_spec_${spec}
           COMMAND ${PROJECT_BINARY_DIR}/tools/mcpc-sweep
                   ${PROJECT_SOURCE_DIR}/examples/sweeps/${spec}.yaml --dry-run)
  set_tests_properties(mcpc_sweep_spec_${spec} PROPERTIES PASS_REGULAR_EXPRESSION
                                                          "\"runs\": ${runs}[,}]")
endforeach()
# The example tune specs: candidates, runs per candidate and the start each --dry-run reports.
foreach(tune IN ITEMS drc_hubo humanoid_push)
  add_test(NAME mcpc_sweep_tune_spec_${tune}
           COMMAND ${PROJECT_BINARY_DIR}/tools/mcpc-sweep tune
                   ${PROJECT_SOURCE_DIR}/examples/sweeps/tune_${tune}.yaml --dry-run)
endforeach()
set_tests_properties(
  mcpc_sweep_tune_spec_drc_hubo
  PROPERTIES PASS_REGULAR_EXPRESSION
             "\"runs_per_candidate\": 3, \"candidates\": 12, \"start\": {\"foot_kd_rot\": 41.9}")
set_tests_properties(
  mcpc_sweep_tune_spec_humanoid_push
  PROPERTIES PASS_REGULAR_EXPRESSION
             "\"runs_per_candidate\": 5, \"candidates\": 12, \"start\": {\"kp_lin\": 2000.0, \"kd_lin\": 666.0}")
