// `lfsim sim` end to end: outputs, exit codes, determinism of the written trajectory.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "lfsim/test/cli.hpp"
#include "lfsim/test/files.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

namespace {

using ::testing::HasSubstr;

using lfsim::test::CliResult;
using lfsim::test::read_text;
using lfsim::test::run_cli;

const std::string kScenes = std::string(LFSIM_SOURCE_DIR) + "/scenes/";

TEST(CliSim, WritesTheTrajectoryAtTheCameraRate) {
  const lfsim::test::ScratchDir dir("lfsim-cli-sim");
  const auto a = dir / "a.csv", b = dir / "b.csv";
  const CliResult r = run_cli("sim " + kScenes + "arc.yaml --duration 2 --out " + a.string() + " --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["steps"], 480);
  EXPECT_EQ(j["sim_seconds"], 2.0);
  EXPECT_EQ(j["collisions"], 0);
  EXPECT_TRUE(j.contains("wall_seconds"));
  const std::string csv = read_text(a);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "t,leader_x,leader_y,leader_theta,follower_x,follower_y,follower_theta,rel_x,rel_y");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 61);  // header + frames 0..60 at 30 Hz
  ASSERT_EQ(run_cli("sim " + kScenes + "arc.yaml --duration 2 --out " + b.string()).code, 0);
  EXPECT_EQ(csv, read_text(b));  // same scene and seed, same bytes
  EXPECT_FALSE(std::filesystem::exists(a.string() + ".tmp"));
}

TEST(CliSim, BadInputIsOneLineAndExitTwo) {
  struct Case {
    std::string args, expect;
  };
  const Case cases[] = {
      {"sim " + kScenes + "nope.yaml", "nope.yaml: cannot open scene file"},
      {"sim --set leader.mass_kg=-1", "--set: leader.mass_kg: value -1 out of range"},
      {"sim --set bogus=1", "--set: bogus: unknown key"},
      {"sim --set novalue", "expected key.path=value"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const CliResult r = run_cli(c.args);
    EXPECT_EQ(r.code, 2);
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
    EXPECT_THAT(r.out, HasSubstr("lfsim sim: "));
    EXPECT_THAT(r.out, HasSubstr(c.expect));
  }
}

}  // namespace
