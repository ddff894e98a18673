# A campaign for users (docs/campaigns.md, "Shipped campaigns"): every shipped following
# scene at its own duration and 640x480 (the scenes' own camera), every camera preset, 10
# seeds, the desired range swept, and four draws of the controller's speed limit and
# the camera's tilt: 9 x 5 x 3 x 4 x 10 = 5400 runs. Not run in CI: 5 to 6 hours of CPU
# (2.9-4.7 s a run); shard it (--shard K/N, then campaign-merge; docs/campaigns.md).
name: full
scenes: [../straight.yaml, ../arc.yaml, ../s-curve.yaml, ../figure-eight.yaml, ../stop-and-go.yaml,
         ../corridor.yaml, ../operator.yaml, ../sidestep.yaml, default]
presets: [ideal, normal, green-cast, weak-light, bright-light]
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
grid:
  controller.desired_range_m: [0.5, 0.6, 0.8]
draws:
  count: 4
  seed: 1
  uniform: {controller.max_v: [0.35, 0.6]}
  integer: {follower.camera.tilt_deg: [6, 14]}
criteria:
  max_follow_range_rmse_m: 0.15
  min_detection_rate: 0.95
  max_position_rmse_m: 0.05
  max_collisions: 0
  allow_leader_lost: false
scene_criteria:
  # The follower is parked while the leader circles: only the measurement is judged
  # (scenes/campaigns/ci.yaml says why).
  arc: {max_follow_range_rmse_m: 100, min_detection_rate: 0, allow_leader_lost: true}
  # The search after the sharp turn is part of the run (Follow.LeaderLeavesTheViewAndIsReacquired).
  sidestep: {max_follow_range_rmse_m: 0.2}
