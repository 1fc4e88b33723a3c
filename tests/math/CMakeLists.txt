mcpc_add_gtest(test_math SOURCES test_so3.cpp test_dare.cpp test_lti.cpp)
