// `lfsim dataset`: labelled images from a scene, in folder, COCO or webdataset layout;
// `lfsim dataset-check`: validates such a dataset. Formats and rules: docs/datasets.md.
#include "command.hpp"
#include "common.hpp"
#include "slurm.hpp"

#include "lfsim/sim/dataset/check.hpp"
#include "lfsim/sim/dataset/request.hpp"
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
  ds::DatasetRequest request;
  bool quiet = false;
  SlurmOptions slurm;
  bool shard_given = false;
};

int run_dataset(const DatasetArgs& a) {
  ds::DatasetRequest request = a.request;
  request.progress = !a.quiet && ::isatty(STDERR_FILENO);
  ds::DatasetConfig config = ds::parse_request(request);
  validate_slurm_options(a.slurm, a.shard_given);
  std::vector<sim::Override> overrides;
  for (const auto& s : request.sets) overrides.push_back(sim::parse_override(s));
  const sim::Scene scene = sim::load_scene_or_default(a.scene, overrides);
  ds::bind_scene(config, request, scene);
  if (a.slurm.enabled) {
    SlurmJob job = slurm_job("lfsim-dataset", request.out, a.slurm);
    job.merge_argv.insert(job.merge_argv.end(),
                          {"dataset-merge", job.dir.string(), "--shards", std::to_string(job.array_size)});
    return submit_slurm(job);
  }
  const ds::DatasetRunStats stats = ds::write_scene_dataset(config, scene);
  if (!a.quiet)
    std::fprintf(stderr, "lfsim dataset: %s: %llu samples written, %llu already complete, %.1f s (%.1f samples/s)\n",
                 request.out.c_str(), static_cast<unsigned long long>(stats.written),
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
  app->add_option("--count", args->request.count, "Samples in the whole dataset (1..1e9)")->required();
  app->add_option("--out", args->request.out, "Output directory (created; a rerun with the same arguments resumes)")->required();
  app->add_option("--format", args->request.format, "folder | coco | webdataset | yolo (default folder)");
  app->add_option("--source", args->request.source,
                  "render (default) | composite: the leader and identifier over photographs (dataset.backgrounds.photos)");
  app->add_option("--shard", args->request.shard,
                  "K/N: make only part K of N (sample i, or webdataset tar shard j, with i % N == K)");
  CLI::Option* seed_opt = app->add_option("--seed", *seed, "Dataset seed (default: the scene's seed)");
  add_jobs_option(app, args->request.jobs, "Worker threads (default: all cores)");
  app->add_option("--image", args->request.image, "png (lossless, default) | jpg");
  app->add_option("--jpeg-quality", args->request.jpeg_quality, "JPEG quality 1..100 (default 95)");
  app->add_option("--shard-size", args->request.shard_size,
                  "webdataset: max bytes per tar file, 1000000..8589934591 (default 1000000000)");
  app->add_option("--shard-samples", args->request.shard_samples,
                  "webdataset: samples per tar file (default: the most that surely fit --shard-size)");
  app->add_option("--shard-name", args->request.shard_name, "webdataset: NAME in NAME-%06d.tar (default shard)");
  app->add_option("--missing-points", args->request.missing_points,
                  "null (default) | zeros: centre_px/grid_px of an identifier behind the camera as zeros, with "
                  "identifier.grid_visibility in every label (fixed-shape batches)");
  app->add_flag("--fsync", args->request.fsync, "fsync every file before its rename (survives power loss)");
  app->add_flag("--quiet", args->quiet, "No progress bar or summary");
  app->add_option("--set", args->request.sets, "Scene override key.path=value (repeatable)");
  add_slurm_options(app, args->slurm);
  return Command{app, [args, seed, seed_opt, app] {
                   if (seed_opt->count()) args->request.seed = *seed;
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
