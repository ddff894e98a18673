# lfsim identifier keypoints, Ultralytics YOLO pose format (docs/datasets.md, "yolo").
# No `path`: the folder of this file is the dataset root. train and val are the
# same images; split them (e.g. by index) for a held-out set. Keypoints, in order:
# g00 g01 g02 g10 g11 g12 g20 g21 g22 (the checker's 3x3 grid, row by row).
train: images
val: images
kpt_shape: [9, 3]
flip_idx: [2, 1, 0, 5, 4, 3, 8, 7, 6]
names:
  0: identifier
