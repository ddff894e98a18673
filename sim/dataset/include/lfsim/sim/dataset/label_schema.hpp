// The schema every dataset sample's labels must satisfy (documented in docs/datasets.md).
// Written once, here; the writers rely on it (COCO export) and `lfsim dataset-check`
// validates against it. Extra keys are allowed: the schema names what consumers may rely on.
#pragma once

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace lfsim::sim::dataset {

// The dataset format version, `lfsim_dataset` in dataset.json. 1: labels whose
// `randomisation` object has negative, range_m, bearing_deg, yaw_deg, light_scale,
// colour_temperature_k and camera_preset; 2 (scenes with a `dataset:` section) adds
// negative_kind, colour_cast_gains, floor, distractors and occluder.
inline constexpr int kDatasetVersion = 2;

// Problems found in `labels` of a dataset of format `version` (1..kDatasetVersion), one
// line each as "key.path: what is wrong (expected ...)"; empty when the labels are valid.
std::vector<std::string> validate_labels(const nlohmann::json& labels, int version = kDatasetVersion);

// Reads a numeric matrix given either nested (rows of numbers) or flat row-major, as the
// schema allows for camera.K (3x3) and camera.T_camera_world (4x4). Returns false if the
// shape is wrong.
bool read_matrix(const nlohmann::json& j, std::size_t rows, std::size_t cols, std::vector<double>& out);

}  // namespace lfsim::sim::dataset
