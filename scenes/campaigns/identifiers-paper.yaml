# The checker seen by the paper's own detector (Algorithm 1) in the closed loop, beside
# identifiers.yaml's runs (docs/fiducials.md, "Closed loop on the shipped scenes"): every
# shipped following scene, at each scene's own length and 640x480, default criteria.
name: identifiers-paper
scenes: [../straight.yaml, ../s-curve.yaml, ../figure-eight.yaml, ../stop-and-go.yaml,
         ../corridor.yaml, ../operator.yaml, ../sidestep.yaml, default]
presets: [normal]
seeds: [1]
detector: paper
