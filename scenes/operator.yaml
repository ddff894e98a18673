# Replays an operator's joystick recording (operator-run.csv beside this file, 10 Hz,
# linear interpolation), as in the paper's operator-driven following run.
name: operator
duration: 42
seed: 1
world: {size: [8, 8]}
leader: {start: {x: 1.5, y: -2.0, theta_deg: 90}}
follower: {start: {x: 1.5, y: -2.9, theta_deg: 90}}
leader_motion: {type: operator, operator_file: operator-run.csv, operator_interp: linear}
controller: {type: follow, desired_range_m: 0.6}
