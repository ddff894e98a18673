// Hostile and careless input to the CLI, one row per case: the command, the exit code it
// must give, a fragment of the one line it must print on stderr, and the files it must not
// leave behind. Every row has failed once (docs/errors.md states the policy).
#include "lfsim/test/cli.hpp"
#include "lfsim/test/files.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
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
    std::ofstream(dir_ / "overflow.json") << R"({"format": "lfsim-calibration", "version": 1, "m": [1e999]})";
    std::ofstream(dir_ / "grid-list-key.yaml") << "[a]: 1\n";
    std::ofstream(dir_ / "grid-map-detector.yaml") << "detectors: [paper, {refined: 1}]\n";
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
      // Fuzzed inputs (docs/fuzzing.md): a number beyond a double in a calibration file; grid
      // files with a list for a key or a detector, or without an end.
      {"measure --calibration overflow.json 1 2", 2, "overflow.json: not valid JSON: [json.exception.out_of_range.406] number overflow parsing '1e999'", {}},
      {"stress --grid grid-list-key.yaml --out st", 2, "grid-list-key.yaml:1: a key is a name", {"st"}},
      {"stress --grid grid-map-detector.yaml --out st", 2, "grid-map-detector.yaml:1: detectors: expected names", {"st"}},
      {"stress --grid /dev/zero --out st", 2, "/dev/zero: grid file larger than 1048576 bytes", {"st"}},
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

}  // namespace
