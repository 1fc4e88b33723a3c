mcpc_add_gtest(test_hal SOURCES test_hal.cpp)
