mcpc_add_gtest(test_motion SOURCES test_contact_sequence.cpp test_swing_trajectory.cpp
               test_reference_rules.cpp test_motion_file.cpp)
