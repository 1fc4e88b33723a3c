# Full-body closed loop on the humanoid in MuJoCo (mcpc::sim::run_humanoid). Built only with
# MuJoCo.
if(TARGET mcpc_mujoco)
  mcpc_add_gtest(test_humanoid SOURCES test_humanoid.cpp test_atlas.cpp test_replay.cpp test_own_robot.cpp LIBS mcpc::mujoco)
  # Turned, moved, retimed and renamed motions (issue 28): one test per motion, 3 full-body runs
  # each, about 10 s each on an idle core; independent, so ctest -j runs them side by side
  # (ctest -L invariance to run them alone).
  mcpc_add_gtest(test_humanoid_invariance SOURCES test_invariance.cpp LIBS mcpc::mujoco
                 LABELS "invariance;full_body")
  # The constrained MPC in place of the preview planner (Sec. V-G, docs/mpc.md): walk_flat's
  # first seconds in closed loop, about 5 s.
  mcpc_add_gtest(test_humanoid_mpc SOURCES test_mpc_planner.cpp LIBS mcpc::mujoco
                 LABELS "full_body")
  # The per-robot tables (README "Your own robot", docs/robots.md): Atlas v3 and DRC-HUBO on the
  # paper's eight full-body motions, one test per row (1-4 s each).
  mcpc_add_gtest(test_robot_tables SOURCES test_robot_tables.cpp LIBS mcpc::mujoco
                 LABELS "full_body")
  # The whole-body worst case per full-body motion (issue 31): IK work counted per cycle, one
  # test per motion (about 2-5 s each).
  mcpc_add_gtest(test_humanoid_worst_case SOURCES test_worst_case.cpp LIBS mcpc::mujoco
                 LABELS "full_body")
endif()
