// COCO keypoints export of dataset labels (https://cocodataset.org/#format-data).
//
// Coordinates: COCO measures from the top-left corner of the top-left pixel, our labels
// from its centre (docs/frames.md), so x_coco = u + 0.5, y_coco = v + 0.5.
// Keypoints: the identifier centre, then the 9 grid points g00..g22 row by row. A point
// inside the image gets v = 2 (visible), or 1 (labelled, not visible) where the labels'
// optional identifier.grid_occluded says it is hidden; a point outside the image v = 0
// with x = y = 0. bbox: the grid points' extent, clipped to the image. A sample whose
// identifier is not visible (or whose clipped box is empty) is a negative: an image entry
// and no annotation. Image id = sample index, annotation id = sample index + 1.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace lfsim::sim::dataset {

// The COCO "categories" entry: "identifier" with keypoint names and grid-line skeleton.
nlohmann::json coco_category();

// Builds the whole annotations file. `samples`: (file name relative to DIR/images, labels),
// in index order; labels must satisfy validate_labels().
nlohmann::json build_coco(const std::vector<std::pair<std::string, nlohmann::json>>& samples);

}  // namespace lfsim::sim::dataset
