# The real-time core alone: find_package(mcpc COMPONENTS core) must load nothing but Eigen, and
# the program links no mcpc library (mcpc::core is header-only).
cmake_minimum_required(VERSION 3.22)
project(mcpc_consumer_core LANGUAGES CXX)
find_package(mcpc 0.1 CONFIG REQUIRED COMPONENTS core)
foreach(other mcpc::io mcpc::sim mcpc::mcpc mcpc::mujoco urdfdom::urdfdom_model yaml-cpp
              mujoco::mujoco)
  if(TARGET ${other})
    message(FATAL_ERROR "COMPONENTS core loaded ${other}")
  endif()
endforeach()
get_target_property(type mcpc::core TYPE)
get_target_property(deps mcpc::core INTERFACE_LINK_LIBRARIES)
if(NOT type STREQUAL "INTERFACE_LIBRARY" OR NOT deps STREQUAL "Eigen3::Eigen")
  message(FATAL_ERROR "mcpc::core is ${type} linking '${deps}', not header-only on Eigen alone")
endif()
add_executable(consumer_core ../main.cpp)
target_link_libraries(consumer_core PRIVATE mcpc::core)
