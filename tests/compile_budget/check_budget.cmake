# cmake -DTIME=/usr/bin/time -DCXX=g++ -DSOURCE=consumer.cpp -DINCLUDE=include
#       -DEIGEN_INCLUDE=/usr/include/eigen3 [-DDEFINE=-DX] -DOUTPUT=x.o -DMAX_CPU_SECONDS=s
#       -DMAX_RSS_MB=mb -P check_budget.cmake
# Compiles SOURCE header-only at -O2 (the core's public compile definitions, the project's
# warnings as errors) under GNU time and fails if the compile fails or its CPU time (user + sys)
# or peak memory (max RSS) exceeds the budget.
foreach(var TIME CXX SOURCE INCLUDE EIGEN_INCLUDE OUTPUT MAX_CPU_SECONDS MAX_RSS_MB)
  if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
    message(FATAL_ERROR "check_budget.cmake: ${var} not set")
  endif()
endforeach()
set(eigen_flags)
foreach(dir ${EIGEN_INCLUDE})
  list(APPEND eigen_flags -isystem ${dir})
endforeach()
set(report ${OUTPUT}.time)
file(REMOVE ${report} ${OUTPUT})
execute_process(
  COMMAND ${TIME} -f "%U %S %M" -o ${report} ${CXX} -std=c++17 -O2 -DEIGEN_MAX_ALIGN_BYTES=16
          -DEIGEN_MALLOC_ALREADY_ALIGNED=0 ${DEFINE} -I${INCLUDE} ${eigen_flags} -Wall -Wextra
          -Wpedantic -Werror -c ${SOURCE} -o ${OUTPUT}
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "compiling ${SOURCE} ${DEFINE} failed (${rc})")
endif()
if(NOT EXISTS ${report})
  message(FATAL_ERROR "${TIME} wrote no report")
endif()
file(STRINGS ${report} lines)
list(GET lines -1 last)  # GNU time puts a note on a line of its own before the figures if any
string(REGEX MATCH "^([0-9.]+) ([0-9.]+) ([0-9]+)$" matched "${last}")
if(NOT matched)
  message(FATAL_ERROR "unexpected ${TIME} report: '${last}'")
endif()
set(user ${CMAKE_MATCH_1})
set(sys ${CMAKE_MATCH_2})
math(EXPR rss_mb "${CMAKE_MATCH_3} / 1024")
# CMake's math() is integer-only: compare centiseconds.
string(REGEX REPLACE "^([0-9]+)\\.([0-9][0-9]).*$" "\\1\\2" user_cs "${user}")
string(REGEX REPLACE "^([0-9]+)\\.([0-9][0-9]).*$" "\\1\\2" sys_cs "${sys}")
string(REGEX REPLACE "^0+([0-9])" "\\1" user_cs "${user_cs}")
string(REGEX REPLACE "^0+([0-9])" "\\1" sys_cs "${sys_cs}")
math(EXPR cpu_cs "${user_cs} + ${sys_cs}")
math(EXPR budget_cs "${MAX_CPU_SECONDS} * 100")
message(STATUS "${SOURCE} ${DEFINE}: user ${user} s + sys ${sys} s (budget ${MAX_CPU_SECONDS} s), "
               "max RSS ${rss_mb} MB (budget ${MAX_RSS_MB} MB)")
if(cpu_cs GREATER budget_cs)
  message(FATAL_ERROR "compile CPU time ${user} + ${sys} s above the budget of ${MAX_CPU_SECONDS} s")
endif()
if(rss_mb GREATER MAX_RSS_MB)
  message(FATAL_ERROR "compiler peak memory ${rss_mb} MB above the budget of ${MAX_RSS_MB} MB")
endif()
