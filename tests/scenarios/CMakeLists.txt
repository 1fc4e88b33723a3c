mcpc_add_gtest(test_scenarios SOURCES test_scenarios.cpp)
