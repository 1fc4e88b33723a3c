mcpc_add_gtest(test_sim SOURCES test_centroidal_plant.cpp test_centroidal_plant_robot.cpp
               test_closed_loop.cpp test_motion_input.cpp test_sensor_noise.cpp
               test_child_process.cpp)
