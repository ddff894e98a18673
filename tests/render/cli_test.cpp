// `lfsim render` end to end: files, labels, determinism, errors.
#include "lfsim/test/cli.hpp"
#include "lfsim/test/files.hpp"
#include "lfsim/sim/render/renderer.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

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

// `env SETTINGS lfsim ARGS` (stderr apart): the CLI under a chosen environment.
lfsim::test::CliResult run_with_env(const std::string& env, const std::string& args) {
  return lfsim::test::run_program("env", env + " " + lfsim::test::quote(LFSIM_CLI) + " " + args,
                                  lfsim::test::Stderr::kSeparate);
}

// The back-end that drew is in the labels and in a run's metrics.json, and the same
// one both times (auto decides the same way in every process).
TEST_F(RenderCli, LabelsAndRunMetricsNameTheBackEnd) {
  ASSERT_EQ(run("--frame 1 --out " + path("a.png") + " --labels " + path("a.json")), 0);
  const std::string backend = nlohmann::json::parse(read_text(path("a.json")))["render"]["backend"];
  EXPECT_TRUE(backend == "egl" || backend == "osmesa") << backend;
  const lfsim::test::CliResult r = run_with_env("-u LP_NUM_THREADS", "run --duration 0.2 --out " + path("run"));
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json m = nlohmann::json::parse(read_text(path("run/metrics.json")));
  EXPECT_EQ(m["render"]["backend"], backend);
  EXPECT_NE(r.out.find("render back-end " + backend), std::string::npos) << r.out;
  // One renderer: 0 threads on a machine of few cores, llvmpipe's default on more.
  const nlohmann::json& threads = m["render"]["threads"];
  if (std::thread::hardware_concurrency() <= lfsim::sim::kFewCores) {
    EXPECT_EQ(threads["lp_num_threads"], "0");
    EXPECT_EQ(threads["chosen_by"], "lfsim");
  } else {
    EXPECT_TRUE(threads["lp_num_threads"].is_null());
  }
}

// The camera model's threads follow the same rule: one run gets min(2, cores), with
// the choice in metrics.json and the summary; a run the user sized keeps their count.
TEST_F(RenderCli, RunChoosesAndRecordsTheCameraThreads) {
  const lfsim::test::CliResult r =
      run_with_env("-u LFSIM_CAMERA_THREADS", "run --duration 0.2 --out " + path("run"));
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json m = nlohmann::json::parse(read_text(path("run/metrics.json")));
  const nlohmann::json& threads = m["camera_model"]["threads"];
  const int expected = std::min(2u, std::max(1u, std::thread::hardware_concurrency()));
  EXPECT_EQ(threads["count"], expected);
  EXPECT_EQ(threads["chosen_by"], "lfsim");
  EXPECT_NE(r.out.find("camera threads " + std::to_string(expected) + " (lfsim: one run on"), std::string::npos)
      << r.out;

  const lfsim::test::CliResult user =
      run_with_env("LFSIM_CAMERA_THREADS=3", "run --duration 0.2 --out " + path("run3"));
  ASSERT_EQ(user.code, 0) << user.err;
  const nlohmann::json m3 = nlohmann::json::parse(read_text(path("run3/metrics.json")));
  EXPECT_EQ(m3["camera_model"]["threads"]["count"], 3);
  EXPECT_EQ(m3["camera_model"]["threads"]["chosen_by"], "user");
  EXPECT_NE(user.out.find("camera threads 3 (set by the user)"), std::string::npos) << user.out;
  // The thread count changes the wall time only: the same frame records.
  EXPECT_EQ(read_text(path("run/frames.csv")), read_text(path("run3/frames.csv")));
}

// A count outside 1..64 is bad input: exit 2, the variable and its value named, no output.
TEST_F(RenderCli, RunRefusesABadCameraThreadCount) {
  for (const char* value : {"0", "65", "two", "2x", ""}) {
    SCOPED_TRACE(value);
    const lfsim::test::CliResult r =
        run_with_env(std::string("LFSIM_CAMERA_THREADS=") + value, "run --duration 0.2 --out " + path("bad"));
    EXPECT_EQ(r.code, 2) << r.out << r.err;
    EXPECT_NE(r.err.find(std::string("LFSIM_CAMERA_THREADS='") + value + "': allowed an integer 1..64"),
              std::string::npos)
        << r.err;
    EXPECT_FALSE(fs::exists(path("bad/metrics.json")));
  }
}

// A value the user set is kept and reported as theirs.
TEST_F(RenderCli, RunKeepsTheUsersThreadCount) {
  const lfsim::test::CliResult r = run_with_env("LP_NUM_THREADS=1", "run --duration 0.2 --out " + path("run"));
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json m = nlohmann::json::parse(read_text(path("run/metrics.json")));
  EXPECT_EQ(m["render"]["threads"]["lp_num_threads"], "1");
  EXPECT_EQ(m["render"]["threads"]["chosen_by"], "user");
  EXPECT_NE(r.out.find("LP_NUM_THREADS 1 (set by the user)"), std::string::npos) << r.out;
}

// Without any EGL vendor library (glvnd finds none), auto falls back to OSMesa, and the
// labels say so.
TEST_F(RenderCli, AutoFallsBackToOsmesaWithoutEgl) {
  const std::vector<std::string>& built = lfsim::sim::built_render_backends();
  if (std::find(built.begin(), built.end(), "osmesa") == built.end()) GTEST_SKIP() << "OSMesa not built in";
  const lfsim::test::CliResult r = run_with_env("__EGL_VENDOR_LIBRARY_FILENAMES=/nonexistent",
                                                "render --frame 1 --out " + path("a.png") + " --labels " + path("a.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(nlohmann::json::parse(read_text(path("a.json")))["render"]["backend"], "osmesa");
}

// LFSIM_EGL_PLATFORM=device takes the EGL device platform (EGL_EXT_platform_device), the
// path a GPU's driver is reached by; on a machine without a GPU the first device is Mesa's
// software one, so the same llvmpipe draws the same bytes as through the surfaceless
// platform. The platform is in the labels; a value not known is bad input, not a back-end
// that fails (which auto would hide by falling back to OSMesa).
TEST_F(RenderCli, EglDevicePlatformDrawsTheSameBytesAndIsRecorded) {
  const std::vector<std::string>& built = lfsim::sim::built_render_backends();
  if (std::find(built.begin(), built.end(), "egl") == built.end()) GTEST_SKIP() << "EGL not built in";
  const std::string args = "render --frame 3 --camera ideal --out ";
  const lfsim::test::CliResult s =
      run_with_env("LFSIM_EGL_PLATFORM=surfaceless", args + path("s.png") + " --labels " + path("s.json"));
  ASSERT_EQ(s.code, 0) << s.err;
  const lfsim::test::CliResult d =
      run_with_env("LFSIM_EGL_PLATFORM=device", args + path("d.png") + " --labels " + path("d.json"));
  ASSERT_EQ(d.code, 0) << d.err;
  const nlohmann::json ls = nlohmann::json::parse(read_text(path("s.json")));
  const nlohmann::json ld = nlohmann::json::parse(read_text(path("d.json")));
  EXPECT_EQ(ls["render"]["backend"], "egl");
  EXPECT_EQ(ls["render"]["platform"], "surfaceless");
  EXPECT_EQ(ld["render"]["backend"], "egl");
  EXPECT_EQ(ld["render"]["platform"], "device");
  // Where a GPU may be the first device its bytes are its own.
  if (!fs::exists("/dev/dri")) {
    EXPECT_EQ(read_text(path("s.png")), read_text(path("d.png")));
  }
  const lfsim::test::CliResult bad = run_with_env("LFSIM_EGL_PLATFORM=gpu", args + path("b.png"));
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.err.find("LFSIM_EGL_PLATFORM: 'gpu' unknown (allowed auto, device, surfaceless)"), std::string::npos)
      << bad.err;
  EXPECT_FALSE(fs::exists(path("b.png")));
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
