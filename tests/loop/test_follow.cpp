// Closed-loop following: the real detector and calibration in the loop, against
// ground truth. Each case runs some tens of simulated seconds at 320x240 to keep CI short.
#include "lfsim/harness/calibrate_sim.hpp"
#include "lfsim/harness/testing.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

namespace lfsim {
namespace {

// Small frames keep the suite fast; the calibration is made at the same resolution.
constexpr const char* kWidth = "camera.width=320";
constexpr const char* kHeight = "camera.height=240";

// Bounds shared by the nominal scenes. The follow error is dominated by the controller's
// lag on curves (a constant-velocity filter and first-order motors), the position error by
// the homography's fit on a 320x240 image.
testing::FollowCriteria nominal() {
  testing::FollowCriteria c;
  c.max_follow_range_rmse_m = 0.12;
  c.min_detection_rate = 0.97;
  c.max_position_rmse_m = 0.03;
  return c;
}

harness::RunResult run(const std::string& scene, std::initializer_list<std::string> extra = {}) {
  std::vector<std::string> sets{kWidth, kHeight};
  sets.insert(sets.end(), extra);
  std::vector<sim::Override> overrides;
  for (const std::string& s : sets) overrides.push_back(sim::parse_override(s));
  sim::Scene sc = scene == "default" ? sim::default_scene(overrides)
                                     : sim::load_scene(std::string(LFSIM_SCENES_DIR) + "/" + scene + ".yaml",
                                                       overrides);
  harness::Simulation sim(std::move(sc));
  harness::RunResult r = sim.run();
  // The measured values beside the bounds (docs/harness.md reads them from
  // --gtest_output=json).
  const control::Metrics& m = r.metrics;
  ::testing::Test::RecordProperty("follow_range_error_m_rmse", std::to_string(m.follow_range_error_m_rmse));
  ::testing::Test::RecordProperty("detection_rate", std::to_string(m.detection_rate));
  ::testing::Test::RecordProperty("position_error_m_rmse", std::to_string(m.position_error_m_rmse));
  ::testing::Test::RecordProperty("max_lost_seconds", std::to_string(m.max_lost_seconds));
  return r;
}

TEST(Follow, Straight) { EXPECT_TRUE(testing::follows(run("straight", {"duration=20"}), nominal())); }
TEST(Follow, SCurve) { EXPECT_TRUE(testing::follows(run("s-curve", {"duration=25"}), nominal())); }
TEST(Follow, FigureEight) { EXPECT_TRUE(testing::follows(run("figure-eight", {"duration=30"}), nominal())); }
TEST(Follow, StopAndGo) { EXPECT_TRUE(testing::follows(run("stop-and-go", {"duration=20"}), nominal())); }
TEST(Follow, OperatorReplay) { EXPECT_TRUE(testing::follows(run("operator", {"duration=25"}), nominal())); }

// The default scene carries a lighting change and a green cast part-way. Late in the
// figure-eight the follower sees the plate at 60 degrees and more, where its blocks are
// under 7 px wide at 320x240 and some frames are missed: a lower detection bound.
TEST(Follow, DefaultSceneWithLightingChangeAndGreenCast) {
  testing::FollowCriteria c = nominal();
  c.min_detection_rate = 0.92;
  EXPECT_TRUE(testing::follows(run("default"), c));
}

// scenes/sidestep.yaml: the leader turns sharply left on the spot (its identifier turns
// edge-on and is lost inside the view, having swung right), drives off to the left,
// turns back part way and waits, far outside the view. The follower must coast, search
// to the left (against the swing: docs/control.md) and re-acquire it, then follow it
// when it drives on; all without touching it.
TEST(Follow, LeaderLeavesTheViewAndIsReacquired) {
  const harness::RunResult r = run("sidestep");
  const control::Metrics& m = r.metrics;
  const double coast_s = 1.0;  // the scene's controller.coast_s (default)
  EXPECT_GT(m.max_lost_seconds, coast_s + 0.5) << "the leader was never out of view long enough to search";
  EXPECT_LT(m.max_lost_seconds, 4.0);  // turning the wrong way first takes about 5 s
  EXPECT_GE(m.reacquisitions, 1);
  double searched_left = 0, searched_right = 0;
  for (const control::FrameRecord& f : r.frames) {
    if (f.controller_state != "searching") continue;
    (f.cmd_omega > 0 ? searched_left : searched_right) += 1;
  }
  EXPECT_GT(searched_left, 20);  // at least 2/3 s of searching, all of it to the left
  EXPECT_EQ(searched_right, 0);
  // Once found again, it follows: the last 10 s are tracked, at the desired range.
  int late = 0, late_tracked = 0;
  double late_sq = 0.0;
  for (const control::FrameRecord& f : r.frames) {
    if (f.t < r.frames.back().t - 10.0) continue;
    ++late;
    late_tracked += f.controller_state == "tracking";
    const double range = std::hypot(f.true_x, f.true_y);
    late_sq += (range - 0.6) * (range - 0.6);
  }
  ASSERT_GT(late, 0);
  EXPECT_EQ(late_tracked, late);
  EXPECT_LT(std::sqrt(late_sq / late), 0.05);
  testing::FollowCriteria c = nominal();
  c.max_follow_range_rmse_m = 0.2;  // the whole run, the search included
  c.min_detection_rate = 0.95;      // the sharp turn shows the plate at up to 80 degrees
  EXPECT_TRUE(testing::follows(r, c));
}

TEST(Follow, OracleSourceFollowsTighterThanVision) {
  const harness::RunResult oracle = run("figure-eight", {"duration=20", "controller.source=oracle"});
  const harness::RunResult vision = run("figure-eight", {"duration=20"});
  EXPECT_TRUE(testing::follows(oracle, nominal()));
  EXPECT_LT(oracle.metrics.position_error_m_rmse, vision.metrics.position_error_m_rmse);
}

}  // namespace
}  // namespace lfsim

namespace lfsim {
namespace {

// The paper's procedure, in the sim: ten shots, least squares then LM, against the
// homography that the scene's camera and identifier height define. At 640x480 with the
// `normal` camera the detected centres carry ~0.3 px of noise and pixel-quantised edges,
// so the fit agrees with the truth to about a pixel over the calibrated area.
TEST(CalibrateSim, TenPositionsReproduceTheTrueHomography) {
  const harness::CalibrateSimResult r = harness::calibrate_in_sim(sim::default_scene());
  EXPECT_EQ(r.calibration.residuals.size(), 10u);
  EXPECT_LT(r.true_max_px, 2.0);            // px, worst point of the area
  EXPECT_LT(r.true_rms_world_m, 0.01);      // m, RMS plane error over the area
  EXPECT_LE(r.calibration.objective_lm, r.calibration.objective_ls);
}

}  // namespace
}  // namespace lfsim
