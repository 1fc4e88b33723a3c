cmake_minimum_required(VERSION 3.22)
# The version is written once, in include/mcpc/config/version.hpp.
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/include/mcpc/config/version.hpp MCPC_VERSION_LINE
     REGEX "^#define MCPC_VERSION_STRING \"[0-9]+\\.[0-9]+\\.[0-9]+\"$")
string(REGEX MATCH "[0-9]+\\.[0-9]+\\.[0-9]+" MCPC_VERSION "${MCPC_VERSION_LINE}")
project(mcpc VERSION ${MCPC_VERSION} LANGUAGES CXX
        DESCRIPTION "Centroidal preview control and stabilization for humanoid multi-contact motion")

option(MCPC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MCPC_BUILD_BENCHMARKS "Build the Google Benchmark programs under tests/bench" ON)
option(MCPC_BUILD_EXAMPLES "Build the example programs" ON)
option(MCPC_BUILD_TOOLS "Build the command-line tools (mcpc-gains)" ON)
option(MCPC_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(MCPC_WITH_MUJOCO "Build the MuJoCo backend (mcpc::mujoco) when find_package(mujoco) succeeds"
       ON)
option(MCPC_WITH_PYTHON "Build the Python module (pybind11) when pybind11 and Python are found" ON)
# The full-body tests (and the Python module's) exist only with their dependencies: without them
# they are not skipped but absent. scripts/build.sh turns this on, so the README's test command
# stops at configure instead of running a smaller suite in silence.
option(MCPC_REQUIRE_ALL "Fail at configure when MuJoCo or pybind11 is not found" OFF)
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

# ---- mcpc::core: the real-time core, header-only (Eigen only) ---------------------------------
# Math, preview, contact, stabilizer, the controller pipelines, HAL, motion, kinematics, IK and
# state estimation: include/mcpc/ (definitions in include/mcpc/**/detail/*_impl.hpp, see
# include/mcpc/config/inline.hpp).
add_library(mcpc_core INTERFACE)
add_library(mcpc::core ALIAS mcpc_core)
set_target_properties(mcpc_core PROPERTIES EXPORT_NAME core)
target_compile_features(mcpc_core INTERFACE cxx_std_17)
# One Eigen alignment bound for the library and every consumer, whatever their -march: see
# include/mcpc/config/abi.hpp (a consumer built with -march=native crashed without it).
target_compile_definitions(mcpc_core INTERFACE EIGEN_MAX_ALIGN_BYTES=16
                                               EIGEN_MALLOC_ALREADY_ALIGNED=0)
target_include_directories(mcpc_core INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                               $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mcpc_core INTERFACE Eigen3::Eigen)

# ---- mcpc::core_compiled: the same core compiled once (MCPC_SEPARATE_COMPILATION) -------------
# The compiled components below (and whatever links them) use the core this way: their files and
# their consumers' files then declare the core only, instead of each analysing and compiling all
# of it again (minutes per file). One translation unit per impl header; part of the core
# component (libmcpc_core_compiled.a, Eigen only). mcpc::core alone stays header-only.
# A part of an impl header (detail/X_impl_<part>.hpp, e.g. the NNLS stages) is not matched: it
# is compiled in the translation unit of the X_impl.hpp that includes it, and errors elsewhere.
file(GLOB_RECURSE MCPC_IMPL_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/include/mcpc/*_impl.hpp)
set(MCPC_CORE_TUS)
foreach(impl ${MCPC_IMPL_HEADERS})
  file(RELATIVE_PATH rel ${PROJECT_SOURCE_DIR}/include ${impl})
  string(REGEX REPLACE "[/.]" "_" stem "${rel}")
  set(tu ${PROJECT_BINARY_DIR}/core_tus/${stem}.cpp)
  file(CONFIGURE OUTPUT ${tu} CONTENT "#include \"${rel}\"\n")
  list(APPEND MCPC_CORE_TUS ${tu})
endforeach()
add_library(mcpc_core_compiled STATIC ${MCPC_CORE_TUS})
add_library(mcpc::core_compiled ALIAS mcpc_core_compiled)
set_target_properties(mcpc_core_compiled PROPERTIES POSITION_INDEPENDENT_CODE ON
                                                    EXPORT_NAME core_compiled)
target_compile_definitions(mcpc_core_compiled PUBLIC MCPC_SEPARATE_COMPILATION)
target_link_libraries(mcpc_core_compiled PUBLIC mcpc_core PRIVATE $<BUILD_INTERFACE:mcpc_warnings>)

# ---- mcpc::io: URDF loading (urdfdom) and YAML motion files (yaml-cpp) -----------------------
add_library(mcpc_io STATIC ${PROJECT_SOURCE_DIR}/src/io/urdf_loader.cpp
                           ${PROJECT_SOURCE_DIR}/src/io/motion_file.cpp
                           ${PROJECT_SOURCE_DIR}/src/io/robot_description.cpp
                           ${PROJECT_SOURCE_DIR}/src/io/motion_fit.cpp)
add_library(mcpc::io ALIAS mcpc_io)
set_target_properties(mcpc_io PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME io)
target_link_libraries(mcpc_io PUBLIC mcpc_core_compiled PRIVATE urdfdom::urdfdom_model yaml-cpp
                      $<BUILD_INTERFACE:mcpc_warnings>)

# ---- mcpc::sim: the centroidal plant and the scenario simulation -----------------------------
add_library(mcpc_sim STATIC ${PROJECT_SOURCE_DIR}/src/sim/centroidal_plant.cpp
                            ${PROJECT_SOURCE_DIR}/src/sim/child_process.cpp
                            ${PROJECT_SOURCE_DIR}/src/sim/scenario_simulation.cpp)
add_library(mcpc::sim ALIAS mcpc_sim)
set_target_properties(mcpc_sim PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME sim)
target_link_libraries(mcpc_sim PUBLIC mcpc_core_compiled PRIVATE $<BUILD_INTERFACE:mcpc_warnings>)

# ---- mcpc::mcpc: everything but MuJoCo (core + io + sim) -------------------------------------
add_library(mcpc INTERFACE)
add_library(mcpc::mcpc ALIAS mcpc)
set_target_properties(mcpc PROPERTIES EXPORT_NAME mcpc)
target_link_libraries(mcpc INTERFACE mcpc_io mcpc_sim)

# ---- optional MuJoCo backend: mcpc::mujoco (robot, scenes; renderer with OSMesa and libpng) ---
set(MCPC_HAS_MUJOCO OFF)
set(MCPC_MUJOCO_RENDERER OFF)
if(MCPC_WITH_MUJOCO)
  find_package(mujoco QUIET)  # Debian's libmujoco-dev also needs libqhull-dev and libgl-dev
endif()
if(MCPC_REQUIRE_ALL AND NOT mujoco_FOUND)
  message(FATAL_ERROR "mcpc: MCPC_REQUIRE_ALL and MuJoCo not found (scripts/deps.sh installs "
                      "libmujoco-dev, libqhull-dev, libgl-dev; or MCPC_WITH_MUJOCO=OFF)")
endif()
if(mujoco_FOUND)
  set(MCPC_HAS_MUJOCO ON)
  add_library(mcpc_mujoco STATIC ${PROJECT_SOURCE_DIR}/src/mujoco/mujoco_robot.cpp
                                 ${PROJECT_SOURCE_DIR}/src/mujoco/scene.cpp
                                 ${PROJECT_SOURCE_DIR}/src/mujoco/grasp.cpp
                                 ${PROJECT_SOURCE_DIR}/src/mujoco/humanoid_simulation.cpp
                                 ${PROJECT_SOURCE_DIR}/src/mujoco/humanoid_run.cpp
                                 ${PROJECT_SOURCE_DIR}/src/mujoco/start_posture.cpp
                                 ${PROJECT_SOURCE_DIR}/src/mujoco/humanoid_options.cpp
                                 ${PROJECT_SOURCE_DIR}/src/mujoco/humanoid_report.cpp
                                 ${PROJECT_SOURCE_DIR}/src/mujoco/joint_limits.cpp
                                 ${PROJECT_SOURCE_DIR}/src/mujoco/robot_mjcf.cpp
                                 ${PROJECT_SOURCE_DIR}/src/mujoco/replay.cpp)
  # Where run_humanoid() looks for the humanoid's files: the source tree's examples/models when
  # it exists (a build tree), else the installed share/mcpc/models, then /usr/share/mcpc/models
  # (the .deb's prefix); MCPC_MODEL_DIR overrides them.
  set_source_files_properties(${PROJECT_SOURCE_DIR}/src/mujoco/humanoid_simulation.cpp PROPERTIES
    COMPILE_DEFINITIONS "MCPC_SOURCE_MODEL_DIR=\"${PROJECT_SOURCE_DIR}/examples/models\";MCPC_INSTALLED_MODEL_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/mcpc/models:/usr/share/mcpc/models\"")
  # Where write_replay() finds the built viewer (viewer.js, index.html: viewer/CMakeLists.txt):
  # the build tree's, then the installed share/mcpc/viewer; MCPC_VIEWER_DIR overrides them.
  set_source_files_properties(${PROJECT_SOURCE_DIR}/src/mujoco/replay.cpp PROPERTIES
    COMPILE_DEFINITIONS "MCPC_VIEWER_DIRS=\"${PROJECT_BINARY_DIR}/viewer:${CMAKE_INSTALL_FULL_DATADIR}/mcpc/viewer:/usr/share/mcpc/viewer\"")
  add_library(mcpc::mujoco ALIAS mcpc_mujoco)
  set_target_properties(mcpc_mujoco PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME mujoco)
  target_link_libraries(mcpc_mujoco PUBLIC mcpc_io mcpc_sim mujoco::mujoco
                        PRIVATE urdfdom::urdfdom_model $<BUILD_INTERFACE:mcpc_warnings>)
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

if(MCPC_WITH_PYTHON)
  add_subdirectory(python)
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

# The browser replay's viewer and its tests (after tools: mcpc-sim depends on the bundle).
add_subdirectory(viewer)

if(MCPC_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

# ---- install and package export -------------------------------------------------------------
# One export set per component (cmake/mcpcConfig.cmake.in loads the requested ones).
set(MCPC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/mcpc)
set(MCPC_HEADER_EXCLUDES)
set(MCPC_COMPONENTS core io sim)
if(MCPC_HAS_MUJOCO)
  list(APPEND MCPC_COMPONENTS mujoco)
  if(NOT MCPC_MUJOCO_RENDERER)
    list(APPEND MCPC_HEADER_EXCLUDES PATTERN "renderer.hpp" EXCLUDE)
  endif()
else()
  list(APPEND MCPC_HEADER_EXCLUDES PATTERN "mujoco" EXCLUDE)
endif()
foreach(component ${MCPC_COMPONENTS})
  set(targets mcpc_${component})
  if(component STREQUAL "core")
    list(APPEND targets mcpc_core_compiled)
  endif()
  install(TARGETS ${targets} EXPORT mcpc-${component}-targets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(EXPORT mcpc-${component}-targets NAMESPACE mcpc:: DESTINATION ${MCPC_CMAKE_DIR})
endforeach()
install(TARGETS mcpc EXPORT mcpc-targets)
install(EXPORT mcpc-targets NAMESPACE mcpc:: DESTINATION ${MCPC_CMAKE_DIR})
install(DIRECTORY include/mcpc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} ${MCPC_HEADER_EXCLUDES})
# The humanoid, the paper's motion files and the plot scripts, for mcpc-sim and the examples.
install(DIRECTORY examples/models examples/motions examples/robots DESTINATION ${CMAKE_INSTALL_DATADIR}/mcpc)
install(PROGRAMS scripts/plot_humanoid.py scripts/plot_scenario.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/mcpc/scripts)
configure_package_config_file(cmake/mcpcConfig.cmake.in ${PROJECT_BINARY_DIR}/mcpcConfig.cmake
                              INSTALL_DESTINATION ${MCPC_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/mcpcConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/mcpcConfig.cmake ${PROJECT_BINARY_DIR}/mcpcConfigVersion.cmake
        DESTINATION ${MCPC_CMAKE_DIR})

# pkg-config, for builds without CMake: mcpc-core (headers, Eigen) and mcpc (core + io + sim).
# The .pc files are relocatable (prefix from ${pcfiledir}), so a staged or unpacked install works.
file(RELATIVE_PATH MCPC_PC_TO_PREFIX ${CMAKE_INSTALL_FULL_LIBDIR}/pkgconfig ${CMAKE_INSTALL_PREFIX})
foreach(pc mcpc-core mcpc)
  configure_file(cmake/${pc}.pc.in ${PROJECT_BINARY_DIR}/${pc}.pc @ONLY)
  install(FILES ${PROJECT_BINARY_DIR}/${pc}.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
endforeach()

# cpack -G DEB (in the build directory): one package with the headers, libraries, tools, CMake
# package, pkg-config files and the Python module.
set(CPACK_PACKAGE_NAME mcpc)
set(CPACK_PACKAGE_VENDOR "mcpc")
set(CPACK_PACKAGE_CONTACT "mcpc maintainers <mcpc@localhost>")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "${PROJECT_DESCRIPTION}")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION libdevel)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "libeigen3-dev (>= 3.3), liburdfdom-dev, libyaml-cpp-dev")
if(MCPC_HAS_MUJOCO)
  string(APPEND CPACK_DEBIAN_PACKAGE_DEPENDS ", libmujoco-dev")
endif()
set(CPACK_DEBIAN_PACKAGE_SUGGESTS
    "python3-numpy, python3-yaml, python3-matplotlib, python3-distributed")
include(CPack)
