# Leader drives one figure-eight (two 0.8 m lobes at 0.25 m/s, period
# 4 pi 0.8 / 0.25 = 40.2 s); the follower follows. Lobes of 0.8 m clear a follower
# parked 0.6 m behind the start (lfsim sim).
name: figure-eight
duration: 42
seed: 1
world: {size: [8, 8]}
leader: {start: {x: 0.0, y: 0.0, theta_deg: 90}}
follower: {start: {x: 0.0, y: -0.9, theta_deg: 90}}
leader_motion: {type: figure-eight, v: 0.25, radius_m: 0.8, start_delay_s: 1.0}
controller: {type: follow, desired_range_m: 0.6}
