// The tag's pose by PnP as the measurement source (controller.source: pnp;
// lfsim/control/pnp_source.hpp): its camera mounting against the renderer's camera, what it
// takes from a scene, and the closed loop on the shipped straight scene with an AprilTag
// leader, its positions compared frame by frame with the homography source's on the same images.
#include "lfsim/control/pnp_source.hpp"
#include "lfsim/control/vision_source.hpp"
#include "lfsim/harness/calibrate_sim.hpp"
#include "lfsim/harness/scene_detector.hpp"
#include "lfsim/harness/testing.hpp"
#include "lfsim/sim/geometry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace lfsim {
namespace {

// The mounting's camera frame against sim::camera_pose_world, the one the renderer draws with.
TEST(PnpMounting, MatchesTheRenderersCamera) {
  constexpr double kTol = 1e-12;  // the same closed form in doubles
  const double mounts[][5] = {{0.25, 10, 0, 0, 0}, {0.4, 35, 0.05, -0.03, 20}, {0.1, -15, -0.1, 0.08, -60},
                              {0.3, 0, 0.2, 0.1, 180}};
  for (const auto& m : mounts) {
    sim::RobotConfig follower;
    follower.camera = {m[0], m[1], m[2], m[3], m[4]};
    const lfsim::Pose2 pose{0.7, -1.2, 0.4};
    const Eigen::Isometry3d T_fc_sim =
        sim::follower_frame_world(pose, follower).inverse() * sim::camera_pose_world(pose, follower);
    const Eigen::Isometry3d T_fc = control::T_follower_camera({m[0], m[1], m[2], m[3], m[4]});
    SCOPED_TRACE("tilt " + std::to_string(m[1]) + " yaw " + std::to_string(m[4]));
    EXPECT_LT((T_fc.matrix() - T_fc_sim.matrix()).cwiseAbs().maxCoeff(), kTol);
  }
}

TEST(PnpConfig, TakesTheTagSizeIntrinsicsAndMountFromTheScene) {
  const sim::Scene april = testing::scene("straight", {"leader.identifier.kind=apriltag", "camera.width=320",
                                                       "camera.height=240", "follower.camera.tilt_deg=12"});
  const control::PnpConfig a = harness::scene_pnp_config(april);
  EXPECT_EQ(a.kind, vision::TagKind::apriltag);
  EXPECT_NEAR(a.tag_size_m, 0.064, 1e-12);  // 8 of 10 cells of the 0.08 m bitmap (docs/fiducials.md)
  EXPECT_DOUBLE_EQ(a.intrinsics.cx, 159.5);
  EXPECT_DOUBLE_EQ(a.mounting.tilt_deg, 12.0);
  const sim::Scene aruco = testing::scene("straight", {"leader.identifier.kind=aruco"});
  EXPECT_NEAR(harness::scene_pnp_config(aruco).tag_size_m, 0.06, 1e-12);  // 6 of 8 cells
  const sim::Scene sized = testing::scene("straight", {"leader.identifier.kind=aruco", "leader.identifier.tag_size_m=0.07"});
  EXPECT_DOUBLE_EQ(harness::scene_pnp_config(sized).tag_size_m, 0.07);
  EXPECT_THROW(harness::scene_pnp_config(testing::scene("straight")), std::invalid_argument);
  // A scene built in code goes through validate(): pnp on a checker is refused there too.
  sim::Scene checker = testing::scene("straight");
  checker.controller.source = "pnp";
  try {
    sim::validate(checker);
    ADD_FAILURE() << "validate() accepted source pnp on a checker";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("controller.source"), std::string::npos) << e.what();
  }
}

// The closed loop on pnp: the checker's nominal bounds (test_follow_tags.cpp). On the same
// frames, a VisionSource (the tag's detector, the plane homography calibrated in the sim)
// measures the image too: the two positions agree within kAgreeRmsM.
TEST(FollowPnp, AprilTagStraightAgreesWithTheHomography) {
  // Measured 0.0100 m RMS, max 0.0152 m (position RMSE against truth: pnp 0.0097 m, almost all
  // of it range). The detector's corners sit up to 0.5 px inside the black square at this size
  // (docs/fiducials.md, golden frames), so the 30 px tag looks smaller and PnP puts it about
  // 1.5 % too far; the homography, calibrated with the same detector, absorbs its bias.
  constexpr double kAgreeRmsM = 0.015;
  constexpr double kAgreeMaxM = 0.025;
  const sim::Scene scene = testing::scene(
      "straight", {"camera.width=320", "camera.height=240", "duration=10", "leader.identifier.kind=apriltag",
                   "controller.source=pnp"});
  harness::Simulation sim(scene);
  control::VisionSource homography(harness::make_scene_detector(scene), harness::calibrate_in_sim(scene).calibration.lm);
  double sum2 = 0.0, worst = 0.0;
  int both = 0;
  for (const harness::Observation* o = sim.reset(); o; o = sim.step()) {
    control::CameraFrame frame;
    frame.t = o->t;
    frame.image = o->image;
    const std::optional<control::RelativeMeasurement> h = homography.measure(frame);
    if (!h || !o->measurement) continue;
    const double d = (h->p_follower - o->measurement->p_follower).norm();
    sum2 += d * d;
    worst = std::max(worst, d);
    ++both;
  }
  const harness::RunResult r = sim.result();
  const double agree_rms = std::sqrt(sum2 / std::max(both, 1));
  std::printf("pnp: detection %.4f, position rmse %.4f m, range rmse %.4f m, follow range rmse %.4f m; "
              "pnp vs homography on %d frames: rms %.4f m, max %.4f m\n",
              r.metrics.detection_rate, r.metrics.position_error_m_rmse, r.metrics.range_error_m_rmse,
              r.metrics.follow_range_error_m_rmse, both, agree_rms, worst);
  testing::FollowCriteria c;
  c.max_follow_range_rmse_m = 0.12;
  c.min_detection_rate = 0.97;
  c.max_position_rmse_m = 0.03;
  EXPECT_TRUE(testing::follows(r, c));
  EXPECT_GT(both, static_cast<int>(0.9 * r.metrics.frames));
  EXPECT_LT(agree_rms, kAgreeRmsM);
  EXPECT_LT(worst, kAgreeMaxM);
}

}  // namespace
}  // namespace lfsim
