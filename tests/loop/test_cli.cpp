// The CLI's closed-loop, calibration, dataset and stress commands end to end, at 160x120
// or 320x240 so that each case takes seconds.
#include "lfsim/harness/calibrate_sim.hpp"
#include "lfsim/harness/simulation.hpp"
#include "lfsim/test/cli.hpp"
#include "lfsim/test/files.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <unistd.h>

namespace {

namespace fs = std::filesystem;

using lfsim::test::CliResult;
using lfsim::test::Stderr;

// JSON output is read from stdout alone (sanitizer builds print their own statistics on
// stderr at exit).
CliResult lfsim(const std::string& args, Stderr stderr_to = Stderr::kMerged) {
  return lfsim::test::run_cli(args, stderr_to);
}

constexpr const char* kSmall = " --set camera.width=320 --set camera.height=240 ";

class Cli : public ::testing::Test {
 protected:
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  const lfsim::test::ScratchDir dir_{"lfsim-loop-cli"};
};

TEST_F(Cli, RunWritesEveryOutputAndPrintsMetrics) {
  const CliResult r = lfsim("run --duration 4 --json --video --out " + path("out") + kSmall, Stderr::kDiscarded);
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json m = nlohmann::json::parse(r.out);
  for (const char* key : {"frames", "sim_seconds", "wall_seconds", "realtime_factor", "detection_rate",
                          "centre_error_px_median", "position_error_m_rmse", "range_error_m_rmse",
                          "bearing_error_deg_rmse", "follow_range_error_m_rmse", "max_lost_seconds",
                          "reacquisitions", "collisions", "leader_lost"}) {
    SCOPED_TRACE(key);
    EXPECT_TRUE(m.contains(key));
  }
  EXPECT_EQ(m["frames"], 120);
  for (const char* f : {"metrics.json", "frames.csv", "trajectory.png", "errors.png", "video.avi"}) {
    SCOPED_TRACE(f);
    EXPECT_GT(fs::file_size(dir_ / "out" / f), 0u);
  }
  std::ifstream csv(dir_ / "out" / "frames.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("t,true_x,true_y,meas_x,meas_y,det_u,det_v,true_u,true_v,found,cmd_v,cmd_omega", 0), 0u);
  int rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 120);
  for (const auto& e : fs::directory_iterator(dir_ / "out"))
    EXPECT_EQ(e.path().string().find(".tmp"), std::string::npos) << e.path();
}

TEST_F(Cli, RunIsDeterministic) {
  ASSERT_EQ(lfsim("run --duration 2 --out " + path("a") + kSmall).code, 0);
  ASSERT_EQ(lfsim("run --duration 2 --out " + path("b") + kSmall).code, 0);
  EXPECT_EQ(lfsim::test::read_text(dir_ / "a" / "frames.csv"), lfsim::test::read_text(dir_ / "b" / "frames.csv"));
}

TEST_F(Cli, BadInputIsOneLineAndExitTwo) {
  for (const std::string& args : {std::string("run ") + path("missing.yaml"), std::string("run --set world.nope=1"),
                                  std::string("run --set camera.width=-5"), std::string("run --camera sepia"),
                                  std::string("calibrate-sim --out ") + path("c.json") + " --points 3",
                                  std::string("stress --out ") + path("s") + " --set leader.identifier=3"}) {
    SCOPED_TRACE(args);
    const CliResult r = lfsim(args);
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
  }
  EXPECT_FALSE(fs::exists(dir_ / "c.json"));
}

TEST_F(Cli, CalibrateSimWritesALoadableCalibration) {
  const CliResult r =
      lfsim("calibrate-sim --json --out " + path("cal.json") + " --plot " + path("fig.png") + kSmall, Stderr::kDiscarded);
  ASSERT_EQ(r.code, 0) << r.out;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["points"].size(), 10u);
  EXPECT_LT(j["rms_world_lm_m"].get<double>(), 0.02);
  EXPECT_GT(fs::file_size(dir_ / "fig.png"), 0u);
  const CliResult m = lfsim("measure --calibration " + path("cal.json") + " 160 150");
  EXPECT_EQ(m.code, 0) << m.out;
}

TEST_F(Cli, DatasetThenCheck) {
  for (const char* format : {"folder", "coco", "webdataset", "yolo"}) {
    SCOPED_TRACE(format);
    const std::string out = path(format);
    const CliResult d = lfsim(std::string("dataset --count 12 --jobs 2 --quiet --format ") + format + " --out " + out +
                           " --set camera.width=160 --set camera.height=120");
    ASSERT_EQ(d.code, 0) << d.out;
    const CliResult c = lfsim("dataset-check " + out);
    EXPECT_EQ(c.code, 0) << c.out;
  }
}

TEST_F(Cli, DatasetMissingPointsTakesNullOrZeros) {
  const CliResult bad = lfsim("dataset --count 1 --quiet --missing-points none --out " + path("mp"));
  EXPECT_EQ(bad.code, 2);
  EXPECT_NE(bad.out.find("--missing-points 'none' unknown (allowed null, zeros)"), std::string::npos) << bad.out;
  EXPECT_FALSE(fs::exists(dir_ / "mp")) << "nothing written for bad input";
  const CliResult ok = lfsim("dataset --count 2 --jobs 1 --quiet --missing-points zeros --out " + path("mp") +
                             " --set camera.width=160 --set camera.height=120");
  ASSERT_EQ(ok.code, 0) << ok.out;
  EXPECT_EQ(lfsim("dataset-check " + path("mp")).code, 0);
}

TEST_F(Cli, StressQuickWritesItsReport) {
  const CliResult r = lfsim("stress --quick --samples 2 --photo-samples 2 --appearances white-primary,none-print "
                            "--backgrounds enclosure --out " + path("s") + " --set camera.width=160 --set camera.height=120");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("## Transfer"), std::string::npos) << r.out;
  for (const char* f : {"results.csv", "transfer.csv", "summary.json", "report.md", "heatmap-paper.png",
                        "heatmap-refined.png", "heatmap-opencv_baseline.png"}) {
    SCOPED_TRACE(f);
    EXPECT_GT(fs::file_size(dir_ / "s" / f), 0u);
  }
}

}  // namespace
