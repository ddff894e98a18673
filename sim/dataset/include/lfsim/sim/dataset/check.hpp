// Validation of a dataset on disk, of any of the three formats (docs/datasets.md).
#pragma once

#include "lfsim/sim/dataset/writer.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace lfsim::sim::dataset {

struct CheckReport {
  DatasetFormat format = DatasetFormat::folder;
  std::uint64_t samples = 0;           // complete samples found
  std::vector<std::string> problems;   // "FILE: what is wrong", one per problem; empty = sound
};

// Checks that every image decodes (8-bit, 3 channels, the labelled size), every label
// satisfies validate_labels() and agrees with its file name and the manifest, the counts
// agree (dataset.json, index.jsonl / annotations.json, the files), no index or key occurs
// twice, and no temporary (.tmp, .part) files are left. The format comes from dataset.json,
// or, without one, from what the directory holds. Throws std::invalid_argument if `dir`
// is not a directory or holds nothing recognisable as a dataset.
CheckReport check_dataset(const std::filesystem::path& dir);

// Called for each sample whose image and labels pass every check of that sample: its index,
// the decoded image (8-bit BGR), the labels (schema-valid) and where the labels are
// ("DIR/labels/K.json" or "DIR/NAME-j.tar:K.json"). Folder and coco samples come in index
// order, webdataset samples in shard and member order.
using SampleVisitor = std::function<void(std::uint64_t index, const cv::Mat& bgr8, const nlohmann::json& labels,
                                         const std::string& labels_where)>;

// check_dataset() that also hands every sound sample to `visit`: the checker is the
// dataset reader, so a consumer reads the formats and the label schema the way
// dataset-check does.
CheckReport check_dataset(const std::filesystem::path& dir, const SampleVisitor& visit);

}  // namespace lfsim::sim::dataset
