# The built-in default scene (compiled into lfsim; `lfsim sim` and `lfsim run` with no
# scene use it). One figure-eight of the leader (0.8 m lobes at 0.3 m/s, period
# 33.5 s), the follower under the `follow` controller, a lighting change part-way
# (the light drops to 40% from 10 s and comes back from 16 s) and a green cast from 20 s
# (white balance locks to gains that under-correct the green-heavy sensor, as the
# `green-cast` preset does). Schema: docs/scenes.md.
name: default
duration: 35
seed: 1

world:
  size: [8, 8]
  walls: true
  floor: {pattern: tiles, colour: [0.55, 0.55, 0.52], tile_size_m: 0.3}

leader:
  start: {x: 0.0, y: 0.0, theta_deg: 90}
  identifier: {block_size_m: 0.04, centre_height_m: 0.15}

follower:
  # Front edge 0.6 m behind the identifier.
  start: {x: 0.0, y: -0.9, theta_deg: 90}
  camera: {height_m: 0.25, tilt_deg: 10}

leader_motion:
  type: figure-eight
  v: 0.3
  radius_m: 0.8
  start_delay_s: 1.0

controller:
  type: follow
  desired_range_m: 0.6

camera:
  width: 640
  height: 480
  hfov_deg: 60
  rate_hz: 30

cmos:
  preset: normal
  schedule:
    - {t: 20, ramp_s: 1.5, white_balance_gains: [1.15, 1.0, 1.35]}

lighting:
  schedule:
    - {t: 10, scale: 0.4, ramp_s: 2}
    - {t: 16, scale: 1.0, ramp_s: 2}
