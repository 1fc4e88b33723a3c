mcpc_add_gtest(test_common SOURCES test_alloc_counter.cpp test_status_names.cpp
               test_deprecated_names.cpp)
