// `lfsim campaign SPEC --out DIR`: many closed-loop runs from one spec; `lfsim
// campaign-merge DIR`: the aggregates of a campaign folder (docs/campaigns.md). The work is
// lfsim::harness's (lfsim/harness/campaign.hpp); this file reads options.
#include "command.hpp"
#include "common.hpp"
#include "slurm.hpp"

#include "lfsim/harness/campaign.hpp"
#include "lfsim/io/input_file.hpp"
#include "lfsim/sim/render/renderer.hpp"

#include <unistd.h>

#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <string>

namespace lfsim::cli {
namespace {

struct CampaignArgs {
  std::string spec;
  std::string out;
  unsigned jobs = 1;
  std::string shard;  // empty = every run, then the merge
  bool quiet = false;
  bool keys = false;
  bool list = false;
  SlurmOptions slurm;
};

int report(const std::string& dir, const harness::CampaignVerdict& v) {
  for (const harness::MissingRun& m : v.missing)
    std::cerr << "lfsim campaign-merge: " << dir << ": missing run " << m.id << " (shard " << m.shard.index << "/"
              << m.shard.count << ")\n";
  if (!v.missing.empty()) {
    // By shard, with its task's log and the command that resubmits those shards (--slurm).
    std::map<std::uint64_t, std::size_t> runs_of;
    for (const harness::MissingRun& m : v.missing) ++runs_of[m.shard.index];
    std::vector<std::pair<std::uint64_t, std::string>> shards;
    for (const auto& [k, n] : runs_of) shards.emplace_back(k, std::to_string(n) + (n > 1 ? " runs" : " run") + " missing");
    return report_missing_shards("campaign-merge", dir, v.missing.front().shard.count, shards);
  }
  std::printf("%s: %zu runs, %zu pass, %zu fail; wrote results.csv, summary.json, report.md\n", dir.c_str(), v.runs,
              v.passed, v.runs - v.passed);
  return v.all_pass() ? kExitOk : kExitFailed;
}

int run_campaign(const CampaignArgs& a) {
  if (a.keys) {
    std::cout << sim::campaign_keys_markdown();
    return kExitOk;
  }
  if (a.spec.empty()) throw UsageError("SPEC: required (the campaign spec, docs/campaigns.md)");
  if (a.out.empty() && !a.list) throw UsageError("--out: required (the campaign folder)");
  validate_slurm_options(a.slurm, !a.shard.empty());
  std::optional<core::Shard> shard;
  if (!a.shard.empty()) shard = core::parse_shard(a.shard);
  const std::string text = read_input_file(a.spec, sim::kMaxCampaignSpecBytes, "campaign spec");
  const harness::Campaign campaign = harness::expand_campaign(sim::parse_campaign_spec(text, a.spec), a.spec);
  harness::validate_campaign(campaign);  // every run's scene, before any run starts
  if (a.list) {
    for (const harness::CampaignRun& r : campaign.runs)
      if (!shard || shard->owns(r.index)) std::printf("%zu %s\n", r.index, r.id.c_str());
    return kExitOk;
  }
  if (a.slurm.enabled) {
    SlurmJob job = slurm_job("lfsim-campaign", a.out, a.slurm);
    job.merge_argv.insert(job.merge_argv.end(),
                          {"campaign-merge", job.dir.string(), "--shards", std::to_string(job.array_size)});
    return submit_slurm(job);
  }
  ensure_directory("--out", a.out);
  sim::choose_render_threads(static_cast<int>(a.jobs));  // one renderer per worker
  harness::CampaignRunOptions options;
  options.jobs = a.jobs;
  options.shard = shard;
  options.progress = !a.quiet && ::isatty(STDERR_FILENO);
  const harness::CampaignRunStats stats = harness::run_campaign(campaign, text, a.out, options);
  if (!a.quiet)
    std::fprintf(stderr, "lfsim campaign: %s: %zu runs made, %zu already complete, %.1f s (%.3f runs/s, --jobs %u)\n",
                 a.out.c_str(), stats.done, stats.skipped, stats.seconds,
                 stats.seconds > 0 ? static_cast<double>(stats.done) / stats.seconds : 0.0, a.jobs);
  if (shard) return kExitOk;  // the verdict is the merge's (campaign-merge DIR)
  return report(a.out, harness::merge_campaign(a.out));
}

const Register kCampaign(65, [](CLI::App& root) {
  auto args = std::make_shared<CampaignArgs>();
  CLI::App* app = root.add_subcommand("campaign", "Many closed-loop runs from one spec, with aggregates (docs/campaigns.md)");
  app->add_option("spec", args->spec, "Campaign spec (YAML, docs/campaigns.md)");
  app->add_option("--out", args->out, "Campaign folder (created; a rerun resumes)");
  add_jobs_option(app, args->jobs, "Runs in parallel (default 1)");
  app->add_option("--shard", args->shard,
                  "K/N: make only the runs with index % N == K, and no aggregates (campaign-merge makes them)");
  app->add_flag("--quiet", args->quiet, "No progress bar or timing line");
  app->add_flag("--keys", args->keys, "Print the spec's keys as a Markdown table and exit");
  app->add_flag("--list", args->list, "Check every run's scene, print each run's index and id (of --shard's runs), and exit");
  add_slurm_options(app, args->slurm);
  return Command{app, [args] { return run_campaign(*args); }};
});

const Register kCampaignMerge(66, [](CLI::App& root) {
  auto dir = std::make_shared<std::string>();
  auto shards = std::make_shared<std::uint64_t>(0);
  CLI::App* app = root.add_subcommand(
      "campaign-merge", "Aggregate a campaign folder (exit 0 all pass, 1 a run fails or is missing)");
  app->add_option("dir", *dir, "Campaign folder")->required();
  CLI::Option* n = add_shards_option(app, *shards, "N of the --shard K/N runs, to name a missing run's shard "
                                                   "(default: as the shards recorded, else 1)");
  return Command{app, [dir, shards, n] {
                   return report(*dir, harness::merge_campaign(*dir, n->count() ? std::optional<std::uint64_t>(*shards)
                                                                                 : std::nullopt));
                 }};
});

}  // namespace
}  // namespace lfsim::cli
