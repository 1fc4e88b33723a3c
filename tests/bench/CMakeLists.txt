find_package(benchmark REQUIRED)
# Every bench_*.cpp here is one Google Benchmark program.
file(GLOB MCPC_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${MCPC_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE mcpc::mcpc benchmark::benchmark benchmark::benchmark_main
                        mcpc_warnings)
  target_compile_definitions(${name} PRIVATE MCPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
endforeach()
