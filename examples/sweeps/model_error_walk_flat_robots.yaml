# Success against model error on the two robots from Debian's dart-doc (docs/sweeps.md): walk_flat
# with the controller's mass off by -30 % to +30 %, sensor noise with two seeds, stabilizer on and
# off, each run pushed forward by 0.2 m/s at 3.5 s (single support).
#   mcpc-sweep plot TABLE.csv OUT.png --against mass_error --by robot,stabilizer
name: model_error_walk_flat_robots
robots: [../robots/atlas_v3.yaml, ../robots/drc_hubo.yaml]
motions: [../motions/walk_flat.yaml]
axes:
  mass_error: {linspace: [-0.3, 0.3, 7]}
  noise_seed: [1, 2]
  stabilizer: [true, false]
fixed:
  push_time: 3.5
  push_speed: 0.2
  push_direction_deg: 0
metrics: [outcome, survived, fell, fall_reason, max_tilt_deg, final_com_error, max_com_error,
          max_estimate_error, not_ok, holding, sim_time]
