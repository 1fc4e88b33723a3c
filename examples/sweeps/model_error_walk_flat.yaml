# Success against model error (docs/sweeps.md): walk_flat with the controller's mass off by
# -50 % to +50 %, sensor noise with three seeds, damping control on and off, each run pushed
# forward by 0.3 m/s at 3.5 s (single support).
#   mcpc-sweep plot TABLE.csv OUT.png --against mass_error --by damping
name: model_error_walk_flat
motions: [../motions/walk_flat.yaml]
axes:
  mass_error: {linspace: [-0.5, 0.5, 11]}
  noise_seed: [1, 2, 3]
  damping: [true, false]
fixed:
  push_time: 3.5
  push_speed: 0.3
  push_direction_deg: 0
metrics: [outcome, survived, fell, fall_reason, max_tilt_deg, final_com_error, max_com_error,
          max_estimate_error, not_ok, holding, sim_time]
