# The spec tools/eval/campaign_throughput.sh times (docs/performance.md, "Campaigns"):
# 4 scenes x 2 presets x 2 seeds, 10 s each at 320x240.
name: throughput
scenes: [../../scenes/straight.yaml, ../../scenes/s-curve.yaml, ../../scenes/corridor.yaml, default]
presets: [normal, weak-light]
seeds: [1, 2]
duration: 10
set: {camera.width: 320, camera.height: 240}
