# The survived push against the linear centroidal feedback gains of eq. (11) (docs/sweeps.md,
# "The humanoid's feedback gains against pushes"): walk_flat pushed at 3.5 s (right foot
# swinging) forward and in the two weakest directions of the push map (left and right),
# 0.30-0.50 m/s in 2 cm/s steps, for K_PL x K_DL around Table III's 2000 N/m, 666 N s/m.
#   build/tools/mcpc-sweep examples/sweeps/push_gains_walk_flat.yaml --out out/push_gains.csv
name: push_gains_walk_flat
motions: [../motions/walk_flat.yaml]
axes:
  controller.feedback_kp: [[666.7, 666.7, 666.7, 0, 0, 0], [2000, 2000, 2000, 0, 0, 0],
                           [6000, 6000, 6000, 0, 0, 0], [18000, 18000, 18000, 0, 0, 0]]
  controller.feedback_kd: [[222, 222, 222, 0, 0, 0], [666, 666, 666, 0, 0, 0],
                           [1998, 1998, 1998, 0, 0, 0]]
  push_direction_deg: [0, 90, 270]
  push_speed: {linspace: [0.30, 0.50, 11]}
fixed:
  push_time: 3.5
metrics: [outcome, survived, fell, fall_reason, max_tilt_deg, final_com_error, max_com_error,
          not_ok, sim_time]
