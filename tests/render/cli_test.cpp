// `lfsim render` end to end: files, labels, determinism, errors.
#include "lfsim/test/cli.hpp"
#include "lfsim/test/files.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

namespace {

namespace fs = std::filesystem;

// `lfsim render ARGS`, output discarded; the exit code.
int run(const std::string& args) {
  return lfsim::test::run_cli("render " + args, lfsim::test::Stderr::kDiscarded).code;
}

using lfsim::test::read_text;

class RenderCli : public ::testing::Test {
 protected:
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  const lfsim::test::ScratchDir dir_{"lfsim-render-cli"};
};

TEST_F(RenderCli, WritesImageAndLabels) {
  ASSERT_EQ(run("--frame 2 --camera ideal --out " + path("a.png") + " --labels " + path("a.json")), 0);
  const std::string png = read_text(path("a.png"));
  ASSERT_GT(png.size(), 8u);
  EXPECT_EQ(png.substr(1, 3), "PNG");
  const nlohmann::json j = nlohmann::json::parse(read_text(path("a.json")));
  EXPECT_EQ(j["frame"].get<int>(), 2);
  EXPECT_EQ(j["camera"]["width"].get<int>(), 640);
  EXPECT_TRUE(j["identifier"]["visible"].get<bool>());
  EXPECT_TRUE(j["camera"]["effects"].is_object());
  EXPECT_FALSE(j["camera"]["effects"].empty());
  // No temporary files left behind.
  int files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_.path())) ++files;
  EXPECT_EQ(files, 2);
}

TEST_F(RenderCli, SameFrameSameBytes) {
  ASSERT_EQ(run("--frame 5 --out " + path("a.png")), 0);
  ASSERT_EQ(run("--frame 5 --out " + path("b.png")), 0);
  ASSERT_EQ(run("--frame 6 --out " + path("c.png")), 0);
  EXPECT_EQ(read_text(path("a.png")), read_text(path("b.png")));
  // The default `normal` preset draws fresh noise per frame.
  EXPECT_NE(read_text(path("a.png")), read_text(path("c.png")));
}

TEST_F(RenderCli, BadInputExitsTwoAndWritesNothing) {
  EXPECT_EQ(run("--time 1 --frame 2 --out " + path("a.png")), 2);
  EXPECT_EQ(run("--out " + path("a.jpg")), 2);
  EXPECT_EQ(run("--camera nonsense --out " + path("a.png")), 2);
  EXPECT_EQ(run("--time -1 --out " + path("a.png")), 2);
  EXPECT_EQ(run(""), 2);
  EXPECT_FALSE(fs::exists(path("a.png")));
}

}  // namespace
