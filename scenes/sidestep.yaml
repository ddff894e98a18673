# The leader leaves the follower's view and is re-acquired. It drives ahead for 3 s,
# turns left on the spot by about 95 degrees (its identifier turns edge-on and is lost
# inside the view), drives 1.2 m to the left, turns back to about 47 degrees and waits
# there, far outside the 60-degree field of view, then drives on at 12 s. The follower
# coasts on its prediction, then searches to the left (the identifier swung right as
# the leader turned left: docs/control.md), re-acquires it and follows.
name: sidestep
duration: 25
seed: 1
world: {size: [8, 8]}
leader: {start: {x: -2.6, y: -1.0, theta_deg: 0}}
follower: {start: {x: -3.5, y: -1.0, theta_deg: 0}}
leader_motion: {type: operator, operator_file: sidestep-run.csv, operator_interp: hold}
controller: {type: follow, desired_range_m: 0.6}
