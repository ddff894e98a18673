// `lfsim sim` end to end: outputs, exit codes, determinism of the written trajectory.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <sys/wait.h>

namespace {

using ::testing::HasSubstr;

struct Result {
  int code = -1;
  std::string out;  // stdout and stderr together
};

Result run(const std::string& args) {
  Result r;
  const std::string cmd = std::string(LFSIM_CLI) + " " + args + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return r;
  std::array<char, 4096> buf{};
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

const std::string kScenes = std::string(LFSIM_SOURCE_DIR) + "/scenes/";

TEST(CliSim, WritesTheTrajectoryAtTheCameraRate) {
  const auto dir = std::filesystem::temp_directory_path() / "lfsim_cli_sim";
  std::filesystem::create_directories(dir);
  const auto a = dir / "a.csv", b = dir / "b.csv";
  const Result r = run("sim " + kScenes + "arc.yaml --duration 2 --out " + a.string() + " --json");
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["steps"], 480);
  EXPECT_EQ(j["sim_seconds"], 2.0);
  EXPECT_EQ(j["collisions"], 0);
  EXPECT_TRUE(j.contains("wall_seconds"));
  const std::string csv = slurp(a);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "t,leader_x,leader_y,leader_theta,follower_x,follower_y,follower_theta,rel_x,rel_y");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 61);  // header + frames 0..60 at 30 Hz
  ASSERT_EQ(run("sim " + kScenes + "arc.yaml --duration 2 --out " + b.string()).code, 0);
  EXPECT_EQ(csv, slurp(b));  // same scene and seed, same bytes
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
    const Result r = run(c.args);
    EXPECT_EQ(r.code, 2);
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
    EXPECT_THAT(r.out, HasSubstr("lfsim sim: "));
    EXPECT_THAT(r.out, HasSubstr(c.expect));
  }
}

}  // namespace
