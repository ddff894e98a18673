# A scene for `lfsim dataset` with every domain-randomisation range declared: the leader
# across the visible workspace, 10% negatives out of view and 10% behind an occluding
# box, light level and colour, a colour cast that white balance does not remove, every
# camera preset, up to six red, green and other distractors, a random floor, every
# identifier look (frame, inks, block aspect, glossy or matte) and leader body colour.
#   lfsim dataset scenes/dataset-randomised.yaml --count 1000 --format webdataset --out DIR
# Keys, units and ranges: docs/scenes.md ("dataset"); what is drawn: docs/datasets.md.
name: dataset-randomised
seed: 7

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
  out_of_view_share: 0.1
  occluded_share: 0.1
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
    border_m: [0.004, 0.02]
  leader_colour:
    classes: [dark, grey, red, green, other]
  # Photographs on the walls and the floor, and the backgrounds of --source composite:
  # none here (photos: [system] with walls_share 0.5 puts Debian's wallpapers on half the
  # samples' walls; composite uses system when photos is empty).
  backgrounds:
    photos: []
    walls_share: 0
    floor_share: 0
    texture_size_m: [1, 4]
