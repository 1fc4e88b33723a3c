add_executable(mcpc-gains mcpc_gains.cpp)
target_link_libraries(mcpc-gains PRIVATE mcpc::mcpc mcpc_warnings)
install(TARGETS mcpc-gains RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# mcpc-sim: any motion file full body on the humanoid in MuJoCo (needs mcpc::mujoco).
if(TARGET mcpc_mujoco)
  add_executable(mcpc-sim mcpc_sim.cpp)
  target_link_libraries(mcpc-sim PRIVATE mcpc::mujoco mcpc_warnings)
  target_compile_definitions(mcpc-sim PRIVATE
    "MCPC_SCRIPT_DIRS=\"${PROJECT_SOURCE_DIR}/scripts:${CMAKE_INSTALL_FULL_DATADIR}/mcpc/scripts\"")
  install(TARGETS mcpc-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
