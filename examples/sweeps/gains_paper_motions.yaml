# The linear feedback gains K_PL, K_DL of eq. (11) at Table III's 2000 N/m, 666 N s/m and at 3x
# each (the best worst-direction pushes of push_gains_walk_flat.yaml, docs/sweeps.md) on every
# paper motion that runs with Table III's feedback (the ladder has its own preset), unpushed:
# does a gain bought against pushes cost a motion?
name: gains_paper_motions
motions: [../motions/walk_flat.yaml, ../motions/walk_ramp.yaml, ../motions/walk_stairs.yaml,
          ../motions/handrail_stairs.yaml, ../motions/moving_floors.yaml,
          ../motions/scaffold_wall.yaml, ../motions/hands_support_swing.yaml]
axes:
  controller.feedback_kp: [[2000, 2000, 2000, 0, 0, 0], [6000, 6000, 6000, 0, 0, 0]]
  controller.feedback_kd: [[666, 666, 666, 0, 0, 0], [1998, 1998, 1998, 0, 0, 0]]
metrics: [outcome, survived, fell, fall_reason, max_tilt_deg, final_com_error, max_com_error,
          not_ok, sim_time]
