mcpc_add_gtest(test_controller SOURCES test_controller.cpp test_controller_paths.cpp
               test_closed_loop.cpp test_integration_loop.cpp test_whole_body_controller.cpp
               test_params.cpp test_params_format.cpp)
