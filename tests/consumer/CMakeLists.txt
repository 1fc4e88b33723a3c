# A downstream project, exactly as the README tells integrators to write it: the all-in-one
# mcpc::mcpc (core + io + sim), and mcpc::mujoco when it was installed.
cmake_minimum_required(VERSION 3.22)
project(mcpc_consumer LANGUAGES CXX)
find_package(mcpc 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE mcpc::mcpc)
add_executable(consumer_io_sim io_sim_main.cpp)
target_link_libraries(consumer_io_sim PRIVATE mcpc::mcpc)
if(TARGET mcpc::mujoco)  # installed only when mcpc was built with MuJoCo
  add_executable(consumer_mujoco mujoco_main.cpp)
  target_link_libraries(consumer_mujoco PRIVATE mcpc::mujoco)
endif()
