# mcpc-sim's exit codes and its stdout (issue 30, items 5 and 9): 0 performed, 1 fell, 2 bad input,
# 3 standing but not performed; stdout is one JSON object whatever the motion's name holds; faults
# and pushes that cannot happen are bad input, not silent no-ops.
# Run as: cmake -DEXE=... -DMOTION=walk_flat.yaml -DWORK=dir -P this-file.
cmake_minimum_required(VERSION 3.16)
file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")

function(sim code)
  execute_process(COMMAND ${EXE} ${ARGN} --out "${WORK}/out" --no-plots WORKING_DIRECTORY "${WORK}"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL code)
    message(FATAL_ERROR "mcpc-sim ${ARGN}: exit ${rc}, expected ${code}\n${out}${err}")
  endif()
  if(code EQUAL 2)
    if(NOT out STREQUAL "")
      message(FATAL_ERROR "mcpc-sim ${ARGN}: bad input but stdout is not empty:\n${out}")
    endif()
  else()
    # stdout is exactly one JSON object (string(JSON) fails on anything else).
    string(JSON outcome ERROR_VARIABLE json_error GET "${out}" outcome)
    if(json_error)
      message(FATAL_ERROR "mcpc-sim ${ARGN}: stdout is not JSON (${json_error}):\n${out}")
    endif()
    set(last_out "${out}" PARENT_SCOPE)
    set(last_outcome "${outcome}" PARENT_SCOPE)
  endif()
  if(EXISTS "${WORK}/MUJOCO_LOG.TXT")
    message(FATAL_ERROR "mcpc-sim ${ARGN}: left MUJOCO_LOG.TXT in the working folder")
  endif()
endfunction()

# A 100 s dropped-cycles fault from 0.5 s: the controller holds, the robot stands where it
# started, 1.05 m from the end of the walk: standing but not performed.
sim(3 "${MOTION}" --fault dropped_cycles,0.5,100)
string(JSON fell GET "${last_out}" fell)
string(JSON final GET "${last_out}" final_com_error)
if(NOT last_outcome STREQUAL "not_performed" OR fell OR NOT final GREATER 0.5)
  message(FATAL_ERROR "dropped cycles: outcome ${last_outcome}, fell ${fell}, final ${final}")
endif()
# The same with a tolerance beyond the distance is performed: the code follows the tolerance.
sim(0 "${MOTION}" --fault dropped_cycles,0.5,100 --com-tolerance 2)

# A 10 m/s push (the largest allowed) ends in a fall; beyond it is bad input.
sim(1 "${MOTION}" --push 1,10,0)
if(NOT last_outcome STREQUAL "fell")
  message(FATAL_ERROR "10 m/s push: outcome ${last_outcome}")
endif()
sim(2 "${MOTION}" --push 1,1e6,0)
sim(2 "${MOTION}" --push 1,nan,0)
# Faults and pushes that cannot happen.
sim(2 "${MOTION}" --fault ft_spike,1,1,4,100)        # no limb 4
sim(2 "${MOTION}" --fault frozen_encoder,1,1,999,0)  # no joint 999
sim(2 "${MOTION}" --fault imu_nan,1000,1)            # after the run's end
sim(2 "${MOTION}" --push 1000,0.1,0)
sim(2 "${MOTION}" --push -1,0.1,0)                    # before the start: not a silent no-op
sim(2 "${MOTION}" --duration 1e7)
sim(2 "${MOTION}" --duration nan)
sim(2 "${MOTION}" --com-tolerance 0)

# The planner (docs/mpc.md): an unknown one, a missing value and an MPC planner's rate whose
# period exceeds the MPC's horizon are bad input whose message names the flag; a short run with
# the MPC planner says so in its summary.
function(refused flag)
  execute_process(COMMAND ${EXE} "${MOTION}" ${ARGN} --out "${WORK}/out" --no-plots
                  WORKING_DIRECTORY "${WORK}"
                  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 2 OR NOT out STREQUAL "" OR NOT err MATCHES "^mcpc-sim: ${flag}[: ]")
    message(FATAL_ERROR "mcpc-sim ${ARGN}: exit ${rc}, expected 2 naming ${flag}\n${out}${err}")
  endif()
endfunction()
refused("--planner" --planner foo)
refused("--planner" --planner)
refused("--mpc-rate" --planner mpc --mpc-rate 0.2)
refused("--mpc-rate" --planner mpc --mpc-rate 2 --mpc-horizon 0.4)
sim(0 "${MOTION}" --planner mpc --duration 0.3)
string(JSON planner GET "${last_out}" planner)
string(JSON solves GET "${last_out}" mpc updates)
if(NOT planner STREQUAL "mpc" OR NOT solves EQUAL 150)  # every 2 ms cycle of 0.3 s
  message(FATAL_ERROR "--planner mpc: planner ${planner}, ${solves} MPC solves (expected 150)")
endif()
sim(0 "${MOTION}" --planner preview --duration 0.3)
string(JSON planner GET "${last_out}" planner)
if(NOT planner STREQUAL "preview")
  message(FATAL_ERROR "--planner preview: planner ${planner}")
endif()

# A name with control characters, quotes, backslashes and bytes that are not UTF-8: the JSON
# still parses and gives the name back.
file(READ "${MOTION}" text)
string(ASCII 1 27 soh_esc)
string(REGEX MATCH "\nname: [^\n]*\n" name_line "${text}")
string(REPLACE "${name_line}" "\nname: \"a\\tb\\\"c\\\\d${soh_esc}e\"\n" text "${text}")
file(WRITE "${WORK}/named.yaml" "${text}")
sim(0 "${WORK}/named.yaml" --duration 0.2)
string(JSON name GET "${last_out}" motion)
string(ASCII 9 tab)
if(NOT name STREQUAL "a${tab}b\"c\\d${soh_esc}e")
  message(FATAL_ERROR "the name came back as '${name}'")
endif()
file(REMOVE_RECURSE "${WORK}")
