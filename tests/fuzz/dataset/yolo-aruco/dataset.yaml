# lfsim identifier keypoints, Ultralytics YOLO pose format (docs/datasets.md, "yolo").
# No `path`: the folder of this file is the dataset root. train and val are the
# same images; split them (e.g. by index) for a held-out set. Keypoints, in order:
# top_left top_right bottom_right bottom_left centre (the tag's black square as printed, then its centre).
train: images
val: images
kpt_shape: [5, 3]
flip_idx: [1, 0, 3, 2, 4]
names:
  0: aruco
