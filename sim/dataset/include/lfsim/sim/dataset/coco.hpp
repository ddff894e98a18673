// COCO keypoints and YOLO pose export of dataset labels: the per-sample annotation both
// formats are built from, the COCO file, and the YOLO label line and dataset YAML.
//
// Keypoints: the 9 grid points g00..g22 of the 2x2 checker, row by row. The labels'
// `centre_px` is grid point g11 (the checker's centre) and is not a keypoint of its own,
// so that OKS counts the centre once. A point inside the image gets v = 2 (visible), or 1
// (labelled, not visible) where the labels' identifier.grid_occluded says geometry hides
// it; a point outside the image, or behind the camera, v = 0 with x = y = 0.
// Coordinates: COCO measures from the top-left corner of the top-left pixel, our labels
// from its centre (docs/frames.md), so x_coco = u + 0.5, y_coco = v + 0.5.
// Outline: the plate (checker and frame) as a polygon of 16 vertices, 4 per side, so that
// lens distortion bends it as it bends the plate; clipped to the image. `area` is that
// polygon's area, `bbox` its extent. A sample whose identifier is not visible, or whose
// clipped outline is empty, is a negative: an image entry and no annotation. Image id =
// sample index, annotation id = sample index + 1. Formats: docs/datasets.md.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace lfsim::sim::dataset {

inline constexpr std::size_t kKeypoints = 9;

// Recommended OKS sigma per keypoint, g00..g22 (COCOeval's params.kpt_oks_sigmas): the
// per-axis spread of an image-based sub-pixel localiser around each label, over the
// object scale sqrt(area). Measured by `lfsim_eval_keypoint_sigmas` (docs/datasets.md,
// "OKS sigmas"); the corners are the least sharp, the centre the sharpest.
extern const std::array<double, kKeypoints> kKeypointOksSigmas;

// The keypoint names, g00..g22.
const std::array<const char*, kKeypoints>& keypoint_names();

// One positive sample's annotation, in COCO's pixel convention (from the image's
// top-left corner).
struct IdentifierAnnotation {
  std::array<std::array<double, 3>, kKeypoints> keypoints{};  // x, y (px), v (0, 1, 2)
  int labelled = 0;                                      // keypoints with v > 0
  std::vector<std::array<double, 2>> outline;            // px, clockwise on the image, clipped to it
  double area = 0.0;                                     // px^2, of `outline`
  std::array<double, 4> bbox{};                          // px, x, y, w, h: `outline`'s extent
};

// The annotation of a sample's labels (validate_labels() holds), or nullopt for a
// negative: identifier not visible, grid behind the camera, or no outline in the image.
std::optional<IdentifierAnnotation> identifier_annotation(const nlohmann::json& labels);

// The COCO "categories" entry: "identifier" with keypoint names, the grid-line skeleton
// and the recommended `kpt_oks_sigmas`.
nlohmann::json coco_category();

// Builds the whole annotations file. `samples`: (file name relative to DIR/images, labels),
// in index order; labels must satisfy validate_labels().
nlohmann::json build_coco(const std::vector<std::pair<std::string, nlohmann::json>>& samples);

// The Ultralytics YOLO pose label file of one sample: one line "0 cx cy w h" then
// "x y v" per keypoint, every coordinate over the image's width or height (in [0, 1]);
// empty for a negative (a background image).
std::string yolo_label_text(const nlohmann::json& labels);

// DIR/dataset.yaml of the yolo format: train/val image folders (relative to the YAML's
// folder, which Ultralytics takes as the root when `path` is absent), kpt_shape,
// flip_idx and names.
std::string yolo_dataset_yaml();

}  // namespace lfsim::sim::dataset
