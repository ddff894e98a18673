# A 2 m wide corridor with obstacles on alternate sides; the leader weaves between
# them on waypoints and the follower follows.
name: corridor
duration: 35
seed: 1
world:
  size: [2.0, 10.0]
  walls: true
  wall: {pattern: plain, colour: [0.8, 0.8, 0.75]}
  obstacles:
    - {shape: polyline, points: [[-1.0, -3.5], [-0.6, -3.2], [-1.0, -2.9]], height: 0.3}
    - {shape: box, pose: {x: 0.7, y: -1.5, theta_deg: 0}, size: [0.6, 0.3], height: 0.4}
    - {shape: box, pose: {x: -0.7, y: 1.0, theta_deg: 15}, size: [0.6, 0.3], height: 0.4}
    - {shape: circle, pose: {x: 0.75, y: 3.0}, radius: 0.2, height: 0.5, colour: [0.3, 0.3, 0.6]}
leader: {start: {x: 0.0, y: -3.8, theta_deg: 90}}
follower: {start: {x: 0.0, y: -4.7, theta_deg: 90}}
leader_motion:
  type: waypoints
  start_delay_s: 1.0
  lookahead_m: 0.4
  waypoints:
    - {x: -0.1, y: -2.8, speed: 0.25}
    - {x: -0.3, y: -1.5, speed: 0.25}
    - {x: 0.0, y: 0.0, speed: 0.25}
    - {x: 0.3, y: 1.0, speed: 0.25}
    - {x: 0.0, y: 2.0, speed: 0.25}
    - {x: -0.25, y: 3.0, speed: 0.25}
    - {x: 0.0, y: 4.2, speed: 0.25}
controller: {type: follow, desired_range_m: 0.6}
