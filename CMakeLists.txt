cmake_minimum_required(VERSION 3.22)
project(mcpc VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Centroidal preview control and stabilization for humanoid multi-contact motion")

option(MCPC_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MCPC_BUILD_BENCHMARKS "Build the Google Benchmark programs under tests/bench" ON)
option(MCPC_BUILD_EXAMPLES "Build the example programs" ON)
option(MCPC_BUILD_TOOLS "Build the command-line tools (mcpc-gains)" ON)
option(MCPC_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(MCPC_BUILD_FUZZERS "Build the libFuzzer targets under tests/fuzz (clang only)" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)  # Debian's urdfdom ships no version file
find_package(yaml-cpp REQUIRED)  # motion files (src/motion); Debian 0.7: target yaml-cpp

# Warning flags shared by every target of this project (not exported to consumers).
add_library(mcpc_warnings INTERFACE)
target_compile_options(mcpc_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${MCPC_WERROR}>:-Werror>)

# The library: headers under include/mcpc, non-template parts under src/.
file(GLOB_RECURSE MCPC_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp)
add_library(mcpc STATIC ${MCPC_SOURCES})
add_library(mcpc::mcpc ALIAS mcpc)
set_target_properties(mcpc PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME mcpc)
target_compile_definitions(mcpc PRIVATE MCPC_VERSION_STRING="${PROJECT_VERSION}")
target_compile_features(mcpc PUBLIC cxx_std_17)
target_include_directories(mcpc PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                       $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(mcpc PUBLIC Eigen3::Eigen PRIVATE urdfdom::urdfdom_model yaml-cpp
                      $<BUILD_INTERFACE:mcpc_warnings>)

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
install(TARGETS mcpc EXPORT mcpcTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/mcpc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
set(MCPC_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/mcpc)
install(EXPORT mcpcTargets NAMESPACE mcpc:: DESTINATION ${MCPC_CMAKE_DIR})
configure_package_config_file(cmake/mcpcConfig.cmake.in ${PROJECT_BINARY_DIR}/mcpcConfig.cmake
                              INSTALL_DESTINATION ${MCPC_CMAKE_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/mcpcConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/mcpcConfig.cmake ${PROJECT_BINARY_DIR}/mcpcConfigVersion.cmake
        DESTINATION ${MCPC_CMAKE_DIR})
