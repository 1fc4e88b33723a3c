# libFuzzer targets (clang only), enabled by MCPC_BUILD_FUZZERS. scripts/fuzz.sh builds them with
# the whole project instrumented (-fsanitize=fuzzer-no-link,address,undefined) for coverage-guided
# runs; the sanitizer stage of scripts/test.sh builds them in its ASan + UBSan tree and replays the
# committed seed corpus once per target (ctest: fuzz_replay_<target>).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MCPC_BUILD_FUZZERS needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}")
endif()
set(MCPC_FUZZ_TARGETS motion_file urdf nnls dare controller)
foreach(target ${MCPC_FUZZ_TARGETS})
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_include_directories(fuzz_${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(fuzz_${target} PRIVATE mcpc::mcpc mcpc_warnings)
  # -runs=0: execute every corpus input once, then stop.
  add_test(NAME fuzz_replay_${target}
           COMMAND fuzz_${target} -runs=0 ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
endforeach()
