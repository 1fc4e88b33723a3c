# Gain tuning for the mcpc humanoid (docs/sweeps.md, "The humanoid's feedback gains against
# pushes"): the linear centroidal feedback gains K_PL, K_DL of eq. (11) (Table III: 2000 N/m,
# 666 N s/m), for the best worst run over walk_flat pushed at 3.5 s (right foot swinging) just
# beyond today's survived push in its weakest directions (0.40 m/s left and right: the map's
# 0.35 at 90 and 270 deg; 0.45 forward: 0.41) and two unpushed paper motions, so that a gain
# bought against pushes is not paid for on the stairs.
#   build/tools/mcpc-sweep tune examples/sweeps/tune_humanoid_push.yaml --out out/tune_humanoid.csv
name: tune_humanoid_push
robot: ../robots/mcpc_humanoid.yaml
runs:
  - {motion: ../motions/walk_flat.yaml, push_time: 3.5, push_speed: 0.40, push_direction_deg: 90}
  - {motion: ../motions/walk_flat.yaml, push_time: 3.5, push_speed: 0.40, push_direction_deg: 270}
  - {motion: ../motions/walk_flat.yaml, push_time: 3.5, push_speed: 0.45, push_direction_deg: 0}
  - {motion: ../motions/walk_stairs.yaml}
  - {motion: ../motions/handrail_stairs.yaml}
search:
  kp_lin: {gain: controller.feedback_kp, elements: [0, 1, 2], range: [200, 20000]}
  kd_lin: {gain: controller.feedback_kd, elements: [0, 1, 2], range: [66, 6660]}
step: 3
min_step: 1.2
budget: 60
