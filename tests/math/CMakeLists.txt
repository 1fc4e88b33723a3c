mcpc_add_gtest(test_math SOURCES test_so3.cpp test_dare.cpp test_small_dense.cpp test_lti.cpp test_sincos.cpp)
# test_dare.cpp instantiates the Riccati solver for a 4 x 2 system: gcc 12 spends minutes of CPU
# on Eigen's vectorized fixed-size 4 x 4 code (solve_dare<4, 2> alone: 85 s at -O0, the whole
# file 370 s at -O0 and over 530 s at -O3, measured on this machine), the slowest file of CI's
# build. -O1 saves the optimizer's share and computes the same IEEE results (no value-changing
# optimizations at either level), so the accuracy it asserts is the solver's, not the flags'.
set_source_files_properties(test_dare.cpp PROPERTIES COMPILE_OPTIONS "-O1")
