mcpc_add_gtest(test_mpc SOURCES test_centroidal_mpc.cpp)
