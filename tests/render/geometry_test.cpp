// Camera mount and identifier geometry (lfsim/sim/geometry.hpp) against independent
// constructions.
#include "lfsim/core/angles.hpp"
#include "lfsim/sim/geometry.hpp"
#include "lfsim/sim/render/pinhole.hpp"
#include "lfsim/sim/scene.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace lfsim::sim {
namespace {

constexpr double kTol = 1e-12;  // exact rigid-body algebra, double rounding only

TEST(Geometry, CameraAtMountPointLookingForwardAndDown) {
  RobotConfig f;
  f.footprint = {0.30, 0.25};
  f.camera = {0.25, 10.0, 0.02, -0.03, 0.0};
  for (double theta : {0.0, 0.7, -2.5}) {
    SCOPED_TRACE(theta);
    const Pose2 pose{1.0, -2.0, theta};
    const Eigen::Isometry3d T = camera_pose_world(pose, f);
    const Eigen::Vector3d fwd(std::cos(theta), std::sin(theta), 0), right(std::sin(theta), -std::cos(theta), 0);
    // Optical centre: front edge (centre + L/2 forward), then the mount offsets.
    const Eigen::Vector3d expected = Eigen::Vector3d(1.0, -2.0, 0.25) + (0.15 + 0.02) * fwd - 0.03 * right;
    EXPECT_LT((T.translation() - expected).norm(), kTol);
    const double tilt = 10.0 * kPi / 180.0;
    const Eigen::Vector3d axis = std::cos(tilt) * fwd - std::sin(tilt) * Eigen::Vector3d::UnitZ();
    EXPECT_LT((T.linear().col(2) - axis).norm(), kTol);      // z_c = optical axis
    EXPECT_LT((T.linear().col(0) - right).norm(), kTol);     // x_c = right
    EXPECT_LT(T.linear().col(1).dot(Eigen::Vector3d::UnitZ()) + std::cos(tilt), kTol);  // y_c down
    EXPECT_NEAR(T.linear().determinant(), 1.0, kTol);
  }
}

TEST(Geometry, PositiveYawTurnsTheCameraLeft) {
  RobotConfig f;
  f.camera.tilt_deg = 0.0;
  f.camera.yaw_deg = 30.0;
  const Eigen::Isometry3d T = camera_pose_world({0, 0, 0}, f);
  // Heading +x: left is +y.
  EXPECT_NEAR(T.linear().col(2).x(), std::cos(kPi / 6), kTol);
  EXPECT_NEAR(T.linear().col(2).y(), std::sin(kPi / 6), kTol);
  EXPECT_NEAR(T.linear().col(2).z(), 0.0, kTol);
}

TEST(Geometry, IdentifierOnTheLeadersBackFacingBackward) {
  RobotConfig l;
  l.footprint = {0.32, 0.25};
  l.identifier.back_offset_m = 0.01;
  l.identifier.centre_height_m = 0.15;
  l.identifier.block_size_m = 0.04;
  const Pose2 pose{2.0, 1.0, kPi / 2};  // heading +y
  const IdentifierGeometry g = identifier_geometry(pose, l);
  EXPECT_LT((g.centre - Eigen::Vector3d(2.0, 1.0 - 0.16 - 0.01, 0.15)).norm(), kTol);
  EXPECT_LT((g.normal - Eigen::Vector3d(0, -1, 0)).norm(), kTol);
  // Seen from behind (looking along +y) the viewer's right is +x.
  EXPECT_LT((g.right - Eigen::Vector3d(1, 0, 0)).norm(), kTol);
  // Grid row by row from the top, left to right.
  EXPECT_LT((g.grid[0] - (g.centre + Eigen::Vector3d(-0.04, 0, 0.04))).norm(), kTol);
  EXPECT_LT((g.grid[4] - g.centre).norm(), kTol);
  EXPECT_LT((g.grid[8] - (g.centre + Eigen::Vector3d(0.04, 0, -0.04))).norm(), kTol);
  EXPECT_LT((identifier_centre_world(pose, l) - g.centre).norm(), kTol);
}

TEST(Geometry, FollowerFrameMatchesFramesHeader) {
  RobotConfig f;
  const Pose2 pose{0.3, -0.4, 1.1};
  const Eigen::Vector3d p(1.7, 0.2, 0.0);
  const Eigen::Vector3d pf = follower_frame_world(pose, f).inverse() * p;
  const Eigen::Vector2d expected = world_to_follower(pose, half_length(f), p.head<2>());
  EXPECT_NEAR(pf.x(), expected.x(), kTol);
  EXPECT_NEAR(pf.y(), expected.y(), kTol);
}

// pinhole_camera() against an independent path: the renderer's own projection of the
// same F-plane point (project_camera_point, the cv::projectPoints math) with the mount's
// pose built by camera_pose_world / follower_frame_world.
TEST(Geometry, PinholeCameraProjectsLikeTheRenderer) {
  constexpr double kTolPx = 1e-9;  // the two paths differ only in rounding
  const Scene scene = default_scene();
  const Intrinsics in = resolve_intrinsics(scene.camera);
  const Pose2 follower = scene.follower.start;
  const Eigen::Isometry3d T_cf = camera_pose_world(follower, scene.follower).inverse() *
                                 follower_frame_world(follower, scene.follower);
  const vision::PinholeCamera pin = pinhole_camera(in, T_cf);
  EXPECT_EQ(pin.fx, in.fx);
  EXPECT_EQ(pin.fy, in.fy);
  EXPECT_EQ(pin.cx, in.cx);
  EXPECT_EQ(pin.cy, in.cy);
  const double h = scene.leader.identifier.centre_height_m;
  const vision::PlaneHomography H = vision::plane_homography_from_pinhole(pin, h);
  Intrinsics undistorted = in;
  undistorted.dist = {0, 0, 0, 0, 0};
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(0.0, 0.6), Eigen::Vector2d(-0.3, 1.2), Eigen::Vector2d(0.4, 2.5)}) {
    SCOPED_TRACE(::testing::Message() << "p_follower = " << p.transpose());
    const std::optional<Eigen::Vector2d> uv = project_camera_point(undistorted, T_cf * Eigen::Vector3d(p.x(), p.y(), h));
    ASSERT_TRUE(uv.has_value());
    EXPECT_NEAR((H.project(p.x(), p.y()) - *uv).norm(), 0.0, kTolPx);
  }
}

}  // namespace
}  // namespace lfsim::sim
