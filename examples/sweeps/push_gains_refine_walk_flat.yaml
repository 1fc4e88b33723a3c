# The weakest directions of push_gains_walk_flat.yaml (left and right, the push at 3.5 s) at
# 1 cm/s for Table III's K_PL = 2000 N/m and for 6000 N/m (K_DL 666 N s/m both), docs/sweeps.md.
name: push_gains_refine_walk_flat
motions: [../motions/walk_flat.yaml]
axes:
  controller.feedback_kp: [[2000, 2000, 2000, 0, 0, 0], [6000, 6000, 6000, 0, 0, 0]]
  push_direction_deg: [90, 270]
  push_speed: {linspace: [0.33, 0.43, 11]}
fixed:
  push_time: 3.5
metrics: [outcome, survived, fell, fall_reason, max_tilt_deg, final_com_error, max_com_error,
          not_ok, sim_time]
