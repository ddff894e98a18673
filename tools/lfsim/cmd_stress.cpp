// `lfsim stress`: colour-robustness sweeps of every detector (docs/stress.md).
#include "command.hpp"
#include "lfsim/harness/plot.hpp"
#include "common.hpp"
#include "slurm.hpp"

#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/harness/stress.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <regex>
#include <set>
#include <sstream>

namespace lfsim::cli {
namespace {

using harness::plot_heatmap;

struct StressArgs {
  SceneArgs scene;
  std::string out;
  std::string grid_file;
  harness::StressOptions options;  // the grid file's values, then the flags given
  bool json = false;
  std::string shard;  // K/N; empty = the whole grid
  SlurmOptions slurm;
};

// The flags given on the command line (non-default values of `flags`) over `opts`.
void apply_flags(const harness::StressOptions& flags, harness::StressOptions& opts) {
  const harness::StressOptions none;
  if (flags.quick) opts.quick = true;
  if (flags.samples != none.samples) opts.samples = flags.samples;
  if (flags.negatives != none.negatives) opts.negatives = flags.negatives;
  if (flags.photo_samples != none.photo_samples) opts.photo_samples = flags.photo_samples;
  if (flags.detectors != none.detectors) opts.detectors = flags.detectors;
  if (!flags.kinds.empty()) opts.kinds = flags.kinds;
  if (flags.correct_px != none.correct_px) opts.correct_px = flags.correct_px;
  if (flags.envelope_rate != none.envelope_rate) opts.envelope_rate = flags.envelope_rate;
  const harness::StressGrid& f = flags.grid;
  harness::StressGrid& g = opts.grid;
  for (auto [from, to] : {std::pair{&f.casts, &g.casts}, {&f.illuminations, &g.illuminations},
                          {&f.temperatures, &g.temperatures}, {&f.noises, &g.noises}, {&f.blurs, &g.blurs},
                          {&f.jpegs, &g.jpegs}, {&f.distances, &g.distances}, {&f.angles, &g.angles}})
    if (!from->empty()) *to = *from;
  if (!f.appearances.empty()) g.appearances = f.appearances;
  if (!f.backgrounds.empty()) g.backgrounds = f.backgrounds;
}

// The correct-detection rate over cast x illumination.
cv::Mat cast_illumination_heatmap(const harness::StressResult& r, const std::string& detector) {
  std::vector<std::vector<double>> values;
  const auto cells = harness::cells_of(r, "cast_illumination", detector);
  const std::size_t ni = r.illuminations.size();
  for (std::size_t ci = 0; ci < r.casts.size(); ++ci) {
    values.emplace_back();
    for (std::size_t ii = 0; ii < ni; ++ii) values.back().push_back(cells[ci * ni + ii]->detection_rate());
  }
  std::vector<std::string> xt, yt;
  for (double s : r.illuminations) xt.push_back(format_double(s) + "x");
  for (double g : r.casts) yt.push_back("G x" + format_double(g));
  return plot_heatmap("Correct detection rate: " + detector, xt, yt, "illumination scale", "white-balance green gain",
                      values);
}

// The files of one whole run in `dir` (docs/stress.md), made visible together.
void write_stress_outputs(const std::string& out, const harness::StressResult& r, const harness::StressOptions& opts,
                          double seconds, bool json) {
  ensure_directory("--out", out);
  const std::filesystem::path dir(out);
  OutputSet outputs;
  const auto in_dir = [&](const std::string& name) { return outputs.add("--out", (dir / name).string()); };
  const std::size_t results_out = in_dir("results.csv"), transfer_out = in_dir("transfer.csv");
  std::vector<std::size_t> heatmap_out;
  for (const std::string& d : opts.detectors) heatmap_out.push_back(in_dir("heatmap-" + d + ".png"));
  const std::size_t summary_out = in_dir("summary.json"), report_out = in_dir("report.md");
  outputs.put(results_out, harness::stress_results_csv(r));
  outputs.put(transfer_out, harness::stress_transfer_csv(r));
  for (std::size_t k = 0; k < opts.detectors.size(); ++k)
    outputs.put_image(heatmap_out[k], cast_illumination_heatmap(r, opts.detectors[k]));
  const nlohmann::json summary = harness::stress_summary(r, opts, seconds);
  outputs.put(summary_out, summary.dump(2) + "\n");
  const std::string md = harness::stress_report(r, opts, seconds);
  outputs.put(report_out, md);
  outputs.commit();
  if (json)
    std::cout << summary.dump() << '\n';
  else
    std::cout << md;
}

std::string shard_file_name(const core::Shard& s) {
  return "stress-" + std::to_string(s.index) + "-of-" + std::to_string(s.count) + ".json";
}

int stress(StressArgs& a) {
  if (a.out.empty()) throw UsageError("--out: required (output directory)");
  validate_slurm_options(a.slurm, !a.shard.empty());
  core::Shard shard;
  if (!a.shard.empty()) shard = core::parse_shard(a.shard);
  harness::StressOptions opts;
  if (!a.grid_file.empty()) harness::load_stress_grid(a.grid_file, opts);
  apply_flags(a.options, opts);
  harness::validate(opts);
  const sim::Scene scene = load_scene(a.scene);
  if (a.slurm.enabled) {
    SlurmJob job = slurm_job("lfsim-stress", a.out, a.slurm);
    job.merge_argv.insert(job.merge_argv.end(),
                          {"stress-merge", job.dir.string(), "--shards", std::to_string(job.array_size)});
    if (a.json) job.merge_argv.push_back("--json");
    return submit_slurm(job);
  }
  sim::choose_render_threads(1);  // one renderer at a time
  if (!a.shard.empty()) {
    // A run shard writes only its cells; stress-merge makes the run's files from all of them.
    const std::filesystem::path dir = std::filesystem::path(a.out) / "shards";
    ensure_directory("--out", dir.string());
    OutputSet outputs;
    const std::size_t out = outputs.add("--out", (dir / shard_file_name(shard)).string());
    const auto t0 = std::chrono::steady_clock::now();
    const harness::StressResult r = harness::run_stress(scene, opts, shard);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    outputs.put(out, harness::stress_shard_json(r, opts, shard, sim::scene_hash(scene), seconds).dump() + "\n");
    outputs.commit();
    std::set<std::size_t> mine;  // this shard's sweep cells (with kinds, not every cell has every detector)
    for (const harness::StressCell& c : r.cells) mine.insert(c.group);
    std::cout << "lfsim stress: shard " << a.shard << ": " << mine.size() << " of " << r.groups << " sweep cells, " << format_double(std::round(seconds * 10) / 10) << " s: "
              << outputs.path(out) << '\n';
    return kExitOk;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const harness::StressResult r = harness::run_stress(scene, opts);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  write_stress_outputs(a.out, r, opts, seconds, a.json);
  return kExitOk;
}

// The merge step of `stress --slurm` (or of --shard K/N runs by hand into one --out).
int stress_merge(const std::string& out, std::uint64_t shards_wanted, bool json) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(out) / "shards";
  if (!fs::is_directory(out)) throw UsageError(out + ": no such directory");
  std::map<std::uint64_t, std::vector<harness::StressShardFile>> by_count;  // N -> its shards
  const std::regex name("stress-([0-9]{1,5})-of-([0-9]{1,5})\\.json");
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::smatch m;
    const std::string f = it->path().filename().string();
    if (!std::regex_match(f, m, name)) continue;
    std::ifstream in(it->path(), std::ios::binary);
    std::stringstream text;
    text << in.rdbuf();
    if (!in) throw WorkFailed(it->path().string() + ": cannot read");
    harness::StressShardFile s = harness::parse_stress_shard(text.str(), it->path().string());
    if (std::to_string(s.shard.index) != m[1].str() || std::to_string(s.shard.count) != m[2].str())
      throw UsageError(it->path().string() + ": holds shard " + std::to_string(s.shard.index) + "/" +
                       std::to_string(s.shard.count) + ", not the one its name says");
    by_count[s.shard.count].push_back(std::move(s));
  }
  std::uint64_t n = shards_wanted;
  if (n == 0) {
    if (by_count.empty()) throw WorkFailed(dir.string() + ": no shard files (stress-K-of-N.json); --shards N names the missing ones");
    if (by_count.size() > 1)
      throw UsageError(dir.string() + ": shard files of " + std::to_string(by_count.size()) +
                       " different shard counts N; --shards N chooses one");
    n = by_count.begin()->first;
  }
  std::vector<harness::StressShardFile>& found = by_count[n];
  std::vector<bool> have(n, false);
  for (const auto& s : found) have[s.shard.index] = true;
  std::vector<std::pair<std::uint64_t, std::string>> missing;
  for (std::uint64_t k = 0; k < n; ++k)
    if (!have[k])
      missing.emplace_back(k, "no " + (dir / shard_file_name({k, n})).string());
  if (!missing.empty()) return report_missing_shards("stress-merge", out, n, missing);
  const harness::StressResult r = harness::merge_stress_shards(found);
  double seconds = 0;  // the work's time, all shards together
  for (const auto& s : found) seconds += s.seconds;
  write_stress_outputs(out, r, found.front().options, seconds, json);
  return kExitOk;
}

const Register stress_command(120, [](CLI::App& root) {
  auto args = std::make_shared<StressArgs>();
  CLI::App* app = root.add_subcommand("stress", "Sweep colour cast, illumination, noise, blur, JPEG, distance, "
                                                "angle, look and surroundings for every detector, rendered and on "
                                                "photo composites (docs/stress.md)");
  add_scene_options(app, args->scene, true);
  app->add_option("--out", args->out, "Output directory")->required();
  harness::StressOptions& o = args->options;
  app->add_option("--grid", args->grid_file,
                  "YAML or JSON file of stress options (keys as the flags below, without --; docs/stress.md); "
                  "flags given override it")
      ->check(CLI::ExistingFile);
  app->add_flag("--quick", o.quick, "A small grid (about a minute at 640x480)");
  // 0 means "the default" inside StressOptions only: given on the command line it is refused.
  app->add_option("--samples", o.samples, "Positive images per cell, 1 .. 10000 (default 6 quick, 16 full)")
      ->check(CLI::Range(1, 10000));
  app->add_option("--negatives", o.negatives, "Identifier-free images per cell, 1 .. 10000 (default 3 quick, 6 full)")
      ->check(CLI::Range(1, 10000));
  app->add_option("--photo-samples", o.photo_samples,
                  "Photo composites per cell for the photo rate, 0 .. 10000; 0 = none (default 8 quick, 24 full)")
      ->check(CLI::Range(0, 10000));
  app->add_option("--detectors", o.detectors, "Detectors to run: paper, refined, opencv_baseline (default all); apriltag, aruco for a tag scene (docs/fiducials.md)")->delimiter(',');
  app->add_option("--kinds", o.kinds,
                  "Marker kinds to sweep, each on its own renders with its detectors among --detectors: checker, "
                  "apriltag, aruco (default the scene's kind; docs/stress.md)")
      ->delimiter(',');
  app->add_option("--correct-px", o.correct_px, "A detection within this many px of the true centre is correct (default 1)");
  app->add_option("--envelope-rate", o.envelope_rate, "Correct rate that puts a cell inside an envelope, (0, 1] (default 0.99)");
  const std::pair<const char*, std::vector<double>*> axes[] = {
      {"--casts", &o.grid.casts},
      {"--illuminations", &o.grid.illuminations},
      {"--temperatures", &o.grid.temperatures},
      {"--noises", &o.grid.noises},
      {"--blurs", &o.grid.blurs},
      {"--jpegs", &o.grid.jpegs},
      {"--distances", &o.grid.distances},
      {"--angles", &o.grid.angles}};
  for (const auto& [flag, axis] : axes)
    app->add_option(flag, *axis, "Comma-separated values of this sweep's axis (docs/stress.md)")->delimiter(',');
  app->add_option("--appearances", o.grid.appearances,
                  "Comma-separated looks frame-inks[-glossy][-a<aspect>], e.g. white-primary,none-print-a0.6 "
                  "(docs/stress.md)")
      ->delimiter(',');
  app->add_option("--backgrounds", o.grid.backgrounds,
                  "Comma-separated surroundings: enclosure, photo-walls, photo-floor, photo, composite (docs/stress.md)")
      ->delimiter(',');
  app->add_flag("--json", args->json, "Print summary.json to stdout instead of the report");
  app->add_option("--shard", args->shard,
                  "K/N: score only sweep cells g with g % N == K into DIR/shards/stress-K-of-N.json; "
                  "stress-merge DIR makes the run's files");
  add_slurm_options(app, args->slurm);
  return Command{app, [args] { return stress(*args); }};
});

const Register stress_merge_command(121, [](CLI::App& root) {
  auto out = std::make_shared<std::string>();
  auto shards = std::make_shared<std::uint64_t>(0);
  auto json = std::make_shared<bool>(false);
  CLI::App* app = root.add_subcommand("stress-merge",
                                      "Make a stress run's files from its run shards in DIR/shards (stress --slurm's "
                                      "merge step); exit 1 names each missing shard and how to resubmit it");
  app->add_option("dir", *out, "The --out directory of the shards")->required();
  add_shards_option(app, *shards, "N: the run shards expected (default: as the shard files say)");
  app->add_flag("--json", *json, "Print summary.json to stdout instead of the report");
  return Command{app, [out, shards, json] { return stress_merge(*out, *shards, *json); }};
});

}  // namespace
}  // namespace lfsim::cli
