detectors: [paper, {refined: 1}]
