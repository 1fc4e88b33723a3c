# Robot model, kinematics and whole-body IK. The MuJoCo cross-checks need MuJoCo (Debian's
# libmujoco-dev: find_package(mujoco) also needs libqhull-dev and libgl-dev).
set(MCPC_ROBOT_TEST_SOURCES test_robot_model.cpp test_kinematics.cpp test_whole_body_ik.cpp
                            test_tree_solver.cpp test_state_estimator.cpp
                            test_robot_description.cpp)
find_package(mujoco QUIET)
if(mujoco_FOUND)
  mcpc_add_gtest(test_robot SOURCES ${MCPC_ROBOT_TEST_SOURCES} test_kinematics_mujoco.cpp
                 test_model_files.cpp LIBS mujoco::mujoco)
else()
  message(STATUS "mcpc: MuJoCo not found, robot tests run without the MuJoCo cross-checks")
  mcpc_add_gtest(test_robot SOURCES ${MCPC_ROBOT_TEST_SOURCES})
endif()
