// `lfsim dataset`: labelled images from a scene, in folder, COCO or webdataset layout;
// `lfsim dataset-check`: validates such a dataset. Formats and rules: docs/datasets.md.
#include "command.hpp"
#include "common.hpp"
#include "slurm.hpp"

#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/sim/dataset/check.hpp"
#include "lfsim/sim/dataset/writer.hpp"
#include "lfsim/sim/dataset/source.hpp"
#include "lfsim/sim/scene.hpp"

#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace lfsim::cli {
namespace {

namespace ds = lfsim::sim::dataset;

struct DatasetArgs {
  std::string scene;  // scene file; empty = the built-in default
  std::uint64_t count = 0;
  std::string out;
  std::string format = "folder";
  std::string source = "render";
  std::string shard = "0/1";
  std::optional<std::uint64_t> seed;  // default: the scene's seed
  unsigned jobs = 0;
  std::string image = "png";
  int jpeg_quality = 95;
  std::uint64_t shard_size = 1'000'000'000;
  std::uint64_t shard_samples = 0;
  std::string shard_name = "shard";
  std::string missing_points = "null";
  bool fsync = false;
  bool quiet = false;
  std::vector<std::string> sets;
  SlurmOptions slurm;
  bool shard_given = false;
};

int run_dataset(const DatasetArgs& a) {
  if (a.out == "-") throw UsageError("--out -: an output directory expected, not standard output (./- names a directory called -)");
  ds::DatasetConfig config;
  config.out_dir = a.out;
  config.format = ds::parse_dataset_format(a.format);
  config.count = a.count;
  config.shard = core::parse_shard(a.shard);
  config.jobs = a.jobs ? a.jobs : std::max(1u, std::thread::hardware_concurrency());
  config.encoding.codec = ds::parse_image_codec(a.image);
  config.encoding.jpeg_quality = a.jpeg_quality;
  config.max_shard_bytes = a.shard_size;
  config.samples_per_shard = a.shard_samples;
  config.shard_name = a.shard_name;
  config.missing_points_as_zeros = ds::parse_missing_points(a.missing_points);
  config.fsync = a.fsync;
  config.progress = !a.quiet && ::isatty(STDERR_FILENO);
  ds::validate_config(config);
  validate_slurm_options(a.slurm, a.shard_given);
  sim::choose_render_threads(static_cast<int>(config.jobs));  // one renderer per worker
  const ds::SourceKind kind = ds::parse_source_kind(a.source);

  std::vector<sim::Override> overrides;
  for (const auto& s : a.sets) overrides.push_back(sim::parse_override(s));
  const sim::Scene scene = sim::load_scene_or_default(a.scene, overrides);
  config.seed = a.seed.value_or(scene.seed);
  config.provenance = {{"scene", scene.source}, {"scene_name", scene.name}, {"set", a.sets}};
  config.source_hash = sim::scene_hash(scene);
  if (kind != ds::SourceKind::render) config.source_kind = a.source;
  // One source now, so that photographs that are not there fail before any output.
  if (kind == ds::SourceKind::composite || !scene.dataset.backgrounds.photos.empty())
    ds::make_scene_sample_source(scene, config.seed, kind);
  if (a.slurm.enabled) {
    SlurmJob job = slurm_job("lfsim-dataset", a.out, a.slurm);
    job.merge_argv.insert(job.merge_argv.end(),
                          {"dataset-merge", job.dir.string(), "--shards", std::to_string(job.array_size)});
    return submit_slurm(job);
  }
  const ds::SourceFactory factory = [&scene, seed = config.seed, kind] {
    return ds::make_scene_sample_source(scene, seed, kind);
  };
  const ds::DatasetRunStats stats = ds::write_dataset(config, factory);
  if (!a.quiet)
    std::fprintf(stderr, "lfsim dataset: %s: %llu samples written, %llu already complete, %.1f s (%.1f samples/s)\n",
                 a.out.c_str(), static_cast<unsigned long long>(stats.written),
                 static_cast<unsigned long long>(stats.skipped), stats.seconds,
                 stats.seconds > 0 ? static_cast<double>(stats.written) / stats.seconds : 0.0);
  return kExitOk;
}

int run_check(const std::string& dir) {
  const ds::CheckReport report = ds::check_dataset(dir);
  for (const auto& p : report.problems) std::cout << p << '\n';
  std::cout << dir << ": " << ds::to_string(report.format) << ", " << report.samples << " samples, "
            << (report.problems.empty() ? "sound" : std::to_string(report.problems.size()) + " problems") << '\n';
  return report.problems.empty() ? kExitOk : kExitFailed;
}

// The merge step of `dataset --slurm` (or of --shard runs by hand into one directory).
int run_merge(const std::string& dir, std::uint64_t shards) {
  const ds::DatasetMergeReport report = ds::merge_dataset(dir, shards);
  if (!report.missing.empty()) {
    std::vector<std::pair<std::uint64_t, std::string>> missing;
    for (const auto& [k, units] : report.missing) {
      std::string what = std::to_string(units.size()) + " " + report.unit + (units.size() > 1 ? "s" : "") + " missing (";
      for (std::size_t i = 0; i < units.size() && i < 5; ++i) what += (i ? ", " : "") + std::to_string(units[i]);
      missing.emplace_back(k, what + (units.size() > 5 ? ", ...)" : ")"));
    }
    return report_missing_shards("dataset-merge", dir, shards, missing);
  }
  return run_check(dir);
}

const Register kDataset(60, [](CLI::App& root) {
  auto args = std::make_shared<DatasetArgs>();
  auto seed = std::make_shared<std::uint64_t>(0);
  CLI::App* app = root.add_subcommand("dataset", "Render a labelled dataset (folder, COCO keypoints or webdataset shards)");
  app->add_option("scene", args->scene, "Scene file (YAML); default: the built-in scene");
  app->add_option("--count", args->count, "Samples in the whole dataset (1..1e9)")->required();
  app->add_option("--out", args->out, "Output directory (created; a rerun with the same arguments resumes)")->required();
  app->add_option("--format", args->format, "folder | coco | webdataset | yolo (default folder)");
  app->add_option("--source", args->source,
                  "render (default) | composite: the leader and identifier over photographs (dataset.backgrounds.photos)");
  app->add_option("--shard", args->shard,
                  "K/N: make only part K of N (sample i, or webdataset tar shard j, with i % N == K)");
  CLI::Option* seed_opt = app->add_option("--seed", *seed, "Dataset seed (default: the scene's seed)");
  add_jobs_option(app, args->jobs, "Worker threads (default: all cores)");
  app->add_option("--image", args->image, "png (lossless, default) | jpg");
  app->add_option("--jpeg-quality", args->jpeg_quality, "JPEG quality 1..100 (default 95)");
  app->add_option("--shard-size", args->shard_size,
                  "webdataset: max bytes per tar file, 1000000..8589934591 (default 1000000000)");
  app->add_option("--shard-samples", args->shard_samples,
                  "webdataset: samples per tar file (default: the most that surely fit --shard-size)");
  app->add_option("--shard-name", args->shard_name, "webdataset: NAME in NAME-%06d.tar (default shard)");
  app->add_option("--missing-points", args->missing_points,
                  "null (default) | zeros: centre_px/grid_px of an identifier behind the camera as zeros, with "
                  "identifier.grid_visibility in every label (fixed-shape batches)");
  app->add_flag("--fsync", args->fsync, "fsync every file before its rename (survives power loss)");
  app->add_flag("--quiet", args->quiet, "No progress bar or summary");
  app->add_option("--set", args->sets, "Scene override key.path=value (repeatable)");
  add_slurm_options(app, args->slurm);
  return Command{app, [args, seed, seed_opt, app] {
                   if (seed_opt->count()) args->seed = *seed;
                   args->shard_given = app->get_option("--shard")->count() > 0;
                   return run_dataset(*args);
                 }};
});

const Register kDatasetCheck(61, [](CLI::App& root) {
  auto dir = std::make_shared<std::string>();
  CLI::App* app = root.add_subcommand("dataset-check",
                                      "Validate a dataset written by `lfsim dataset` (exit 0 sound, 1 problems)");
  app->add_option("dir", *dir, "Dataset directory")->required();
  return Command{app, [dir] { return run_check(*dir); }};
});

const Register kDatasetMerge(62, [](CLI::App& root) {
  auto dir = std::make_shared<std::string>();
  auto shards = std::make_shared<std::uint64_t>(0);
  CLI::App* app = root.add_subcommand(
      "dataset-merge",
      "Put the run shards 0..N-1 of one dataset directory together (dataset --slurm's merge step): exit 1 names "
      "each missing shard and the command that resubmits it; then as dataset-check");
  app->add_option("dir", *dir, "Dataset directory")->required();
  add_shards_option(app, *shards, "N: the run shards (--array-size) that wrote it")->required();
  return Command{app, [dir, shards] { return run_merge(*dir, *shards); }};
});

}  // namespace
}  // namespace lfsim::cli
