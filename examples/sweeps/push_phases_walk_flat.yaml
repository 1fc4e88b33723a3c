# The survived-push map of walk_flat by gait phase (docs/sweeps.md): 8 directions x 6 push speeds
# x 4 push times in one gait cycle: mid right swing (3.5 s), double support (4.1 s), mid left
# swing (4.65 s), double support (5.2 s); stabilizer on.
name: push_phases_walk_flat
motions: [../motions/walk_flat.yaml]
axes:
  push_time: [3.5, 4.1, 4.65, 5.2]
  push_direction_deg: {linspace: [0, 315, 8]}
  push_speed: {linspace: [0.1, 0.6, 6]}
metrics: [outcome, survived, fell, fall_reason, max_tilt_deg, final_com_error, max_com_error,
          max_estimate_error, not_ok, holding, sim_time]
