#include "lfsim/sim/dataset/request.hpp"

#include "lfsim/core/shard.hpp"
#include "lfsim/sim/dataset/source.hpp"
#include "lfsim/sim/render/renderer.hpp"

#include <algorithm>
#include <stdexcept>
#include <thread>

namespace lfsim::sim::dataset {
namespace {

SourceKind kind_of(const DatasetConfig& config) {
  return config.source_kind.empty() ? SourceKind::render : parse_source_kind(config.source_kind);
}

}  // namespace

DatasetConfig parse_request(const DatasetRequest& r) {
  if (r.out == "-") throw std::invalid_argument("--out -: an output directory expected, not standard output (./- names a directory called -)");
  DatasetConfig config;
  config.out_dir = r.out;
  config.format = parse_dataset_format(r.format);
  config.count = r.count;
  config.shard = core::parse_shard(r.shard);
  config.jobs = r.jobs ? r.jobs : std::max(1u, std::thread::hardware_concurrency());
  config.encoding.codec = parse_image_codec(r.image);
  config.encoding.jpeg_quality = r.jpeg_quality;
  config.max_shard_bytes = r.shard_size;
  config.samples_per_shard = r.shard_samples;
  config.shard_name = r.shard_name;
  config.missing_points_as_zeros = parse_missing_points(r.missing_points);
  config.fsync = r.fsync;
  config.progress = r.progress;
  if (parse_source_kind(r.source) != SourceKind::render) config.source_kind = r.source;
  validate_config(config);
  return config;
}

void bind_scene(DatasetConfig& config, const DatasetRequest& r, const Scene& scene) {
  config.seed = r.seed.value_or(scene.seed);
  config.provenance = {{"scene", scene.source}, {"scene_name", scene.name}, {"set", r.sets}};
  config.source_hash = scene_hash(scene);
  choose_render_threads(static_cast<int>(config.jobs));  // one renderer per worker
  const SourceKind kind = kind_of(config);
  if (kind == SourceKind::composite || !scene.dataset.backgrounds.photos.empty())
    make_scene_sample_source(scene, config.seed, kind);
}

DatasetRunStats write_scene_dataset(const DatasetConfig& config, const Scene& scene) {
  const SourceFactory factory = [&scene, seed = config.seed, kind = kind_of(config)] {
    return make_scene_sample_source(scene, seed, kind);
  };
  return write_dataset(config, factory);
}

}  // namespace lfsim::sim::dataset
