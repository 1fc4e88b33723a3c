mcpc_add_gtest(test_stabilizer SOURCES test_centroidal_feedback.cpp test_dcm_gains.cpp
               test_damping_control.cpp)
