mcpc_add_gtest(test_math SOURCES test_so3.cpp test_dare.cpp test_lti.cpp)
# test_dare.cpp instantiates the Riccati solver and a long double residual for several fixed
# sizes; gcc -O3 spends over 6 CPU minutes on it (the slowest file of the build, on CI's
# critical path). -O1 compiles it in seconds and computes the same IEEE results (no value-changing
# optimizations at either level), so the accuracy it asserts is the solver's, not the flags'.
set_source_files_properties(test_dare.cpp PROPERTIES COMPILE_OPTIONS "-O1")
