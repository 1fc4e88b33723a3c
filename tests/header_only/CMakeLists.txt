# The core as mcpc::core gives it: header-only (no MCPC_SEPARATE_COMPILATION), two
# translation units including every core header, linked into one program (a definition that is
# not inline, or two impl headers defining one helper, fails to compile or link here).
add_executable(test_header_only test_header_only.cpp planner_tu.cpp)
target_link_libraries(test_header_only PRIVATE mcpc::core GTest::gtest GTest::gtest_main
                      mcpc_warnings)
gtest_discover_tests(test_header_only DISCOVERY_TIMEOUT 120)
