// COCO keypoints and YOLO pose export of dataset labels: the per-sample annotation both
// formats are built from, the COCO file, and the YOLO label line and dataset YAML.
//
// One COCO category per marker kind (docs/datasets.md, "coco"), told apart by the labels:
// `identifier.tag.kind` for a fiducial tag, the checker without it.
//
// Checker (category 1, "identifier"): the 9 grid points g00..g22 of the 2x2 checker, row
// by row. The labels' `centre_px` is grid point g11 (the checker's centre) and is not a
// keypoint of its own, so that OKS counts the centre once.
// Tag (category 2 "apriltag", 3 "aruco"): the black border square's outer corners as the
// tag is printed, top-left, top-right, bottom-right, bottom-left (for both kinds, whatever
// each library's own order in `identifier.tag.corners_px`), then its centre `centre_px`,
// which is none of the corners.
// A point inside the image gets v = 2 (visible), or 1 (labelled, not visible) where the
// labels say geometry hides it (identifier.grid_occluded; a tag's corners
// identifier.tag.corners_occluded, its centre grid_occluded[4], the grid's centre); a point
// outside the image, or behind the camera, v = 0 with x = y = 0.
// Coordinates: COCO measures from the top-left corner of the top-left pixel, our labels
// from its centre (docs/frames.md), so x_coco = u + 0.5, y_coco = v + 0.5.
// Outline: the checker's plate (checker and frame), or the tag's black square, as a
// polygon of 16 vertices, 4 per side, so that lens distortion bends it as it bends the
// plate; clipped to the image. `area` is that polygon's area, `bbox` its extent. A sample
// whose identifier is not visible, or whose clipped outline is empty, is a negative: an
// image entry and no annotation. Image id = sample index, annotation id = sample index + 1.
// Formats: docs/datasets.md.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace lfsim::sim::dataset {

inline constexpr std::size_t kKeypoints = 9;     // the checker's
inline constexpr std::size_t kTagKeypoints = 5;  // a tag's: 4 corners and the centre

// What the leader shows, as the labels tell it.
enum class MarkerKind { checker, apriltag, aruco };

// identifier.tag.kind of the labels, or checker when they have no identifier.tag.
MarkerKind marker_kind(const nlohmann::json& labels);

// A kind's keypoints as COCO and YOLO describe them.
struct KeypointSchema {
  int category_id = 0;                           // COCO categories[].id: 1 checker, 2 apriltag, 3 aruco
  const char* name = "";                         // COCO category and YOLO class name
  std::vector<const char*> keypoints;            // names, in keypoint order
  std::vector<double> oks_sigmas;                // COCOeval's kpt_oks_sigmas, one per keypoint
  std::vector<std::array<int, 2>> skeleton;      // 1-based keypoint pairs (COCO)
  std::vector<int> flip_idx;                     // keypoint map of a horizontal image flip (YOLO)
};
const KeypointSchema& keypoint_schema(MarkerKind kind);

// Recommended OKS sigma per keypoint, g00..g22 (COCOeval's params.kpt_oks_sigmas): the
// per-axis spread of an image-based sub-pixel localiser around each label, over the
// object scale sqrt(area). Measured by `lfsim_eval_keypoint_sigmas` (docs/datasets.md,
// "OKS sigmas"); the corners are the least sharp, the centre the sharpest.
extern const std::array<double, kKeypoints> kKeypointOksSigmas;
// The same for a tag's corners and centre (one set for both tag kinds).
extern const std::array<double, kTagKeypoints> kTagKeypointOksSigmas;

// The checker's keypoint names, g00..g22.
const std::array<const char*, kKeypoints>& keypoint_names();

// One positive sample's annotation, in COCO's pixel convention (from the image's
// top-left corner).
struct IdentifierAnnotation {
  MarkerKind kind = MarkerKind::checker;
  std::vector<std::array<double, 3>> keypoints;          // x, y (px), v (0, 1, 2), keypoint_schema(kind) order
  int labelled = 0;                                      // keypoints with v > 0
  std::vector<std::array<double, 2>> outline;            // px, clockwise on the image, clipped to it
  double area = 0.0;                                     // px^2, of `outline`
  std::array<double, 4> bbox{};                          // px, x, y, w, h: `outline`'s extent
};

// The annotation of a sample's labels (validate_labels() holds), or nullopt for a
// negative: identifier not visible, grid (tag corners) behind the camera, or no outline
// in the image.
std::optional<IdentifierAnnotation> identifier_annotation(const nlohmann::json& labels);

// The COCO "categories" entry of a kind: its name, keypoint names, skeleton (checker: the
// grid lines; tag: the square's sides) and the recommended `kpt_oks_sigmas`.
nlohmann::json coco_category(MarkerKind kind = MarkerKind::checker);

// Builds the whole annotations file. `samples`: (file name relative to DIR/images, labels),
// in index order; labels must satisfy validate_labels(). `categories` holds the kinds of
// the samples' labels (negatives included), in category id order; the checker's alone
// when there is no sample.
nlohmann::json build_coco(const std::vector<std::pair<std::string, nlohmann::json>>& samples);

// The Ultralytics YOLO pose label file of one sample: one line "0 cx cy w h" then
// "x y v" per keypoint of its kind, every coordinate over the image's width or height (in
// [0, 1]); empty for a negative (a background image). Class 0: YOLO pose has one
// kpt_shape per dataset, so a yolo dataset holds one kind (yolo_kind()).
std::string yolo_label_text(const nlohmann::json& labels);

// The one kind of a yolo dataset's labels (the checker when there are none); throws
// std::runtime_error naming two samples of different kinds.
MarkerKind yolo_kind(const std::vector<std::pair<std::uint64_t, MarkerKind>>& kinds);

// DIR/dataset.yaml of the yolo format: train/val image folders (relative to the YAML's
// folder, which Ultralytics takes as the root when `path` is absent), kpt_shape,
// flip_idx and names, for the dataset's kind.
std::string yolo_dataset_yaml(MarkerKind kind = MarkerKind::checker);

}  // namespace lfsim::sim::dataset
