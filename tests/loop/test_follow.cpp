// Closed-loop following: the real detector and calibration in the loop, against
// ground truth. Each case runs some tens of simulated seconds at 320x240 to keep CI short.
#include "lfsim/control/testing.hpp"

#include <gtest/gtest.h>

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

control::RunResult run(const std::string& scene, std::initializer_list<std::string> extra = {}) {
  std::vector<std::string> sets{kWidth, kHeight};
  sets.insert(sets.end(), extra);
  std::vector<sim::Override> overrides;
  for (const std::string& s : sets) overrides.push_back(sim::parse_override(s));
  sim::Scene sc = scene == "default" ? sim::default_scene(overrides)
                                     : sim::load_scene(std::string(LFSIM_SCENES_DIR) + "/" + scene + ".yaml",
                                                       overrides);
  control::Simulation sim(std::move(sc));
  return sim.run();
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

TEST(Follow, OracleSourceFollowsTighterThanVision) {
  const control::RunResult oracle = run("figure-eight", {"duration=20", "controller.source=oracle"});
  const control::RunResult vision = run("figure-eight", {"duration=20"});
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
  const control::CalibrateSimResult r = control::calibrate_in_sim(sim::default_scene());
  EXPECT_EQ(r.calibration.residuals.size(), 10u);
  EXPECT_LT(r.true_max_px, 2.0);            // px, worst point of the area
  EXPECT_LT(r.true_rms_world_m, 0.01);      // m, RMS plane error over the area
  EXPECT_LE(r.calibration.rms_world_lm_m, r.calibration.rms_world_ls_m + 1e-12);
}

}  // namespace
}  // namespace lfsim
