# The survived-push map of walk_flat at scale (docs/sweeps.md, "A sweep of 2,048 runs"): 16
# directions x 16 push speeds 0.05-0.8 m/s x 4 push times in one gait cycle (3.5 s mid right swing,
# 4.1 s double support, 4.65 s mid left swing, 5.2 s double support) x stabilizer on / off.
#   build/tools/mcpc-sweep examples/sweeps/push_2048_walk_flat.yaml --out out/push_2048.csv
#   build/tools/mcpc-sweep plot out/push_2048.csv out/push_2048.png --panels stabilizer
name: push_2048_walk_flat
motions: [../motions/walk_flat.yaml]
axes:
  stabilizer: [true, false]
  push_time: [3.5, 4.1, 4.65, 5.2]
  push_direction_deg: {linspace: [0, 337.5, 16]}
  push_speed: {linspace: [0.05, 0.8, 16]}
metrics: [outcome, survived, fell, fall_reason, max_tilt_deg, final_com_error, max_com_error,
          max_estimate_error, not_ok, holding, sim_time]
