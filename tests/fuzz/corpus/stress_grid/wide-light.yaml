quick: true
illuminations: [0.02, 0.05, 0.1, 1, 10, 20]
detectors: [paper, refined]
