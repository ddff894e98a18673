// Hostile and careless input to the CLI, one row per case: the command, the exit code it
// must give, a fragment of the one line it must print on stderr, and the files it must not
// leave behind. Every row has failed once (docs/errors.md states the policy).
#include "lfsim/test/cli.hpp"
#include "lfsim/test/files.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

// Runs `lfsim ARGS` in `dir` (ARGS may redirect stdout; otherwise it is discarded).
lfsim::test::CliResult run(const fs::path& dir, const std::string& args) {
  std::string line = args;
  if (args.find('>') == std::string::npos) line.append(" >/dev/null");
  const fs::path cwd = fs::current_path();
  fs::current_path(dir);
  const lfsim::test::CliResult r = lfsim::test::run_cli(line, lfsim::test::Stderr::kSeparate);
  fs::current_path(cwd);
  return r;
}

struct Case {
  const char* args;
  int code;
  const char* fragment;                // expected in the single stderr line
  std::vector<const char*> not_left;   // paths relative to the scratch folder
};

class BadInput : public testing::Test {
 protected:
  void SetUp() override {
    fs::create_directories(dir_ / "d.yaml");
    std::ofstream(dir_ / "deep.json") << std::string(100000, '[') << std::string(100000, ']');
    std::ofstream(dir_ / "grid.yaml") << "quick: true\nangles: [0, 95]\n";
    // Values the docs forbid and the messages that must name them.
    std::ofstream(dir_ / "dup.json") << R"({"format": "lfsim-calibration", "version": 1, "m": [1, 0, 0, 0, 1, 0, 0, 0],)"
                                     << R"( "m": [2, 0, 0, 0, 1, 0, 0, 0], "depth_sign": 1})";
    std::ofstream(dir_ / "huge_m.json") << R"({"format": "lfsim-calibration", "version": 1,)"
                                        << R"( "m": [1e308, 0, 0, 0, 1, 0, 0, 0], "depth_sign": 1})";
    {
      std::ofstream csv(dir_ / "huge.csv");
      csv << "x,y,u,v\n";
      for (int i = 0; i < 25; ++i) csv << 0.1 * (i % 5) << ',' << 0.5 + 0.1 * (i / 5) << ',' << 10 * i << ',' << 7 * i << '\n';
      csv << "1e308,1,2,3\n";
    }
    std::ofstream(dir_ / "binary.csv") << "x,y,u,v\n1,2,3,\xff\xfe\x01zz\n";
  }
  lfsim::test::ScratchDir scratch_{"lfsim-bad-input"};
  const fs::path& dir_ = scratch_.path();
};

TEST_F(BadInput, EachCaseExitsWithItsCodeAndOneLine) {
  const Case cases[] = {
      {"measure --calibration deep.json 1 2", 2, "deep.json: not a calibration file: arrays and objects nested deeper", {}},
      {"sim d.yaml", 2, "lfsim sim: d.yaml: is a directory (scene file expected)", {}},
      {"render d.yaml --out a.png", 2, "d.yaml: is a directory (scene file expected)", {"a.png"}},
      {"dataset d.yaml --count 1 --out ds", 2, "d.yaml: is a directory", {"ds"}},
      {"sim /dev/zero", 2, "/dev/zero: scene file larger than 67108864 bytes", {}},
      {"calibrate /dev/zero", 2, "/dev/zero: correspondence file larger than", {}},
      {"render --frame 100000000 --out a.png", 2, "--frame 100000000: past the end of scene default", {"a.png"}},
      {"render --set duration=1 --frame 30 --out b.png", 2, "frames 0..29 at 30 Hz", {"b.png"}},
      {"sim --duration nan", 2, "lfsim sim: --duration: 'nan' is not a finite number", {}},
      {"render --time nan --out x.png", 2, "lfsim render: --time: 'nan' is not a finite number", {"x.png"}},
      {"dataset --seed -1 --count 1 --out ds", 2, "--seed: '-1' is negative", {"ds"}},
      {"dataset --count -5 --out ds", 2, "--count: '-5' is negative", {"ds"}},
      {"sim --duration -1", 2, "lfsim sim: --duration:", {}},
      {"sim --duration 0.1 >/dev/full", 1, "lfsim sim: cannot write standard output", {}},
      {"stress --grid grid.yaml --out st", 2, "lfsim stress: grid.yaml:2: angles: 95 is outside the allowed range", {"st"}},
      {"stress --grid d.yaml --out st", 2, "lfsim stress: --grid:", {"st"}},
      {"scene-keys nosuch", 2, "lfsim scene-keys: section: nosuch not in {world,", {}},
      // Values the docs forbid, and messages that blamed the wrong place.
      {"sim --duration 1 --set controller.miss_tolerance_s=0.01", 2,
       "--set: controller.miss_tolerance_s: value 0.01 <= the camera period 1/camera.rate_hz", {}},
      {"stress --samples 0 --out st", 2, "lfsim stress: --samples: Value 0 not in range 1 to 10000", {"st"}},
      {"stress --negatives 0 --out st", 2, "lfsim stress: --negatives: Value 0 not in range 1 to 10000", {"st"}},
      {"render --camera '' --out a.png", 2, "lfsim render: --camera: empty preset name", {"a.png"}},
      {"calibrate huge.csv --plane-height -5 --out c.json", 2, "--plane-height -5: out of range (allowed 0 .. 10 m", {"c.json"}},
      {"measure --calibration huge_m.json --sigma-px 1e308 1 2", 2, "--sigma-px 1e+308: out of range (allowed 0 .. 1000 px)", {}},
      {"sim --duration 1 --set world..size=[4,4]", 2, "--set world..size: empty key after '.' at character 7", {}},
      {"sim --duration 1 --set world.size.=[4,4]", 2, "--set world.size.: empty key after the last '.' at character 11", {}},
      {"sim --duration 1 --set 'world.size[0=3'", 2, "--set world.size[0: '[' without a closing ']' at character 11", {}},
      {"sim --duration 1 --set 'world.size[0]=0.01'", 2, "lfsim sim: --set: world.size: element 0 = 0.01 out of range (allowed in [0.5, 1000])", {}},
      {"sim --duration 1 --set 'world.obstacles[5].radius=1'", 2,
       "--set world.obstacles[5].radius: index 5 out of range: world.obstacles has 0 entries", {}},
      {"measure --calibration dup.json 1 2", 2, "dup.json: key \"m\" given twice", {}},
      {"measure --calibration huge_m.json 1 2", 2, "huge_m.json: key 'm[0]': 1e+308 out of range (allowed |m| <= 1e9)", {}},
      {"calibrate huge.csv", 2, "huge.csv:27: column 'x': \"1e308\" out of range (allowed |value| <= 1e6", {}},
      {"calibrate binary.csv", 2, "binary.csv:2: column 'v': \"\\ufffd", {}},
      {"calibrate d.yaml", 2, "d.yaml: is a directory", {}},
      {"measure --calibration d.yaml 1 2", 2, "d.yaml: is a directory", {}},
      {"sim --duration 1 --set follower.camera.height_m=0.15", 2,
       "--set: follower.camera.height_m: value 0.15 is the identifier's height (leader.identifier.centre_height_m = 0.15)", {}},
      {"dataset --count 1 --format webdataset --shard-size 8589934592 --out ds", 2,
       "--shard-size 8589934592 out of range (allowed 1000000..8589934591 bytes", {"ds"}},
      {"run --duration 0 --out r", 2, "lfsim run: --duration 0: allowed > 0 .. 1e5 s", {"r"}},
      {"dataset --count 1 --jobs 0 --out ds", 2, "lfsim dataset: --jobs: Value 0 not in range 1 to 1024", {"ds"}},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const lfsim::test::CliResult r = run(dir_, c.args);
    EXPECT_EQ(r.code, c.code);
    EXPECT_NE(r.err.find(c.fragment), std::string::npos) << r.err;
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "not one line: " << r.err;
    for (const char* p : c.not_left) EXPECT_FALSE(fs::exists(dir_ / p)) << p;
  }
}

// Dataset identity: a dataset made from one scene may not be resumed or sharded from
// another; comments do not count; a hand-mixed directory is not sound.
class DatasetIdentity : public testing::Test {
 protected:
  void SetUp() override {
    fs::copy_file(fs::path(LFSIM_SCENES_DIR) / "default.yaml", dir_ / "s.yaml");
    ASSERT_EQ(run(dir_, "dataset s.yaml --count 2 --shard 0/2 --quiet --out ds").code, 0);
  }
  // Rewrites `hfov_deg: 60` in s.yaml as `replacement`.
  void edit_fov(const std::string& replacement) {
    std::ifstream in(dir_ / "s.yaml");
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto at = text.find("hfov_deg: 60\n");
    ASSERT_NE(at, std::string::npos) << "scenes/default.yaml no longer sets camera.hfov_deg: 60";
    text.replace(at, std::string("hfov_deg: 60").size(), replacement);
    std::ofstream(dir_ / "s.yaml") << text;
  }
  lfsim::test::ScratchDir scratch_{"lfsim-dataset-identity"};
  const fs::path& dir_ = scratch_.path();
};

TEST_F(DatasetIdentity, ShardWithOtherIntrinsicsIsRefused) {
  const auto r = run(dir_, "dataset s.yaml --count 2 --shard 1/2 --quiet --out ds --set camera.hfov_deg=70");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("lfsim dataset: ds/dataset.json: directory holds dataset identity "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(", this run makes identity "), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "ds/labels/000000001.json"));
}

TEST_F(DatasetIdentity, ResumeAfterEditingTheSceneIsRefused) {
  edit_fov("hfov_deg: 70");
  const auto r = run(dir_, "dataset s.yaml --count 2 --quiet --out ds");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("directory holds dataset identity"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir_ / "ds/labels/000000001.json"));
}

TEST_F(DatasetIdentity, CommentAndSpellingEditsAreTheSameScene) {
  edit_fov("hfov_deg:   60.0   # the same value, spelt otherwise");
  const auto r = run(dir_, "dataset s.yaml --count 2 --shard 1/2 --quiet --out ds");
  EXPECT_EQ(r.code, 0) << r.err;
  const auto check = run(dir_, "dataset-check ds >check.txt");
  EXPECT_EQ(check.code, 0);
}

TEST_F(DatasetIdentity, HandMixedDatasetIsNotSound) {
  ASSERT_EQ(run(dir_, "dataset s.yaml --count 2 --shard 1/2 --quiet --out other --set camera.hfov_deg=70").code, 0);
  for (const char* f : {"images/000000001.png", "labels/000000001.json"})
    fs::copy_file(dir_ / "other" / f, dir_ / "ds" / f);
  const auto r = run(dir_, "dataset-check ds >check.txt");
  EXPECT_EQ(r.code, 1);
  std::ifstream in(dir_ / "check.txt");
  const std::string out((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(out.find("ds/labels/000000001.json: dataset_identity "), std::string::npos) << out;
  EXPECT_NE(out.find("(a mixed dataset)"), std::string::npos) << out;
}

}  // namespace
