// What `lfsim dataset` and the Python module's dataset() are asked for, in the options'
// own spellings, and the one path from it to a written dataset (docs/datasets.md).
#pragma once

#include "lfsim/sim/dataset/writer.hpp"
#include "lfsim/sim/scene.hpp"

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace lfsim::sim::dataset {

// The options as given; defaults are those of `lfsim dataset`.
struct DatasetRequest {
  std::string out;                       // output directory
  std::uint64_t count = 0;               // samples in the whole dataset
  std::string format = "folder";         // folder | coco | webdataset | yolo
  std::string source = "render";         // render | composite
  std::string shard = "0/1";             // K/N
  std::optional<std::uint64_t> seed;     // default: the scene's seed
  unsigned jobs = 0;                     // worker threads; 0 = every core
  std::string image = "png";             // png | jpg
  int jpeg_quality = 95;
  std::uint64_t shard_size = 1'000'000'000;  // B, webdataset tar files
  std::uint64_t shard_samples = 0;           // webdataset; 0 = from shard_size
  std::string shard_name = "shard";
  std::string missing_points = "null";   // null | zeros
  bool fsync = false;
  bool progress = false;                 // progress bar on stderr
  std::vector<std::string> sets;         // the scene overrides applied, for dataset.json
};

// Every option parsed and range-checked, before any scene is read; throws
// std::invalid_argument naming the option and value. The scene's fields are left unset.
DatasetConfig parse_request(const DatasetRequest& request);

// The scene's part of the configuration: the seed (unless the request gave one), the
// provenance, the source hash and kind. Sets llvmpipe's threads for config.jobs renderers
// and makes one sample source, so that missing photographs fail before any output.
void bind_scene(DatasetConfig& config, const DatasetRequest& request, const Scene& scene);

// write_dataset with the scene's sample sources (config as bind_scene left it).
DatasetRunStats write_scene_dataset(const DatasetConfig& config, const Scene& scene);

}  // namespace lfsim::sim::dataset
