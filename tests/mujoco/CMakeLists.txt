# MuJoCo backend (mcpc::mujoco): robot, scenes, renderer. Built only with MuJoCo.
if(TARGET mcpc_mujoco)
  set(MCPC_MUJOCO_TEST_SOURCES test_mujoco_robot.cpp test_scene.cpp
                               test_grasp.cpp test_robot_mjcf.cpp
                               test_humanoid_report.cpp test_joint_limits.cpp)
  if(MCPC_MUJOCO_RENDERER)
    list(APPEND MCPC_MUJOCO_TEST_SOURCES test_renderer.cpp)
  endif()
  mcpc_add_gtest(test_mujoco SOURCES ${MCPC_MUJOCO_TEST_SOURCES} LIBS mcpc::mujoco)
endif()
