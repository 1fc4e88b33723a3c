# The survived-push map of walk_flat (docs/sweeps.md): 16 directions x 12 push speeds, the push
# at 3.5 s (single support, right foot swinging: scripts/push_study.py's), stabilizer on.
#   build/tools/mcpc-sweep examples/sweeps/push_walk_flat.yaml --out out/push_walk_flat.csv
#   build/tools/mcpc-sweep plot out/push_walk_flat.csv out/push_walk_flat.png
name: push_walk_flat
motions: [../motions/walk_flat.yaml]
axes:
  push_direction_deg: {linspace: [0, 337.5, 16]}
  push_speed: {linspace: [0.05, 0.6, 12]}
fixed:
  push_time: 3.5
metrics: [outcome, survived, fell, fall_reason, max_tilt_deg, final_com_error, max_com_error,
          max_estimate_error, zmp_rms_error, zmp_undefined_cycles, not_ok, holding, sim_time]
