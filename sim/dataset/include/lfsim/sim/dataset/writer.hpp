// Writing datasets: the three on-disk formats, run sharding, resume, parallel generation.
// Formats, label schema, determinism and resume rules: docs/datasets.md.
#pragma once

#include "lfsim/core/shard.hpp"
#include "lfsim/sim/dataset/encode.hpp"
#include "lfsim/sim/dataset/sample.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace lfsim::sim::dataset {

enum class DatasetFormat { folder, coco, webdataset, yolo };

// Parses "folder" / "coco" / "webdataset" / "yolo"; throws std::invalid_argument otherwise.
DatasetFormat parse_dataset_format(const std::string& text);
std::string to_string(DatasetFormat format);

// Parses --missing-points "null" (false) / "zeros" (true); throws std::invalid_argument otherwise.
bool parse_missing_points(const std::string& text);

// A run shard `K/N` (lfsim/core/shard.hpp): this run makes the samples of the units u with
// u % N == K, where a unit is one sample (folder, coco) or one tar shard of
// samples_per_shard consecutive samples (webdataset). The N runs together make every
// sample exactly once, with the same bytes as one unsharded run, and for webdataset the
// same tar files too.

struct DatasetConfig {
  std::filesystem::path out_dir;                 // created if missing
  DatasetFormat format = DatasetFormat::folder;
  std::uint64_t count = 0;                       // samples in the whole dataset, 1 .. 1e9
  std::uint64_t seed = 1;                        // recorded in each sample's labels and dataset.json
  core::Shard shard;                             // which part of the dataset this run makes
  unsigned jobs = 0;                             // worker threads, 0..core::kMaxJobs; 0 = std::thread::hardware_concurrency()
  ImageEncoding encoding;                        // PNG (default, lossless) or JPEG
  std::string shard_name = "shard";              // webdataset: NAME in NAME-%06d.tar
  std::uint64_t max_shard_bytes = 1'000'000'000;  // B, webdataset: upper bound of one tar file; typical 1e9
  std::uint64_t samples_per_shard = 0;           // webdataset: samples per tar; 0 = the most that
                                                 // surely fit max_shard_bytes (from sample 0's size)
  bool missing_points_as_zeros = false;          // an identifier behind the camera: centre_px and
                                                 // grid_px as zeros and identifier.grid_visibility
                                                 // in every label, instead of null (batch collation)
  bool fsync = false;                            // fsync every file before its rename (power-loss safe)
  bool progress = false;                         // progress bar on stderr
  nlohmann::json provenance = nlohmann::json::object();  // recorded in dataset.json (scene, overrides)
  std::string source_hash;                       // what the source renders from (lfsim dataset:
                                                 // sim::scene_hash of the effective scene)
  std::string source_kind;                       // the sample source when not the default
                                                 // (lfsim dataset --source composite); empty = render
};

// The dataset's identity: FNV-1a 64 (16 hex digits) of the manifest's byte-deciding keys
// (format, count, seed, encoding, tar layout, source_hash, lfsim_version; not the
// provenance), recorded in dataset.json and in every label as `dataset_identity`.
std::string dataset_identity(const DatasetConfig& config, std::uint64_t samples_per_shard);

// Throws std::invalid_argument naming the option if `config` is out of range.
void validate_config(const DatasetConfig& config);

// One sample after encoding, as the writers store it.
struct EncodedSample {
  std::uint64_t index = 0;
  std::vector<std::uint8_t> image;  // encoded PNG or JPEG
  std::string labels;               // serialised JSON, one line with trailing newline
};

// A format's on-disk layout. Samples arrive in ascending index order, only those that
// pending() returned; every file appears under its final name only when complete.
class DatasetWriter {
 public:
  virtual ~DatasetWriter() = default;
  // Deletes this run's own leftover temporaries and returns the indices of this run's
  // samples not yet on disk, ascending.
  virtual std::vector<std::uint64_t> pending() = 0;
  virtual void write(const EncodedSample& sample) = 0;
  // Completes the dataset-level files (index.jsonl, annotations.json) from what is on disk.
  virtual void finish() = 0;
};

// `samples_per_shard` must be resolved (> 0) for webdataset.
std::unique_ptr<DatasetWriter> make_dataset_writer(const DatasetConfig& config,
                                                   std::uint64_t samples_per_shard);

struct DatasetRunStats {
  std::uint64_t written = 0;   // samples made by this run
  std::uint64_t skipped = 0;   // samples of this run already complete on disk (resume)
  double seconds = 0.0;        // wall time of the run
};

// Test hook: abandon the run part-way through writing the sample after `abandon_after`
// samples, leaving its temporaries behind as a killed process would.
struct RunHooks {
  std::uint64_t abandon_after = std::numeric_limits<std::uint64_t>::max();
};

struct RunAbandoned : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Makes this run's samples with `jobs` workers (one source each, from `factory`) and
// writes them through the format's writer in index order. Bad configuration, or an
// out_dir holding a dataset made with other arguments, throws std::invalid_argument;
// a failing source or disk throws std::runtime_error (what is on disk stays resumable).
DatasetRunStats write_dataset(const DatasetConfig& config, const SourceFactory& factory,
                              const RunHooks& hooks = {});

// What the run shards 0 .. N-1 of the dataset in one directory left undone: the units
// (samples for folder and coco, tar shards for webdataset) not complete on disk, by the run
// shard that makes them (unit % N).
struct DatasetMergeReport {
  std::string unit;  // "sample" or "tar shard"
  std::vector<std::pair<std::uint64_t, std::vector<std::uint64_t>>> missing;  // (run shard, its units), ascending
};

// The merge step of run shards that wrote into `dir` (lfsim dataset-merge): reads its
// dataset.json, finds the missing units and, when none is missing, rebuilds index.jsonl /
// annotations.json from the files as the last run shard does, so that the directory holds
// the bytes of one unsharded run. Deletes nothing (a run shard may still be writing). No
// dataset.json or one that does not parse throws std::invalid_argument.
DatasetMergeReport merge_dataset(const std::filesystem::path& dir, std::uint64_t run_shards);

// The sample's file stem / tar key: the index as 9 digits.
std::string sample_key(std::uint64_t index);

}  // namespace lfsim::sim::dataset
