# Leader on a constant twist v = 0.3 m/s, omega = 0.5 rad/s: a circle of radius
# v / omega = 0.6 m about (-0.6, 0), one lap every 4 pi s. The follower stays parked.
name: arc
duration: 20
seed: 1
world: {size: [6, 6]}
leader: {start: {x: 0.0, y: 0.0, theta_deg: 90}}
follower: {start: {x: 0.0, y: -0.9, theta_deg: 90}}
leader_motion: {type: twist, v: 0.3, omega: 0.5}
controller: {type: parked}
