# Leader drives straight ahead at 0.3 m/s; the follower follows.
name: straight
duration: 20
seed: 1
world: {size: [4, 12]}
leader: {start: {x: 0.0, y: -4.0, theta_deg: 90}}
follower: {start: {x: 0.0, y: -4.9, theta_deg: 90}}
leader_motion: {type: straight, v: 0.3, start_delay_s: 1.0}
controller: {type: follow, desired_range_m: 0.6}
