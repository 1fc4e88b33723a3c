mcpc_add_gtest(test_math SOURCES test_so3.cpp test_dare.cpp test_small_dense.cpp test_small3.cpp test_lti.cpp
               test_sincos.cpp
               test_stats.cpp)
# test_dare.cpp instantiates the Riccati solver at three sizes (2 x 1, 3 x 1, 4 x 2) and the
# long-double residuals of its checks. While the solver's checks were Eigen's fixed-size solvers,
# gcc 12 spent minutes of CPU on it (the whole file 370 s at -O0, over 530 s at -O3; 241 s and 3.5
# GB at -O1 on a loaded machine), the slowest file of CI's build; with the checks on plain arrays
# (math/detail/small_dense.hpp) it takes 32 s and 1.25 GB at -O1 there. -O1 saves the optimizer's
# share and computes the same IEEE results (no value-changing optimizations at either level), so
# the accuracy it asserts is the solver's, not the flags'.
set_source_files_properties(test_dare.cpp PROPERTIES COMPILE_OPTIONS "-O1")
