# One program per scenario (plus the planner and integration examples); each links mcpc::mcpc.
file(GLOB MCPC_EXAMPLE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${MCPC_EXAMPLE_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE mcpc::mcpc mcpc_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE MCPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()

# The WholeBodyController loop on the humanoid in MuJoCo (needs mcpc::mujoco).
if(TARGET mcpc_mujoco)
  add_executable(whole_body_loop mujoco/whole_body_loop.cpp)
  target_link_libraries(whole_body_loop PRIVATE mcpc::mujoco mcpc_warnings)
  target_compile_definitions(whole_body_loop PRIVATE MCPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
