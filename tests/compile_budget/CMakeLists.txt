# Compile-time budget of the header-only core (docs/performance.md, "Compile time"): consumer.cpp
# is the one file an integrator of mcpc::core writes (planner, projection, the Controller
# pipeline; with MCPC_BUDGET_WHOLE_BODY also the WholeBodyController). Each test compiles it with
# the project's C++ compiler (not through ccache) at -O2, header-only, under /usr/bin/time, and
# fails when the compile fails or takes more CPU time (user + sys) or memory (max RSS) than its
# budget.
#
# The budgets: measured with gcc 12 on the shared 2-core development machine (user + sys, max
# RSS, load about 3), the controller unit takes 14.9 s / 839 MB and the whole-body unit 26.0 s /
# 1287 MB (main at 980a10b: 17.9 s / 942 MB and 28.4 s / 1376 MB; before the Riccati checks and
# the preview set-up went to plain arrays, 59.4 s / 2.16 GB and 74.7 s / 2.32 GB). CPU time (not
# wall time) and peak memory depend little on the load of the machine (an earlier state of
# the controller unit took 20.5 s quiet, 25.9 s next to two other builds, at the same memory),
# so the budgets sit at about 2x the measured CPU time and 1.4x the memory: generous for a noisy
# machine, and an instantiation of an old cost coming back (3x would not catch it) fails. The
# target of issue 35 (10 s and 600 MB for the controller unit, 15 s with the whole-body
# controller) is not reached yet: see docs/performance.md, "Compile time".
find_program(MCPC_GNU_TIME NAMES time PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT MCPC_GNU_TIME)
  message(STATUS "mcpc: /usr/bin/time not found, compile_budget tests not added")
  return()
endif()
foreach(variant "controller||30|1200" "whole_body|-DMCPC_BUDGET_WHOLE_BODY|52|1800")
  string(REPLACE "|" ";" parts "${variant}")
  list(GET parts 0 name)
  list(GET parts 1 define)
  list(GET parts 2 max_cpu)
  list(GET parts 3 max_rss)
  add_test(NAME compile_budget_${name}
           COMMAND ${CMAKE_COMMAND} -DTIME=${MCPC_GNU_TIME} -DCXX=${CMAKE_CXX_COMPILER}
                   -DSOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer.cpp
                   -DINCLUDE=${PROJECT_SOURCE_DIR}/include
                   "-DEIGEN_INCLUDE=$<TARGET_PROPERTY:Eigen3::Eigen,INTERFACE_INCLUDE_DIRECTORIES>"
                   -DDEFINE=${define} -DOUTPUT=${CMAKE_CURRENT_BINARY_DIR}/consumer_${name}.o
                   -DMAX_CPU_SECONDS=${max_cpu} -DMAX_RSS_MB=${max_rss}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/check_budget.cmake)
  set_tests_properties(compile_budget_${name} PROPERTIES TIMEOUT 900 LABELS compile_budget)
endforeach()
