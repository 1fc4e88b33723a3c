# Puts an installed mcpc into a scratch directory, then configures, builds and runs downstream
# projects against it. Run by ctest (consumer_*):
#   PREFIX_MODE  install: cmake --install of the build tree into WORK_DIR/prefix;
#                deb: cpack -G DEB in the build tree, the .deb unpacked (dpkg-deb -x) into
#                WORK_DIR/root, prefix WORK_DIR/root/usr (nothing is installed on the machine)
#   PROJECTS     subdirectories of SOURCE_DIR to build with find_package(mcpc) ("." is the
#                all-in-one project the README shows, "core" the core alone, "components")
#   BAD          ON: also check that an unknown component fails find_package clearly
#   PKG_CONFIG   ON: also build with pkg-config alone (no CMake package): the core from
#                `pkg-config --cflags mcpc-core` with no library at all, io + sim from `mcpc`
#   PYTHON       ON: import the installed Python module and run tests/python against it
#   CONSUMER_FLAGS  compiler flags of the consumer (-march=native, sanitizers): the package must
#                work whatever flags the integrator builds with.
file(REMOVE_RECURSE ${WORK_DIR})
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "command failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  message(STATUS "${out}")
endfunction()
if(NOT PREFIX_MODE)
  set(PREFIX_MODE install)
endif()
# PROJECTS comes in with -D (a cache entry): unsetting it would only uncover that entry again,
# so the list to build gets a name of its own.
if(PROJECTS STREQUAL "none")
  set(project_list)
elseif(NOT PROJECTS)
  set(project_list .)
else()
  set(project_list ${PROJECTS})
endif()
if(PREFIX_MODE STREQUAL "deb")
  run(cpack -G DEB --config ${BUILD_DIR}/CPackConfig.cmake -B ${WORK_DIR}/deb)
  file(GLOB debs ${WORK_DIR}/deb/*.deb)
  list(LENGTH debs n)
  if(NOT n EQUAL 1)
    message(FATAL_ERROR "cpack -G DEB made ${n} packages: ${debs}")
  endif()
  run(dpkg-deb --info ${debs})
  run(dpkg-deb -x ${debs} ${WORK_DIR}/root)
  set(prefix ${WORK_DIR}/root/usr)
else()
  set(prefix ${WORK_DIR}/prefix)
  run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
endif()
separate_arguments(flags UNIX_COMMAND "${CONSUMER_FLAGS}")
string(REPLACE ";" " " flags "${flags}")
set(models ${SOURCE_DIR}/../../examples/models)
set(motions ${SOURCE_DIR}/../../examples/motions)
foreach(project IN LISTS project_list)
  string(MAKE_C_IDENTIFIER "${project}" id)
  set(build ${WORK_DIR}/build_${id})
  run(${CMAKE_COMMAND} -S ${SOURCE_DIR}/${project} -B ${build} -DCMAKE_PREFIX_PATH=${prefix}
      -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CXX_FLAGS=${flags}"
      "-DCMAKE_EXE_LINKER_FLAGS=${flags}")
  run(${CMAKE_COMMAND} --build ${build})
  foreach(program consumer consumer_core)
    if(EXISTS ${build}/${program})
      run(${build}/${program})
    endif()
  endforeach()
  foreach(program consumer_io_sim consumer_components)
    if(EXISTS ${build}/${program})
      run(${build}/${program} ${motions}/walk_flat.yaml ${models}/mcpc_humanoid.urdf)
    endif()
  endforeach()
  if(EXISTS ${build}/consumer_mujoco)
    run(${build}/consumer_mujoco ${models}/mcpc_humanoid.xml ${models}/mcpc_humanoid.urdf
        ${WORK_DIR}/consumer_mujoco.png)
  endif()
endforeach()
if(BAD)
  execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/bad_component
                          -B ${WORK_DIR}/build_bad -DCMAKE_PREFIX_PATH=${prefix}
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(rc EQUAL 0 OR NOT err MATCHES "no component 'bogus'")
    message(FATAL_ERROR "find_package(mcpc COMPONENTS core bogus) did not fail clearly (${rc}):\n"
                        "${out}\n${err}")
  endif()
  message(STATUS "unknown component refused: ${err}")
endif()
if(PKG_CONFIG)
  file(GLOB_RECURSE pcs ${prefix}/*/mcpc-core.pc)
  list(GET pcs 0 pc)
  get_filename_component(pcdir ${pc} DIRECTORY)
  set(ENV{PKG_CONFIG_PATH} ${pcdir})
  foreach(package mcpc-core mcpc)
    execute_process(COMMAND pkg-config --cflags --libs ${package} RESULT_VARIABLE rc
                    OUTPUT_VARIABLE pc_${package} ERROR_VARIABLE err
                    OUTPUT_STRIP_TRAILING_WHITESPACE)
    if(NOT rc EQUAL 0)
      message(FATAL_ERROR "pkg-config ${package} failed: ${err}")
    endif()
    separate_arguments(pc_${package} UNIX_COMMAND "${pc_${package}}")
  endforeach()
  # The core: the compiler, the mcpc headers and Eigen's, nothing to link.
  if("${pc_mcpc-core}" MATCHES "(^|;)-l")
    message(FATAL_ERROR "mcpc-core.pc links libraries: ${pc_mcpc-core}")
  endif()
  run(${CXX} ${flags} -O2 ${SOURCE_DIR}/pkg_core_main.cpp ${pc_mcpc-core} -o ${WORK_DIR}/pc_core)
  run(${WORK_DIR}/pc_core)
  run(${CXX} ${flags} -O2 ${SOURCE_DIR}/components_main.cpp ${pc_mcpc} -o ${WORK_DIR}/pc_io_sim)
  run(${WORK_DIR}/pc_io_sim ${motions}/walk_flat.yaml ${models}/mcpc_humanoid.urdf)
endif()
if(PYTHON)
  # The installed module and the Python tests against it (the humanoid run is left to the build
  # tree's python_test_humanoid: it takes minutes).
  file(GLOB_RECURSE modules ${prefix}/lib/python3/dist-packages/mcpc*.so)
  if(NOT modules)
    message(FATAL_ERROR "no Python module under ${prefix}/lib/python3/dist-packages")
  endif()
  set(ENV{PYTHONPATH} ${prefix}/lib/python3/dist-packages)
  set(ENV{MCPC_PYTHON_PREFIX} ${prefix})
  set(ENV{MCPC_SOURCE_DIR} ${SOURCE_DIR}/../..)
  run(/usr/bin/python3 -m pytest -q -p no:cacheprovider -k "not humanoid" ${SOURCE_DIR}/../python)
endif()
message(STATUS "consumer built with '${flags}' and ran against ${prefix}")
