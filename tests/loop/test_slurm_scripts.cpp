// `--slurm --dry-run` and the merge steps without a cluster: the sbatch scripts a command
// writes, run by hand as Slurm would run them (task i with SLURM_ARRAY_TASK_ID=i, then
// the merge), give the bytes of a local run; a missing shard is named with its log and the
// command that resubmits it. The same on a real cluster: the `slurm` ctest label.
#include "lfsim/test/cli.hpp"
#include "lfsim/test/files.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

namespace {

namespace fs = std::filesystem;
using lfsim::test::CliResult;
using lfsim::test::quote;
using lfsim::test::Stderr;

constexpr const char* kSmall = " --set camera.width=160 --set camera.height=120 ";

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Every file under `a` has the same bytes under `b`, and `b` holds no other (its slurm/
// folder aside).
void expect_same_tree(const fs::path& a, const fs::path& b) {
  std::size_t files = 0;
  for (const auto& e : fs::recursive_directory_iterator(a)) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), a);
    SCOPED_TRACE(rel.string());
    ASSERT_TRUE(fs::exists(b / rel));
    EXPECT_EQ(read(e.path()), read(b / rel));
    ++files;
  }
  for (const auto& e : fs::recursive_directory_iterator(b)) {
    const fs::path rel = fs::relative(e.path(), b);
    if (e.is_regular_file() && *rel.begin() != "slurm") {
      EXPECT_TRUE(fs::exists(a / rel)) << "extra " << rel;
    }
  }
  EXPECT_GT(files, 0u);
}

CliResult bash(const fs::path& script, const std::string& env = "") {
  return lfsim::test::run_program("/usr/bin/env", env + " bash " + quote(script.string()), Stderr::kSeparate);
}

class SlurmScripts : public ::testing::Test {
 protected:
  // A space: every path in the scripts must be quoted for the shell (the `slurm` cases add
  // a single quote).
  const lfsim::test::ScratchDir dir_{"lfsim-slurm scripts"};
};

TEST_F(SlurmScripts, DryRunWritesScriptsThatMakeTheLocalDataset) {
  const fs::path out = dir_ / "coco out";
  const std::string args = "dataset --count 5 --jobs 1 --quiet --format coco --out " + quote(out.string()) + kSmall;
  const CliResult d = lfsim::test::run_cli(
      args + " --slurm --array-size 2 --sbatch=--partition=debug --dry-run --sbatch=--time=5", Stderr::kSeparate);
  ASSERT_EQ(d.code, 0) << d.err;
  const fs::path array = out / "slurm" / "array.sbatch", merge = out / "slurm" / "merge.sbatch";
  EXPECT_EQ(d.out, "sbatch --parsable " + quote(array.string()) + "\nsbatch --parsable --dependency=afterok:ARRAY_JOB_ID " +
                       quote(merge.string()) + "\n");
  EXPECT_FALSE(fs::exists(out / "dataset.json")) << "a dry run makes no sample";
  const std::string script = read(array);
  for (const std::string& line :
       {std::string("#SBATCH --array=0-1\n"), std::string("#SBATCH --partition=debug\n"),
        std::string("#SBATCH --time=5\n"),
        "#SBATCH --output=\"" + (out / "slurm" / "logs" / "%A_%a.out").string() + "\"\n",
        "exec " + fs::canonical(LFSIM_CLI).string() + " dataset --count 5",
        std::string(" --shard \"${SLURM_ARRAY_TASK_ID}/2\"\n")}) {
    SCOPED_TRACE(line);
    EXPECT_NE(script.find(line), std::string::npos) << script;
  }
  for (const char* flag : {" --slurm", " --dry-run", " --array-size", " --sbatch"})
    EXPECT_EQ(script.find(flag), std::string::npos) << flag << " reached the tasks: " << script;
  EXPECT_NE(read(merge).find(" dataset-merge " + quote(out.string()) + " --shards 2\n"), std::string::npos)
      << read(merge);

  // Shard 0 alone: the merge names shard 1, its (absent) log and the resubmit command.
  ASSERT_EQ(bash(array, "SLURM_ARRAY_TASK_ID=0").code, 0);
  const CliResult early = bash(merge);
  EXPECT_EQ(early.code, 1);
  EXPECT_NE(early.err.find("lfsim dataset-merge: shard 1/2: 2 samples missing (1, 3) (log: none in " +
                           (out / "slurm" / "logs").string() + "/)"),
            std::string::npos)
      << early.err;
  EXPECT_NE(early.err.find("1 of 2 shards missing; resubmit only them, then the merge: sbatch "
                           "--dependency=afterok:$(sbatch --parsable --array=1 " +
                           quote(array.string()) + ") " + quote(merge.string()) + "\n"),
            std::string::npos)
      << early.err;
  // A log of task 1 (as Slurm names them: ARRAYID_TASK.out) is the one named.
  std::ofstream(out / "slurm" / "logs" / "17_1.out") << "task 1 failed\n";
  EXPECT_NE(bash(merge).err.find("(log: " + (out / "slurm" / "logs" / "17_1.out").string() + ")"), std::string::npos);

  ASSERT_EQ(bash(array, "SLURM_ARRAY_TASK_ID=1").code, 0);
  const CliResult merged = bash(merge);
  EXPECT_EQ(merged.code, 0) << merged.err;
  const fs::path local = dir_ / "local";
  ASSERT_EQ(lfsim::test::run_cli(
                "dataset --count 5 --jobs 1 --quiet --format coco --out " + quote(local.string()) + kSmall).code,
            0);
  expect_same_tree(local, out);
}

TEST_F(SlurmScripts, StressShardsMergeToTheLocalRun) {
  const std::string grid =
      " --quick --samples 2 --negatives 1 --photo-samples 0 --detectors refined --casts 1,2 --illuminations 1 "
      "--temperatures 5500 --noises 30 --blurs 0 --jpegs 100 --distances 1 --angles 0 --appearances white-primary "
      "--backgrounds enclosure" +
      std::string(kSmall);
  const fs::path local = dir_ / "local", sharded = dir_ / "sharded";
  ASSERT_EQ(lfsim::test::run_cli("stress" + grid + "--out " + quote(local.string()), Stderr::kDiscarded).code, 0);
  for (int k = 0; k < 2; ++k)
    ASSERT_EQ(lfsim::test::run_cli("stress" + grid + "--out " + quote(sharded.string()) + " --shard " +
                                       std::to_string(k) + "/2",
                                   Stderr::kDiscarded)
                  .code,
              0);
  fs::rename(sharded / "shards" / "stress-1-of-2.json", dir_ / "held.json");
  const CliResult early = lfsim::test::run_cli("stress-merge " + quote(sharded.string()) + " --shards 2", Stderr::kSeparate);
  EXPECT_EQ(early.code, 1);
  EXPECT_NE(early.err.find("lfsim stress-merge: shard 1/2: no " + (sharded / "shards" / "stress-1-of-2.json").string()),
            std::string::npos)
      << early.err;
  EXPECT_NE(early.err.find("rerun the command with --shard K/2 for each of them"), std::string::npos) << early.err;
  EXPECT_FALSE(fs::exists(sharded / "results.csv"));
  fs::rename(dir_ / "held.json", sharded / "shards" / "stress-1-of-2.json");

  const CliResult merged = lfsim::test::run_cli("stress-merge " + quote(sharded.string()), Stderr::kSeparate);
  ASSERT_EQ(merged.code, 0) << merged.err;
  for (const char* f : {"results.csv", "transfer.csv", "heatmap-refined.png"}) {  // (the photo rate: slurm.stress)
    SCOPED_TRACE(f);
    EXPECT_EQ(read(local / f), read(sharded / f));
  }
  // summary.json and report.md: the same but for the wall time (the shards' sum when merged).
  const auto without_seconds = [](const std::string& s) {
    static const std::regex seconds("(\"seconds\": )[0-9.e+-]+|( cells, )[0-9.]+ s\\.");
    return std::regex_replace(s, seconds, "$1$2S");
  };
  EXPECT_EQ(without_seconds(read(local / "summary.json")), without_seconds(read(sharded / "summary.json")));
  EXPECT_EQ(without_seconds(read(local / "report.md")), without_seconds(read(sharded / "report.md")));
}

// Submission through a stand-in sbatch on PATH that records its arguments: the array
// first, then the merge after it; sbatch missing or refusing is failed work, one line.
TEST_F(SlurmScripts, SubmitsTheArrayThenTheMergeAfterIt) {
  const fs::path bin = dir_ / "bin", calls = dir_ / "calls.txt";
  fs::create_directories(bin);
  std::ofstream(bin / "sbatch") << "#!/bin/sh\necho \"$*\" >> " << quote(calls.string())
                                << "\nif [ -n \"$SBATCH_FAIL\" ]; then echo 'sbatch: error: invalid partition' >&2; "
                                   "exit 1; fi\necho $((40 + $(wc -l < "
                                << quote(calls.string()) << ")))\n";
  fs::permissions(bin / "sbatch", fs::perms::owner_all);
  const fs::path out = dir_ / "st";
  const std::string cmd = quote(LFSIM_CLI) + " stress --quick --out " + quote(out.string()) + " --slurm --array-size 3";
  const CliResult r = lfsim::test::run_program("/usr/bin/env", "PATH=" + quote(bin.string()) + ":/usr/bin:/bin " + cmd,
                                               Stderr::kSeparate);
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path array = out / "slurm" / "array.sbatch", merge = out / "slurm" / "merge.sbatch";
  EXPECT_EQ(r.out, "array job 41 (3 tasks): " + array.string() + "\nmerge job 42 (after array job 41 succeeds): " +
                       merge.string() + "\nlogs: " + (out / "slurm" / "logs").string() + "\n");
  EXPECT_EQ(read(calls), "--parsable " + array.string() + "\n--parsable --dependency=afterok:41 " + merge.string() + "\n");
  EXPECT_NE(read(merge).find(" stress-merge " + quote(out.string()) + " --shards 3\n"), std::string::npos);
  EXPECT_TRUE(fs::is_directory(out / "slurm" / "logs")) << "Slurm does not create the log folder";

  const CliResult refused = lfsim::test::run_program(
      "/usr/bin/env", "SBATCH_FAIL=1 PATH=" + quote(bin.string()) + ":/usr/bin:/bin " + cmd, Stderr::kSeparate);
  EXPECT_EQ(refused.code, 1);
  EXPECT_EQ(refused.err, "lfsim stress: sbatch " + array.string() + " failed (exit 1): sbatch: error: invalid partition\n");
  const CliResult missing =
      lfsim::test::run_program("/usr/bin/env", "PATH=" + quote((dir_ / "none").string()) + " " + cmd, Stderr::kSeparate);
  EXPECT_EQ(missing.code, 1);
  EXPECT_EQ(missing.err, "lfsim stress: sbatch: not found on PATH (Slurm's client commands are needed; docs/scaling.md)\n");
}

}  // namespace
