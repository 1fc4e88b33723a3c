# Gain tuning for DRC-HUBO (docs/sweeps.md, "Gain tuning"): its feet's rotational contact damping
# K_d, from the gain rule's 41.9 N m s/rad (Table II's 100 x 43.985 / 105), for the best worst run
# over walk_flat under sensor noise (seeds 1, 2) and walk_ramp.
#   build/tools/mcpc-sweep tune examples/sweeps/tune_drc_hubo.yaml --out out/tune_drc_hubo.csv
name: tune_drc_hubo
robot: ../robots/drc_hubo.yaml
runs:
  - {motion: ../motions/walk_flat.yaml, noise_seed: 1}
  - {motion: ../motions/walk_flat.yaml, noise_seed: 2}
  - {motion: ../motions/walk_ramp.yaml}
search:
  foot_kd_rot: {gain: damping.foot_contact_kd, elements: [3, 4, 5], range: [20, 2000], start: 41.9}
step: 3          # the first step: x3 and /3; then its square root when a pass moves nothing
min_step: 1.15   # stop below this factor
budget: 36       # runs: 12 candidates of 3
