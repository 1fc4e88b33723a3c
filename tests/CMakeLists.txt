find_package(GTest REQUIRED)
include(GoogleTest)

# Test support: heap-allocation counter (replaces malloc & co. in the executables that link it).
add_library(mcpc_test_support STATIC common/alloc_counter.cpp)
target_include_directories(mcpc_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(mcpc_test_support PUBLIC mcpc::mcpc PRIVATE mcpc_warnings)

# mcpc_add_gtest(<name> SOURCES <files...> [LIBS <targets...>])
# One gtest executable per module; MCPC_SOURCE_DIR points at the repository (for fixtures).
# Sources whose name (without extension) is in MCPC_SKIP_TEST_FILES are left out (the sanitizer
# stage of CI skips test_dare, see scripts/test_sanitizers.sh).
set(MCPC_SKIP_TEST_FILES "" CACHE STRING "Test source files (names without extension) not to build")
function(mcpc_add_gtest name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  set(sources)
  foreach(src ${ARG_SOURCES})
    get_filename_component(stem ${src} NAME_WE)
    if(stem IN_LIST MCPC_SKIP_TEST_FILES)
      message(STATUS "mcpc: test file ${src} of ${name} skipped (MCPC_SKIP_TEST_FILES)")
    else()
      list(APPEND sources ${src})
    endif()
  endforeach()
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE mcpc::mcpc mcpc_test_support GTest::gtest GTest::gtest_main
                        mcpc_warnings ${ARG_LIBS})
  target_compile_definitions(${name} PRIVATE MCPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # A test that calls GTEST_SKIP (no AVX2, no Atlas, no OSMesa...) shows in ctest as skipped, not
  # as passed, and scripts/test.sh counts it (and fails unless MCPC_ALLOW_SKIPS=1).
  set(skip_regex "\\[  SKIPPED \\]")
  if(ARG_LABELS)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120
                         PROPERTIES LABELS "${ARG_LABELS}" SKIP_REGULAR_EXPRESSION "${skip_regex}")
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120
                         PROPERTIES SKIP_REGULAR_EXPRESSION "${skip_regex}")
  endif()
endfunction()

# Every module directory with its own CMakeLists.txt is a test module, except those listed in
# MCPC_SKIP_TEST_MODULES (the sanitizer stage of CI skips header_only, see
# scripts/test_sanitizers.sh).
set(MCPC_SKIP_TEST_MODULES "" CACHE STRING "Test module directories under tests/ not to build")
file(GLOB MCPC_TEST_DIRS LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir ${MCPC_TEST_DIRS})
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    get_filename_component(sub ${dir} NAME)
    if(sub IN_LIST MCPC_SKIP_TEST_MODULES)
      message(STATUS "mcpc: test module ${sub} skipped (MCPC_SKIP_TEST_MODULES)")
    elseif(NOT sub STREQUAL "consumer" AND NOT sub STREQUAL "bench" AND NOT sub STREQUAL "fuzz")
      add_subdirectory(${sub})
    endif()
  endif()
endforeach()

if(MCPC_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# The installed package must be usable: install to a scratch prefix, then configure, build and
# run downstream projects (tests/consumer) against it: the all-in-one project with default flags,
# with -march=native (AVX-512 on the CI machine: Eigen would align to 64 bytes by default, the
# library to 16) and with -mavx2 under AddressSanitizer and UBSan (a layout or allocator mismatch
# is a crash or an ASan report); the core alone (Eigen only); the components (and an unknown one
# refused); pkg-config without CMake; and the Debian package from cpack, unpacked into a scratch
# root, with the Python tests run on its module. Each installs into its own scratch prefix, so
# they run in parallel under ctest -j. Variant: name|flags|key=value options of check.cmake.
foreach(variant IN ITEMS "find_package||" "march_native|-march=native|"
                "avx2_asan|-mavx2 -fsanitize=address,undefined -fno-sanitize-recover=all|"
                "core||PROJECTS=core" "components||PROJECTS=components,BAD=ON"
                "pkg_config||PROJECTS=none,PKG_CONFIG=ON"
                "deb||PREFIX_MODE=deb,PROJECTS=components,PYTHON=ON")
  string(REPLACE "|" ";" parts "${variant}")
  list(GET parts 0 name)
  list(GET parts 1 flags)
  list(GET parts 2 options)
  set(defines)
  if(options)
    string(REPLACE "," ";" options "${options}")
    foreach(option ${options})
      list(APPEND defines -D${option})
    endforeach()
  endif()
  add_test(NAME consumer_${name}
           COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                   -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                   -DWORK_DIR=${PROJECT_BINARY_DIR}/consumer-${name} -DCXX=${CMAKE_CXX_COMPILER}
                   "-DCONSUMER_FLAGS=${flags}" ${defines}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/check.cmake)
endforeach()

find_program(MCPC_CLANG_FORMAT clang-format)
if(MCPC_CLANG_FORMAT)
  add_test(NAME clang_format_clean COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_format.sh)
endif()

# Every line of the mutation list still names exactly one place of the code: a refactoring that
# moves a pattern must move its mutation too (scripts/mutate.sh runs the list itself).
add_test(NAME mutation_list_matches_the_code
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/mutate.sh --check)

# Folders are layers: every header of include/mcpc includes only its own folder and the layers
# below it (the table in scripts/check_layers.py); the self-test plants violations it must report.
# (Standard library only: any python3 runs it.)
find_program(MCPC_SYSTEM_PYTHON python3 HINTS /usr/bin)
if(MCPC_SYSTEM_PYTHON)
  add_test(NAME include_layers
           COMMAND ${MCPC_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py
                   ${PROJECT_SOURCE_DIR})
  add_test(NAME include_layers_self_test
           COMMAND ${MCPC_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/check_layers.py --self-test)
  # Every relative link of README.md, CHANGELOG.md and docs/ resolves (files and headings), the
  # README stays a front page (at most 220 lines), its full-body figures and results.md's are the
  # ones the tests assert, and every test docs/testing.md names for a README figure exists.
  add_test(NAME docs_links
           COMMAND ${MCPC_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/check_docs.py
                   ${PROJECT_SOURCE_DIR})
  add_test(NAME docs_links_self_test
           COMMAND ${MCPC_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/check_docs.py --self-test)
endif()
