// Validation of a dataset on disk, of any of the three formats (docs/datasets.md).
#pragma once

#include "lfsim/sim/dataset/writer.hpp"

#include <cstdint>
#include <filesystem>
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

}  // namespace lfsim::sim::dataset
