mcpc_add_gtest(test_mpc SOURCES test_centroidal_mpc.cpp test_mpc_reference.cpp
                          test_mpc_planner_playback.cpp)
