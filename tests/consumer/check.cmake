# Installs the mcpc build tree into a scratch prefix, then configures, builds and runs the consumer
# project against it with find_package(mcpc CONFIG REQUIRED). Run by ctest (consumer_*), once per
# set of consumer flags (CONSUMER_FLAGS, e.g. -march=native or -fsanitize=address): the package must
# work whatever flags the integrator builds with.
file(REMOVE_RECURSE ${WORK_DIR})
set(prefix ${WORK_DIR}/prefix)
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "command failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  message(STATUS "${out}")
endfunction()
run(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${prefix})
separate_arguments(flags UNIX_COMMAND "${CONSUMER_FLAGS}")
string(REPLACE ";" " " flags "${flags}")
run(${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}/build -DCMAKE_PREFIX_PATH=${prefix}
    -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_BUILD_TYPE=Release "-DCMAKE_CXX_FLAGS=${flags}"
    "-DCMAKE_EXE_LINKER_FLAGS=${flags}")
run(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
run(${WORK_DIR}/build/consumer)
if(EXISTS ${WORK_DIR}/build/consumer_mujoco)
  set(models ${SOURCE_DIR}/../../examples/models)
  run(${WORK_DIR}/build/consumer_mujoco ${models}/mcpc_humanoid.xml ${models}/mcpc_humanoid.urdf
      ${WORK_DIR}/consumer_mujoco.png)
endif()
message(STATUS "consumer built with '${flags}' and ran against ${prefix}")
