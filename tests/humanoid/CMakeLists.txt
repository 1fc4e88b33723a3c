# Full-body closed loop on the humanoid in MuJoCo (mcpc::sim::run_humanoid). Built only with
# MuJoCo.
if(TARGET mcpc_mujoco)
  mcpc_add_gtest(test_humanoid SOURCES test_humanoid.cpp test_atlas.cpp LIBS mcpc::mujoco)
endif()
