# Leader follows an S of waypoints (pure pursuit) at 0.3 m/s; the follower follows.
name: s-curve
duration: 30
seed: 1
world: {size: [6, 10]}
leader: {start: {x: 0.0, y: -3.0, theta_deg: 90}}
follower: {start: {x: 0.0, y: -3.9, theta_deg: 90}}
leader_motion:
  type: waypoints
  start_delay_s: 1.0
  lookahead_m: 0.4
  waypoints:
    - {x: 0.0, y: -2.4, speed: 0.3}
    - {x: 0.5, y: -1.7, speed: 0.3}
    - {x: 0.6, y: -1.0, speed: 0.3}
    - {x: 0.0, y: -0.2, speed: 0.3}
    - {x: -0.6, y: 0.6, speed: 0.3}
    - {x: -0.5, y: 1.4, speed: 0.3}
    - {x: 0.0, y: 2.2, speed: 0.3}
    - {x: 0.0, y: 3.2, speed: 0.3}
controller: {type: follow, desired_range_m: 0.6}
