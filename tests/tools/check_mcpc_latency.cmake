cmake_policy(SET CMP0057 NEW)  # if(... IN_LIST ...)
# Runs mcpc-latency like a user would and checks its JSON (CMake's string(JSON) parses it).
function(expect_exit code)
  execute_process(COMMAND ${EXE} ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL code)
    message(FATAL_ERROR "mcpc-latency ${ARGN}: exit ${rc}, expected ${code}\n${out}${err}")
  endif()
  if(code EQUAL 2 AND NOT err MATCHES "usage: mcpc-latency")
    message(FATAL_ERROR "mcpc-latency ${ARGN}: no usage message on stderr:\n${err}")
  endif()
  set(last_out "${out}" PARENT_SCOPE)
  set(last_err "${err}" PARENT_SCOPE)
endfunction()

# One run's checks: sizes, every stage's percentiles in order, identical replays, no bad cycle.
# STAGES: the stage names to check (default: Controller's).
function(check_run json index name cycles repeat)
  if(NOT DEFINED STAGES)
    set(STAGES update reference preview projection feedback distribution damping total)
  endif()
  string(JSON got_name GET "${json}" runs ${index} name)
  string(JSON got_cycles GET "${json}" runs ${index} cycles)
  string(JSON got_repeat GET "${json}" runs ${index} repeat)
  string(JSON deterministic GET "${json}" runs ${index} deterministic)
  string(JSON not_ok GET "${json}" runs ${index} not_ok)
  if(NOT got_name STREQUAL name OR NOT got_cycles EQUAL cycles OR NOT got_repeat EQUAL repeat)
    message(FATAL_ERROR "run ${index}: ${got_name} ${got_cycles} x ${got_repeat}, expected "
                        "${name} ${cycles} x ${repeat}")
  endif()
  # A replay from reset() must repeat the first one bit for bit, or the per-cycle minimum would
  # compare different work.
  if(NOT deterministic STREQUAL "ON" OR NOT not_ok EQUAL 0)
    message(FATAL_ERROR "run ${name}: deterministic ${deterministic}, not_ok ${not_ok}")
  endif()
  foreach(stage ${STAGES})
    set(prev 0)
    foreach(key p50 p99 p999 max)
      string(JSON v GET "${json}" runs ${index} stages ${stage} ${key})
      if(v LESS prev)
        message(FATAL_ERROR "run ${name}: ${stage}.${key} = ${v} below the previous percentile")
      endif()
      set(prev ${v})
    endforeach()
    string(JSON at GET "${json}" runs ${index} stages ${stage} max_cycle)
    if(at LESS 0 OR NOT at LESS cycles)
      message(FATAL_ERROR "run ${name}: ${stage}.max_cycle = ${at} outside [0, ${cycles})")
    endif()
  endforeach()
  # A part cannot take longer than the whole it is timed in (per cycle, so also for the medians
  # of the per-cycle minima): the controller's own total within the time around the call, and
  # for a whole-body run the centroidal pipeline and the IK within update().
  string(JSON update GET "${json}" runs ${index} stages update p50)
  foreach(part total controller ik)
    if(part IN_LIST STAGES)
      string(JSON v GET "${json}" runs ${index} stages ${part} p50)
      if(v GREATER update)
        message(FATAL_ERROR "run ${name}: ${part} p50 ${v} > update p50 ${update}")
      endif()
    endif()
  endforeach()
endfunction()

expect_exit(0 --scene A --scene C --cycles 400 --repeat 2)
string(JSON nruns LENGTH "${last_out}" runs)
if(NOT nruns EQUAL 2)
  message(FATAL_ERROR "expected 2 runs, got ${nruns}:\n${last_out}")
endif()
check_run("${last_out}" 0 A 400 2)
check_run("${last_out}" 1 C 400 2)
string(JSON mlock GET "${last_out}" realtime mlockall requested)
if(NOT mlock STREQUAL "OFF")
  message(FATAL_ERROR "mlockall reported as requested without --mlockall")
endif()

# A motion file: 1.5 s of walk_flat includes the first contact switches.
expect_exit(0 --motion ${MOTION} --cycles 750 --repeat 2)
check_run("${last_out}" 0 walk_flat 750 2)

# Real-time requests are granted or reported, never fatal.
expect_exit(0 --scene B --cycles 50 --mlockall --cpu 0)
string(JSON granted GET "${last_out}" realtime mlockall granted)
if(NOT granted AND NOT last_err MATCHES "mlockall refused")
  message(FATAL_ERROR "mlockall not granted and not reported on stderr:\n${last_err}")
endif()

# Bounds: nothing runs in a nanosecond, so --max-us 0.001 must fail with exit 3.
expect_exit(3 --scene A --cycles 50 --max-us 0.001)

# Coarse guard on the algorithm's worst case (README "Latency": about 2 x the median). With
# --repeat 5 each cycle is its minimum over five replays, which removes most of a shared
# machine's preemptions, and a loaded machine slows the median as much as the worst cycle; 6 x
# still catches a first cycle after reset() that samples the whole horizon itself (the ladder
# scene C: 4.1 x before reset() took the reference source, 2.2 x since).
expect_exit(0 --scene C --cycles 1000 --repeat 5 --max-ratio 6)

# WholeBodyController on the humanoid in MuJoCo (builds with MuJoCo only): 1.5 s of walk_flat
# from the simulated sensors, two replays of the whole simulation.
if(WHOLE_BODY)
  expect_exit(0 --whole-body ${MOTION} --cycles 750 --repeat 2)
  set(STAGES update validation estimation controller ik reference preview projection feedback
             distribution damping)
  check_run("${last_out}" 0 whole_body:walk_flat 750 2)
  unset(STAGES)
  expect_exit(1 --whole-body /nonexistent/motion.yaml)
  # The whole body's worst cycle within 3 x its median (issue 31; docs/whole_body.md, "Worst
  # case"), timed: the ladder's first 5 s (reset, the first grasps and releases, where the IK took
  # 8 steps at 5.9 x before its work per cycle was bounded; 2.0-2.3 x since), each cycle the
  # minimum of five replays. A shared machine can still slow a cycle in all five, so a run over
  # the bound is repeated up to twice; a real regression fails all three. The bound itself is
  # proven from counted work in test_humanoid_worst_case, which no load can fail.
  set(within FALSE)
  foreach(attempt 1 2 3)
    execute_process(COMMAND ${EXE} --whole-body ${LADDER} --cycles 2500 --repeat 5 --max-ratio 3
                    RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
    if(rc EQUAL 0)
      set(within TRUE)
      break()
    elseif(NOT rc EQUAL 3)
      message(FATAL_ERROR "mcpc-latency --whole-body ladder: exit ${rc}\n${out}${err}")
    endif()
    message(STATUS "mcpc-latency --whole-body ladder, attempt ${attempt}: ${err}")
  endforeach()
  if(NOT within)
    message(FATAL_ERROR "whole-body ladder: worst update() above 3 x its median in 3 runs:\n${err}")
  endif()
else()
  expect_exit(2 --whole-body ${MOTION})
endif()

expect_exit(2 --bogus)
expect_exit(2 --scene D)
expect_exit(2 --cycles 0)
expect_exit(2 --repeat)
expect_exit(2 --dt 0.01)
expect_exit(2 --fifo 100)
expect_exit(0 --help)
expect_exit(1 --motion /nonexistent/motion.yaml)
message(STATUS "mcpc-latency: contract checked")
