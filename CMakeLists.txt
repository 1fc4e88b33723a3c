cmake_minimum_required(VERSION 3.22)
project(mcpc VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Centroidal preview control and stabilization for humanoid multi-contact motion")

option(MCPC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MCPC_BUILD_BENCHMARKS "Build the Google Benchmark programs under tests/bench" ON)
option(MCPC_BUILD_EXAMPLES "Build the example programs" ON)
option(MCPC_BUILD_TOOLS "Build the command-line tools (mcpc-gains)" ON)
option(MCPC_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(MCPC_WITH_MUJOCO "Build the MuJoCo backend (mcpc::mujoco) when find_package(mujoco) succeeds"
       ON)
option(MCPC_BUILD_FUZZERS "Build the libFuzzer targets under tests/fuzz (clang only)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)  # Debian's urdfdom ships no version file
find_package(yaml-cpp REQUIRED)  # motion files (src/io/motion_file.cpp); Debian 0.7: target yaml-cpp

# Warning flags shared by every target of this project (not exported to consumers).
add_library(mcpc_warnings INTERFACE)
target_compile_options(mcpc_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${MCPC_WERROR}>:-Werror>)

# The library: headers under include/mcpc, non-template parts under src/ (src/mujoco is the
# optional MuJoCo backend below: the core never links MuJoCo).
file(GLOB_RECURSE MCPC_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)
list(FILTER MCPC_SOURCES EXCLUDE REGEX "/src/mujoco/")
# The definitions that will become inline (include/mcpc/**/detail/*_impl.hpp), compiled as C++.
file(GLOB_RECURSE MCPC_IMPL_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/mcpc/*_impl.hpp)
set_source_files_properties(${MCPC_IMPL_HEADERS} PROPERTIES LANGUAGE CXX)
list(APPEND MCPC_SOURCES ${MCPC_IMPL_HEADERS})
add_library(mcpc STATIC ${MCPC_SOURCES})
add_library(mcpc::mcpc ALIAS mcpc)
set_target_properties(mcpc PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME mcpc)
target_compile_definitions(mcpc PRIVATE MCPC_VERSION_STRING="${PROJECT_VERSION}")
target_compile_features(mcpc PUBLIC cxx_std_17)
# One Eigen alignment bound for the library and every consumer, whatever their -march: see
# include/mcpc/abi.hpp (a consumer built with -march=native crashed without it).
target_compile_definitions(mcpc PUBLIC EIGEN_MAX_ALIGN_BYTES=16 EIGEN_MALLOC_ALREADY_ALIGNED=0)
target_include_directories(mcpc PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                       $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mcpc PUBLIC Eigen3::Eigen PRIVATE urdfdom::urdfdom_model yaml-cpp
                      $<BUILD_INTERFACE:mcpc_warnings>)

# ---- optional MuJoCo backend: mcpc::mujoco (robot, scenes; renderer with OSMesa and libpng) ---
set(MCPC_HAS_MUJOCO OFF)
set(MCPC_MUJOCO_RENDERER OFF)
if(MCPC_WITH_MUJOCO)
  find_package(mujoco QUIET)  # Debian's libmujoco-dev also needs libqhull-dev and libgl-dev
endif()
if(mujoco_FOUND)
  set(MCPC_HAS_MUJOCO ON)
  add_library(mcpc_mujoco STATIC ${PROJECT_SOURCE_DIR}/src/mujoco/mujoco_robot.cpp
                                 ${PROJECT_SOURCE_DIR}/src/mujoco/scene.cpp
                                 ${PROJECT_SOURCE_DIR}/src/mujoco/grasp.cpp
                                 ${PROJECT_SOURCE_DIR}/src/mujoco/humanoid_simulation.cpp)
  # Where run_humanoid() looks for the humanoid's files: the source tree's examples/models when
  # it exists (a build tree), else the installed share/mcpc/models (MCPC_MODEL_DIR overrides).
  set_source_files_properties(${PROJECT_SOURCE_DIR}/src/mujoco/humanoid_simulation.cpp PROPERTIES
    COMPILE_DEFINITIONS "MCPC_SOURCE_MODEL_DIR=\"${PROJECT_SOURCE_DIR}/examples/models\";MCPC_INSTALLED_MODEL_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/mcpc/models\"")
  add_library(mcpc::mujoco ALIAS mcpc_mujoco)
  set_target_properties(mcpc_mujoco PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME mujoco)
  target_link_libraries(mcpc_mujoco PUBLIC mcpc mujoco::mujoco
                        PRIVATE $<BUILD_INTERFACE:mcpc_warnings>)
  find_library(MCPC_OSMESA_LIBRARY OSMesa)
  find_path(MCPC_OSMESA_INCLUDE_DIR GL/osmesa.h)
  find_package(PNG QUIET)
  if(MCPC_OSMESA_LIBRARY AND MCPC_OSMESA_INCLUDE_DIR AND PNG_FOUND)
    set(MCPC_MUJOCO_RENDERER ON)
    target_sources(mcpc_mujoco PRIVATE ${PROJECT_SOURCE_DIR}/src/mujoco/renderer.cpp)
    target_include_directories(mcpc_mujoco PRIVATE ${MCPC_OSMESA_INCLUDE_DIR})
    target_link_libraries(mcpc_mujoco PRIVATE PNG::PNG ${MCPC_OSMESA_LIBRARY})
    target_compile_definitions(mcpc_mujoco PUBLIC MCPC_MUJOCO_RENDERER=1)
    message(STATUS "mcpc: MuJoCo backend with the OSMesa renderer (${MCPC_OSMESA_LIBRARY})")
  else()
    message(STATUS "mcpc: MuJoCo backend without the renderer (needs libosmesa6-dev, libpng-dev)")
  endif()
else()
  message(STATUS "mcpc: MuJoCo not found, the MuJoCo backend (mcpc::mujoco) is not built")
endif()

if(MCPC_BUILD_TOOLS)
  add_subdirectory(tools)
endif()

if(MCPC_BUILD_EXAMPLES)
  add_subdirectory(examples)
endif()

if(MCPC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

if(MCPC_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

# ---- install and package export -------------------------------------------------------------
set(MCPC_INSTALL_TARGETS mcpc)
set(MCPC_HEADER_EXCLUDES)
if(MCPC_HAS_MUJOCO)
  list(APPEND MCPC_INSTALL_TARGETS mcpc_mujoco)
  if(NOT MCPC_MUJOCO_RENDERER)
    list(APPEND MCPC_HEADER_EXCLUDES PATTERN "renderer.hpp" EXCLUDE)
  endif()
else()
  list(APPEND MCPC_HEADER_EXCLUDES PATTERN "mujoco" EXCLUDE)
endif()
install(TARGETS ${MCPC_INSTALL_TARGETS} EXPORT mcpcTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/mcpc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} ${MCPC_HEADER_EXCLUDES})
# The humanoid, the paper's motion files and the plot scripts, for mcpc-sim and the examples.
install(DIRECTORY examples/models examples/motions DESTINATION ${CMAKE_INSTALL_DATADIR}/mcpc)
install(PROGRAMS scripts/plot_humanoid.py scripts/plot_scenario.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/mcpc/scripts)
set(MCPC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/mcpc)
install(EXPORT mcpcTargets NAMESPACE mcpc:: DESTINATION ${MCPC_CMAKE_DIR})
configure_package_config_file(cmake/mcpcConfig.cmake.in ${PROJECT_BINARY_DIR}/mcpcConfig.cmake
                              INSTALL_DESTINATION ${MCPC_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/mcpcConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/mcpcConfig.cmake ${PROJECT_BINARY_DIR}/mcpcConfigVersion.cmake
        DESTINATION ${MCPC_CMAKE_DIR})
