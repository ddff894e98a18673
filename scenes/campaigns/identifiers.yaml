# The identifier kinds side by side in the closed loop (docs/fiducials.md, "Closed loop on
# the shipped scenes"): every shipped following scene with the checker, an AprilTag and an
# ArUco marker on the leader, each seen by its own detector (refined, apriltag, aruco), at
# each scene's own length and 640x480. identifiers-paper.yaml runs the checker with the
# paper's detector. The criteria are the default ones; the report says who misses them.
name: identifiers
scenes: [../straight.yaml, ../s-curve.yaml, ../figure-eight.yaml, ../stop-and-go.yaml,
         ../corridor.yaml, ../operator.yaml, ../sidestep.yaml, default]
presets: [normal]
seeds: [1]
detector: scene
grid:
  leader.identifier.kind: [checker, apriltag, aruco]
