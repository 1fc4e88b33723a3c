# The survived-push maps of walk_flat on the two robots from Debian's dart-doc (docs/sweeps.md,
# docs/robots.md): 8 directions x 10 push speeds, the push at 3.5 s (single support, right foot
# swinging), stabilizer on and off.
#   build/tools/mcpc-sweep examples/sweeps/push_walk_flat_robots.yaml --out out/push_robots.csv
#   build/tools/mcpc-sweep plot out/push_robots.csv out/push_robots.png
name: push_walk_flat_robots
robots: [../robots/atlas_v3.yaml, ../robots/drc_hubo.yaml]
motions: [../motions/walk_flat.yaml]
axes:
  push_direction_deg: {linspace: [0, 315, 8]}
  push_speed: {linspace: [0.05, 0.5, 10]}
  stabilizer: [true, false]
fixed:
  push_time: 3.5
metrics: [outcome, survived, fell, fall_reason, max_tilt_deg, final_com_error, max_com_error,
          max_estimate_error, not_ok, holding, sim_time]
