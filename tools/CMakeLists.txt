add_executable(mcpc-gains mcpc_gains.cpp)
target_link_libraries(mcpc-gains PRIVATE mcpc::mcpc mcpc_warnings)
install(TARGETS mcpc-gains RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# mcpc-sim: any motion file full body on the humanoid in MuJoCo (needs mcpc::mujoco).
if(TARGET mcpc_mujoco)
  add_executable(mcpc-sim mcpc_sim.cpp)
  target_link_libraries(mcpc-sim PRIVATE mcpc::mujoco mcpc_warnings)
  target_compile_definitions(mcpc-sim PRIVATE
    "MCPC_SCRIPT_DIRS=\"${PROJECT_SOURCE_DIR}/scripts:${CMAKE_INSTALL_FULL_DATADIR}/mcpc/scripts:/usr/share/mcpc/scripts\"")
  install(TARGETS mcpc-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()

# mcpc-latency: per-stage latency of Controller::update() (p50 / p99 / p99.9 / max, --repeat).
# The paper's contact sets A, B, C come from the test sources (header only).
# With MuJoCo it also times WholeBodyController on the humanoid (--whole-body).
add_executable(mcpc-latency mcpc_latency.cpp)
if(TARGET mcpc_mujoco)
  target_link_libraries(mcpc-latency PRIVATE mcpc::mujoco mcpc_warnings)
  target_compile_definitions(mcpc-latency PRIVATE MCPC_LATENCY_MUJOCO)
else()
  target_link_libraries(mcpc-latency PRIVATE mcpc::mcpc mcpc_warnings)
endif()
target_include_directories(mcpc-latency PRIVATE ${PROJECT_SOURCE_DIR}/tests)
install(TARGETS mcpc-latency RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# mcpc-robot: robot descriptions (check, and the generated MJCF; needs mcpc::mujoco).
if(TARGET mcpc_mujoco)
  add_executable(mcpc-robot mcpc_robot.cpp)
  target_link_libraries(mcpc-robot PRIVATE mcpc::mujoco mcpc_warnings)
  install(TARGETS mcpc-robot RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
