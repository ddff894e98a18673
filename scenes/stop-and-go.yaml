# Leader drives straight at 0.3 m/s for 3 s, stops for 2 s, and again; the follower
# must brake without closing the gap.
name: stop-and-go
duration: 25
seed: 1
world: {size: [4, 14]}
leader: {start: {x: 0.0, y: -5.5, theta_deg: 90}}
follower: {start: {x: 0.0, y: -6.4, theta_deg: 90}}
leader_motion: {type: stop-and-go, v: 0.3, go_s: 3.0, stop_s: 2.0, start_delay_s: 1.0}
controller: {type: follow, desired_range_m: 0.6}
