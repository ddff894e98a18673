# The photo corpus `lfsim detect-eval` scores the detectors on: dataset-randomised.yaml's
# draws with every identifier look (frame, inks, block aspect, matte or glossy) and leader
# body colour, Debian's wallpapers on the walls (half the samples) and the floor (a
# third), the camera's lens and ISP stages each on part of the time, red and green
# distractors, and about 10% negatives (5% out of view, 5% behind an occluder).
# The corpus of docs/vision-detection.md ("Scoring a dataset"), 1,200 images:
#   lfsim dataset scenes/dataset-photo-corpus.yaml --count 600 --image jpg --out DIR/render
#   lfsim dataset scenes/dataset-photo-corpus.yaml --count 600 --image jpg --source composite --out DIR/composite
#   lfsim detect-eval DIR/render DIR/composite
# Keys, units and ranges: docs/scenes.md ("dataset"); what is drawn: docs/datasets.md.
name: dataset-photo-corpus
seed: 11

world:
  size: [8, 8]
  walls: true
  floor: {pattern: tiles, colour: [0.55, 0.55, 0.52], tile_size_m: 0.3}

leader:
  start: {x: 0.0, y: 0.0, theta_deg: 90}
  identifier: {block_size_m: 0.04, centre_height_m: 0.15}

follower:
  start: {x: 0.0, y: -0.9, theta_deg: 90}
  camera: {height_m: 0.25, tilt_deg: 10}

camera:
  width: 640
  height: 480
  hfov_deg: 60

dataset:
  range_m: [0.3, 2.5]
  bearing_max_deg: 25
  yaw_max_deg: 35
  out_of_view_share: 0.05
  occluded_share: 0.05
  light_scale: [0.3, 3.0]
  colour_temperature_k: [3000, 8000]
  colour_cast:
    red: [0.85, 1.15]
    green: [0.85, 1.25]
    blue: [0.85, 1.15]
  camera_presets: [ideal, normal, green-cast, weak-light, bright-light]
  distractors:
    count: [0, 6]
    shapes: [box, sphere, plate]
    colours: [red, green, other]
    size_m: [0.03, 0.15]
    range_m: [0.3, 3.0]
    bearing_max_deg: 30
  floor:
    patterns: [tiles, carpet, wood, plain]
    albedo: [0.25, 0.75]
    tint: 0.1
    tile_size_m: [0.15, 0.6]
  identifier:
    frame_colours: [white, black, grey, none]
    inks: [primary, print]
    block_aspect: [0.5, 2.0]
    materials: [matte, glossy]
    specular: [0.1, 0.6]
  leader_colour:
    classes: [dark, grey, red, green, other]
  camera_stages:
    defocus: {share: 0.3, models: [disc, gaussian], radius_px: [0.3, 1.5], sigma_px: [0.3, 1.0]}
    lateral_ca: {share: 0.3, scale: [-0.002, 0.002]}
    sharpen: {share: 0.5, amount: [0.2, 1.0], sigma_px: [0.7, 1.5]}
    chroma_denoise: {share: 0.3, sigma_px: [1.0, 2.5]}
    yuv: {formats: [444, 422, 420], upsample: [nearest, bilinear]}
  backgrounds:
    photos: [system]
    walls_share: 0.5
    floor_share: 0.3
    texture_size_m: [1, 4]
