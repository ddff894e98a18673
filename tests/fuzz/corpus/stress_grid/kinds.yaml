kinds: [checker, apriltag, aruco]
detectors: [refined, apriltag, aruco]
samples: 2
negatives: 1
