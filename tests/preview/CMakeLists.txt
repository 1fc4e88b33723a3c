mcpc_add_gtest(test_preview SOURCES test_preview_controller.cpp test_centroidal_planner.cpp
               test_reference_ring.cpp)
