// `lfsim campaign` and `lfsim campaign-merge` (docs/campaigns.md): the spec parser, the
// expansion and its run ids, and end to end at 160x120 for 1 simulated second a run: the
// same bytes whatever --jobs or sharding, resumed after SIGKILL, missing runs named with
// their shard, the exit codes.
#include "lfsim/core/hash.hpp"
#include "lfsim/harness/campaign.hpp"
#include "lfsim/sim/campaign_spec.hpp"
#include "lfsim/test/cli.hpp"
#include "lfsim/test/files.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>
#include <string>
#include <thread>

namespace {

namespace fs = std::filesystem;
using lfsim::harness::Campaign;
using lfsim::harness::expand_campaign;
using lfsim::sim::parse_campaign_spec;
using lfsim::test::CliResult;
using lfsim::test::Stderr;

std::string error_of(const std::string& yaml) {
  try {
    (void)expand_campaign(parse_campaign_spec(yaml, "spec.yaml"), "spec.yaml");
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(CampaignSpec, BadSpecsNameTheLineAndKey) {
  const struct {
    const char* yaml;
    const char* error;
  } cases[] = {
      {"scenes: [default]\nsedes: [1]\n", "spec.yaml:2: sedes: unknown key"},
      {"presets: [normal]\n", "spec.yaml:1: scenes: missing"},
      {"scenes: [default]\npresets: [dim]\n", "spec.yaml:2: presets: element 0: unknown value 'dim'"},
      {"scenes: [default]\nsource: camera\n", "spec.yaml:2: source: unknown value 'camera' (allowed: vision, pnp, oracle)"},
      {"scenes: [default]\nsource: pnp\ndetector: paper\n",
       "spec.yaml:3: detector: value 'paper' gives no tag corners for source pnp (allowed: scene, apriltag, aruco)"},
      {"scenes: [default]\ndetector: yolo\n",
       "spec.yaml:2: detector: unknown value 'yolo' (allowed: paper, refined, opencv_baseline, apriltag, aruco, scene)"},
      {"scenes: [default]\nduration: -1\n", "spec.yaml:2: duration: value -1 out of range (allowed in [0, 1e+05])"},
      {"scenes: [default]\nseeds: [1, 1.5]\n", "spec.yaml:2: seeds: element 1 is not a whole number"},
      {"scenes: [default]\nseeds: [3, 3]\n", "spec.yaml:2: seeds: element 1: seed 3 twice"},
      {"scenes: [default]\ncriteria:\n  min_detection_rate: 2\n",
       "spec.yaml:3: criteria.min_detection_rate: value 2 out of range (allowed in [0, 1])"},
      {"scenes: [default]\ncriteria: {max_colisions: 1}\n", "spec.yaml:2: criteria.max_colisions: unknown key"},
      {"scenes: [default]\ngrid:\n  camera.width: []\n", "spec.yaml:3: grid.camera.width: expected a list of values"},
      {"scenes: [default]\ngrid:\n  camera.width: [160, 160]\n", "spec.yaml:3: grid.camera.width: a value given twice"},
      {"scenes: [default]\ngrid:\n  camera.width: [{a: 1}]\n", "grid.camera.width: element 0 is not a value"},
      {"scenes: [default]\ndraws: {count: 2}\n", "spec.yaml:2: draws.count: draws without a range"},
      {"scenes: [default]\ndraws: {count: 2, uniform: {controller.max_v: [0.5, 0.1]}}\n",
       "draws.uniform.controller.max_v: lo 0.5 > hi 0.1"},
      {"scenes: [default]\ndraws: {count: 2, integer: {camera.width: [160.5, 320]}}\n",
       "draws.integer.camera.width: integer: lo and hi must be whole numbers"},
      {"scenes: [a/x.yaml, b/x.yaml]\n", "spec.yaml:1: scenes: element 1: a second scene named 'x'"},
      {"scenes: [default]\nscene_criteria: {straight: {}}\n", "spec.yaml:2: scene_criteria.straight: not a scene of this campaign"},
      {"scenes: [default]\npresets: [normal, normal]\n", "two runs with the parameters of default-normal-s1-"},
      {"scenes: [default\n", "spec.yaml:2: YAML syntax error"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.yaml);
    EXPECT_NE(error_of(c.yaml).find(c.error), std::string::npos) << error_of(c.yaml);
  }
}

TEST(CampaignSpec, ExpansionIsScenesPresetsGridDrawsSeeds) {
  const Campaign c = expand_campaign(parse_campaign_spec(R"(
scenes: [default, ../straight.yaml]
presets: [ideal, weak-light]
seeds: [1, 2, 3]
grid:
  controller.desired_range_m: [0.5, 0.7]
  camera.tilt_deg: [5, 10, 15]
draws:
  count: 4
  seed: 9
  uniform: {controller.max_v: [0.3, 0.6]}
  integer: {camera.width: [160, 320]}
)", "dir/spec.yaml"), "dir/spec.yaml");
  ASSERT_EQ(c.runs.size(), 2u * 2u * (2u * 3u) * 4u * 3u);
  EXPECT_EQ(c.axes, (std::vector<std::string>{"controller.desired_range_m", "camera.tilt_deg", "controller.max_v",
                                              "camera.width"}));
  std::set<std::string> ids;
  std::set<std::string> widths;
  for (std::size_t i = 0; i < c.runs.size(); ++i) {
    const auto& r = c.runs[i];
    EXPECT_EQ(r.index, i);
    ids.insert(r.id);
    ASSERT_EQ(r.swept.size(), 4u);
    const double v = std::stod(r.swept[2].value);
    EXPECT_TRUE(v >= 0.3 && v < 0.6) << v;
    const double w = std::stod(r.swept[3].value);
    EXPECT_TRUE(w >= 160 && w <= 320 && w == std::floor(w)) << w;
    widths.insert(r.swept[3].value);
  }
  EXPECT_EQ(ids.size(), c.runs.size()) << "run ids are not unique";
  EXPECT_EQ(widths.size(), 4u) << "four draws, four widths";
  // Seeds vary fastest, then draws, then the grid's last axis.
  EXPECT_EQ(c.runs[0].seed, 1u);
  EXPECT_EQ(c.runs[1].seed, 2u);
  EXPECT_NE(c.runs[3].swept[3].value, c.runs[0].swept[3].value);  // the next draw
  EXPECT_EQ(c.runs[3 * 4].swept[0].value, c.runs[0].swept[0].value);
  EXPECT_EQ(c.runs[0].swept[1].value, "5");
  EXPECT_EQ(c.runs[3 * 4].swept[1].value, "10");
  EXPECT_EQ(c.runs[0].scene_name, "default");
  EXPECT_EQ(c.runs.back().scene_name, "straight");
}

// A run's id is its parameters' and nothing else's: the same in another spec that holds
// the run, different when any parameter differs.
TEST(CampaignSpec, RunIdsAreStableAndReadable) {
  const auto ids = [](const std::string& yaml) {
    std::vector<std::string> out;
    for (const auto& r : expand_campaign(parse_campaign_spec(yaml, "s.yaml"), "s.yaml").runs) out.push_back(r.id);
    return out;
  };
  const std::vector<std::string> one = ids("scenes: [default]\nseeds: [4]\ngrid: {controller.max_v: [0.4]}\n");
  ASSERT_EQ(one.size(), 1u);
  // Pinned: the id of a finished run names its folder; a change here orphans every
  // campaign folder made before it.
  EXPECT_EQ(one[0], "default-normal-s4-" + lfsim::core::fnv1a64_hex("scene=default\npreset=normal\nseed=4\nsource=vision\n"
                                                              "detector=refined\nduration=0\nswept controller.max_v=0.4\n")
                                               .substr(0, 8));
  const std::vector<std::string> more =
      ids("# a comment\nscenes: [default]\nseeds: [3, 4]\ngrid: {controller.max_v: [0.4, 0.5]}\n");
  EXPECT_NE(std::find(more.begin(), more.end(), one[0]), more.end());
  EXPECT_NE(ids("scenes: [default]\nseeds: [4]\ngrid: {controller.max_v: [0.45]}\n")[0], one[0]);
  EXPECT_NE(ids("scenes: [default]\nseeds: [4]\nsource: oracle\ngrid: {controller.max_v: [0.4]}\n")[0], one[0]);
}

// docs/campaigns.md carries `lfsim campaign --keys` between markers.
TEST(CampaignSpec, DocsKeyTableIsTheTable) {
  const std::string doc = lfsim::test::read_text(fs::path(LFSIM_SOURCE_DIR) / "docs/campaigns.md");
  const std::string begin = "<!-- campaign-keys -->\n", end = "<!-- /campaign-keys -->";
  const auto b = doc.find(begin);
  ASSERT_NE(b, std::string::npos);
  const auto e = doc.find(end, b);
  ASSERT_NE(e, std::string::npos);
  EXPECT_EQ(doc.substr(b + begin.size(), e - b - begin.size()), lfsim::sim::campaign_keys_markdown());
}

// End to end: two scenes x two seeds, 1 s at 160x120 each.
class CampaignCli : public ::testing::Test {
 protected:
  void SetUp() override {
    std::ofstream(dir_ / "spec.yaml") << "scenes: [" LFSIM_SCENES_DIR "/straight.yaml, default]\n"
                                         "seeds: [1, 2]\nduration: 1\n"
                                         "set: {camera.width: 160, camera.height: 120}\n"
                                         // Lax bounds: 1 s is all settle time.
                                         "criteria: {max_follow_range_rmse_m: 1, min_detection_rate: 0.5, "
                                         "max_position_rmse_m: 0.5}\n";
    std::ofstream(dir_ / "strict.yaml") << "scenes: [" LFSIM_SCENES_DIR "/straight.yaml]\nduration: 1\n"
                                           "set: {camera.width: 160, camera.height: 120}\n"
                                           "criteria: {max_position_rmse_m: 0}\n";
  }
  CliResult lfsim(const std::string& args) { return lfsim::test::run_cli(args, Stderr::kSeparate); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  // The campaign folder's files, the shard count a shard records left out.
  std::map<std::string, std::string> tree(const std::string& name) const {
    auto t = lfsim::test::tree(dir_ / name);
    t.erase("shards");
    return t;
  }
  void resumes_after_sigkill(int jobs);
  lfsim::test::ScratchDir dir_{"lfsim-campaign"};
};

TEST_F(CampaignCli, SameBytesWhateverJobsOrShards) {
  const CliResult one = lfsim("campaign " + path("spec.yaml") + " --quiet --jobs 1 --out " + path("one"));
  ASSERT_EQ(one.code, 0) << one.err;
  EXPECT_NE(one.out.find("4 runs, 4 pass, 0 fail"), std::string::npos) << one.out;
  const auto reference = tree("one");
  for (const char* f : {"spec.yaml", "results.csv", "summary.json", "report.md", "cdf.png", "pass-map.png", "scenes.png"})
    EXPECT_TRUE(reference.count(f)) << f;
  std::size_t runs = 0;
  for (const auto& [name, bytes] : reference) {
    runs += name.ends_with("/metrics.json");
    EXPECT_EQ(bytes.find("wall_seconds"), std::string::npos) << name << " holds a timing";
  }
  EXPECT_EQ(runs, 4u);

  ASSERT_EQ(lfsim("campaign " + path("spec.yaml") + " --quiet --jobs 2 --out " + path("two")).code, 0);
  EXPECT_EQ(tree("two"), reference) << "--jobs 2 changed the bytes";

  for (const char* shard : {"1/2", "0/2"}) {
    const CliResult s = lfsim("campaign " + path("spec.yaml") + " --quiet --shard " + shard + " --out " + path("sharded"));
    ASSERT_EQ(s.code, 0) << s.err;
    EXPECT_FALSE(fs::exists(dir_ / "sharded/results.csv")) << "a shard wrote aggregates";
  }
  const CliResult merged = lfsim("campaign-merge " + path("sharded"));
  ASSERT_EQ(merged.code, 0) << merged.err;
  EXPECT_EQ(tree("sharded"), reference) << "merged shards differ from one process";
}

TEST_F(CampaignCli, MergeNamesMissingRunsAndTheirShard) {
  ASSERT_EQ(lfsim("campaign " + path("spec.yaml") + " --quiet --shard 0/2 --out " + path("half")).code, 0);
  const CliResult r = lfsim("campaign-merge " + path("half"));
  EXPECT_EQ(r.code, 1);
  EXPECT_FALSE(fs::exists(dir_ / "half/results.csv"));
  const Campaign c = expand_campaign(lfsim::sim::load_campaign_spec(path("half/spec.yaml")), path("half/spec.yaml"));
  std::string expected;
  for (const auto& run : c.runs)
    if (run.index % 2 == 1)
      expected += "lfsim campaign-merge: " + path("half") + ": missing run " + run.id + " (shard 1/2)\n";
  std::size_t odd = 0;
  for (const auto& run : c.runs) odd += run.index % 2;
  // Then, by shard, its log (none: not run by Slurm) and how to rerun it.
  expected += "lfsim campaign-merge: shard 1/2: " + std::to_string(odd) + (odd > 1 ? " runs" : " run") +
              " missing (log: none in " + path("half") + "/slurm/logs/)\n" +
              "lfsim campaign-merge: 1 of 2 shards missing; rerun the command with --shard K/2 for each of them, "
              "then this merge again\n";
  EXPECT_EQ(r.err, expected);
  // --shards overrides what the shards recorded.
  EXPECT_NE(lfsim("campaign-merge --shards 4 " + path("half")).err.find("(shard 3/4)"), std::string::npos);
}

TEST_F(CampaignCli, ExitCodesFollowTheVerdict) {
  const CliResult r = lfsim("campaign " + path("strict.yaml") + " --quiet --out " + path("strict"));
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.out.find("1 runs, 0 pass, 1 fail"), std::string::npos) << r.out;
  const std::string csv = lfsim::test::read_text(dir_ / "strict/results.csv");
  EXPECT_NE(csv.find(",1,1,0,1,1,0,position_error_m_rmse "), std::string::npos) << csv;
  // The verdict is the merge's: run again, it makes nothing and says the same.
  EXPECT_EQ(lfsim("campaign-merge " + path("strict")).code, 1);
  std::ofstream(dir_ / "other.yaml") << "scenes: [" LFSIM_SCENES_DIR "/straight.yaml]\nduration: 1\n";
  const CliResult other = lfsim("campaign " + path("other.yaml") + " --quiet --out " + path("strict"));
  EXPECT_EQ(other.code, 2);
  EXPECT_NE(other.err.find("holds a campaign of another spec"), std::string::npos) << other.err;
}

// The processes whose command line names `text` (lfsim's worker processes are forks: they
// have its command line).
std::size_t processes_naming(const std::string& text) {
  std::size_t n = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc", ec)) {
    std::ifstream in(e.path() / "cmdline", std::ios::binary);
    const std::string cmdline((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    n += cmdline.find(text) != std::string::npos && cmdline.find("campaign") != std::string::npos;
  }
  return n;
}

// SIGKILL part-way (no handler runs): the rerun keeps the finished runs, makes the partial
// ones again, and ends with the bytes of a campaign never stopped. With --jobs 2 the
// worker processes die with lfsim.
void CampaignCli::resumes_after_sigkill(int jobs) {
  ASSERT_EQ(lfsim("campaign " + path("spec.yaml") + " --quiet --out " + path("whole")).code, 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    const std::string line = "exec " + lfsim::test::quote(LFSIM_CLI) + " campaign " + lfsim::test::quote(path("spec.yaml")) +
                             " --quiet --jobs " + std::to_string(jobs) + " --out " + lfsim::test::quote(path("killed")) +
                             " >/dev/null 2>&1";
    ::execl("/bin/sh", "sh", "-c", line.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  // Killed once the first run is complete and the second under way.
  const auto finished = [&] {
    std::size_t n = 0;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir_ / "killed/runs", ec))
      n += e.is_directory() && !e.path().string().ends_with(".partial");
    return n;
  };
  for (int i = 0; i < 20000 && finished() < 1; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ::kill(child, SIGKILL);
  int status = 0;
  ::waitpid(child, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the campaign finished before the kill";
  // No worker goes on after lfsim (they get SIGKILL when it dies: give them a moment).
  for (int i = 0; i < 5000 && processes_naming(path("killed")) > 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  ASSERT_EQ(processes_naming(path("killed")), 0u) << "a worker outlived lfsim";
  const std::size_t kept = finished();
  ASSERT_GE(kept, 1u);
  ASSERT_LT(kept, 4u);

  const CliResult rerun = lfsim("campaign " + path("spec.yaml") + " --out " + path("killed"));
  ASSERT_EQ(rerun.code, 0) << rerun.err;
  EXPECT_NE(rerun.err.find(std::to_string(kept) + " already complete"), std::string::npos) << rerun.err;
  EXPECT_EQ(tree("killed"), tree("whole"));
}

// detector: scene gives each run its scene's own detector, so a grid over the identifier's
// kind compares the checker and the tags; with `refined` for all, the tags are not found.
TEST_F(CampaignCli, DetectorSceneRunsEachKindWithItsOwnDetector) {
  const std::string body = "scenes: [" LFSIM_SCENES_DIR "/straight.yaml]\nduration: 2\n"
                           "set: {camera.width: 320, camera.height: 240}\n"
                           "grid: {leader.identifier.kind: [checker, apriltag, aruco]}\n"
                           "criteria: {max_follow_range_rmse_m: 1, min_detection_rate: 0.5, max_position_rmse_m: 0.5}\n";
  std::ofstream(dir_ / "kinds.yaml") << body << "detector: scene\n";
  const CliResult own = lfsim("campaign " + path("kinds.yaml") + " --quiet --jobs 2 --out " + path("kinds"));
  EXPECT_EQ(own.code, 0) << own.err;
  std::ofstream(dir_ / "refined.yaml") << body << "detector: refined\n";
  const CliResult refined = lfsim("campaign " + path("refined.yaml") + " --quiet --jobs 2 --out " + path("refined"));
  EXPECT_EQ(refined.code, 1) << refined.err;
  EXPECT_NE(refined.out.find("3 runs, 1 pass, 2 fail"), std::string::npos) << refined.out;
}

TEST_F(CampaignCli, ResumesAfterSigkill) { resumes_after_sigkill(1); }
TEST_F(CampaignCli, ResumesAfterSigkillOfWorkerProcesses) { resumes_after_sigkill(2); }

}  // namespace
