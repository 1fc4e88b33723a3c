# The bisection study of docs/results.md (walk_flat pushed at 3.5 s, forward, left, backward;
# stabilizer on) as a sweep at its 1 cm/s resolution, across the brackets the 2,048-run map
# (push_2048_walk_flat.yaml, 5 cm/s) leaves: 0.36-0.60 m/s in 1 cm/s steps.
name: push_refine_walk_flat
motions: [../motions/walk_flat.yaml]
axes:
  push_direction_deg: [0, 90, 180]
  push_speed: {linspace: [0.36, 0.60, 25]}
fixed:
  push_time: 3.5
metrics: [outcome, survived, fell, fall_reason, max_tilt_deg, final_com_error, max_com_error,
          max_estimate_error, not_ok, holding, sim_time]
