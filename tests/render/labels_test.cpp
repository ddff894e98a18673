// Frame labels against cv::projectPoints with an independently built camera pose, and
// the renderer's maths that needs no drawing (distortion inverse, colour temperature,
// lighting schedule).
#include "render_test_util.hpp"
#include "lfsim/core/angles.hpp"

#include "lfsim/sim/geometry.hpp"

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include <cmath>

namespace lfsim::sim {
namespace {

// Label vs cv::projectPoints: both project the same points with the same model; 0.02 px
// leaves room for the float rounding of the render path's poses.
constexpr double kProjectTolPx = 0.02;

// T_camera_world from a look-at construction for a camera with no yaw: independent of
// camera_pose_world's rotation algebra.
Eigen::Matrix4d look_at(const Pose2& f, const RobotConfig& cfg) {
  const Eigen::Vector3d fwd(std::cos(f.theta), std::sin(f.theta), 0);
  const double tilt = cfg.camera.tilt_deg * kPi / 180.0;
  const Eigen::Vector3d eye = Eigen::Vector3d(f.x, f.y, cfg.camera.height_m) +
                              (0.5 * cfg.footprint[0] + cfg.camera.forward_m) * fwd +
                              cfg.camera.lateral_m * Eigen::Vector3d(fwd.y(), -fwd.x(), 0);
  const Eigen::Vector3d target = eye + fwd - std::tan(tilt) * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();  // right
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<1, 3>(0, 0) = x.transpose();
  T.block<1, 3>(1, 0) = y.transpose();
  T.block<1, 3>(2, 0) = z.transpose();
  T.block<3, 1>(0, 3) = -T.block<3, 3>(0, 0) * eye;
  return T;
}

cv::Point2d cv_project(const Eigen::Matrix4d& T, const Intrinsics& in, const Eigen::Vector3d& p) {
  cv::Mat R(3, 3, CV_64F), t(3, 1, CV_64F), rvec;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R.at<double>(r, c) = T(r, c);
    t.at<double>(r) = T(r, 3);
  }
  cv::Rodrigues(R, rvec);
  const cv::Mat K = (cv::Mat_<double>(3, 3) << in.fx, 0, in.cx, 0, in.fy, in.cy, 0, 0, 1);
  const cv::Mat D(1, 5, CV_64F, const_cast<double*>(in.dist.data()));
  std::vector<cv::Point3d> obj{{p.x(), p.y(), p.z()}};
  std::vector<cv::Point2d> img;
  cv::projectPoints(obj, rvec, t, K, D, img);
  return img[0];
}

TEST(Labels, CentreAndGridAgreeWithProjectPoints) {
  for (bool distorted : {false, true}) {
    Scene s = test::small_scene(320, 240);
    s.follower.camera.lateral_m = 0.02;
    s.follower.camera.tilt_deg = 12.0;
    if (distorted) s.camera.dist = {-0.28, 0.09, 0.001, -0.0015, -0.01};
    const Renderer r(s);
    for (double range : {0.5, 1.0, 2.0, 3.5}) {
      for (double lateral : {-0.3, 0.0, 0.25}) {
        for (double heading : {-0.4, 0.0, 0.3}) {
          SCOPED_TRACE(::testing::Message() << "distorted " << distorted << " range " << range
                                            << " lateral " << lateral << " heading " << heading);
          const Pose2 follower{0.4, -0.2, 0.2};
          const Eigen::Vector2d ahead = follower_to_world(follower, 0.15, {lateral * range, range});
          const Pose2 leader{ahead.x(), ahead.y(), follower.theta + heading};
          const FrameLabels L = r.labels({0.0, leader, follower});
          const Eigen::Matrix4d T = look_at(follower, s.follower);
          EXPECT_LT((L.T_camera_world - T).cwiseAbs().maxCoeff(), 1e-12);
          ASSERT_TRUE(L.centre_px.has_value());
          const cv::Point2d c = cv_project(T, r.intrinsics(), L.identifier_centre_world);
          EXPECT_NEAR(L.centre_px->x(), c.x, kProjectTolPx);
          EXPECT_NEAR(L.centre_px->y(), c.y, kProjectTolPx);
          ASSERT_TRUE(L.grid_px.has_value());
          const IdentifierGeometry g = identifier_geometry(leader, s.leader);
          for (std::size_t i = 0; i < 9; ++i) {
            const cv::Point2d gi = cv_project(T, r.intrinsics(), g.grid[i]);
            EXPECT_NEAR((*L.grid_px)[i].x(), gi.x, kProjectTolPx) << "grid " << i;
            EXPECT_NEAR((*L.grid_px)[i].y(), gi.y, kProjectTolPx) << "grid " << i;
          }
          // Top row above the bottom row, left column left of the right column.
          EXPECT_LT((*L.grid_px)[1].y(), (*L.grid_px)[7].y());
          EXPECT_LT((*L.grid_px)[3].x(), (*L.grid_px)[5].x());
          const Eigen::Vector2d rel = world_to_follower(follower, 0.15, L.identifier_centre_world.head<2>());
          EXPECT_NEAR(L.relative.x(), rel.x(), 1e-12);
          EXPECT_NEAR(L.relative.y(), rel.y(), 1e-12);
        }
      }
    }
  }
}

TEST(Labels, BehindTheCameraIsNotVisible) {
  Scene s = test::small_scene();
  const Renderer r(s);
  const FrameLabels L = r.labels({0.0, {-1.0, 0.0, 0.0}, {0.0, 0.0, 0.0}});
  EXPECT_FALSE(L.visible);
  EXPECT_FALSE(L.centre_px.has_value());
  EXPECT_DOUBLE_EQ(L.occluded_fraction, 1.0);
  const nlohmann::json j = L.to_json();
  EXPECT_TRUE(j["identifier"]["centre_px"].is_null());
}

TEST(Labels, JsonHasEveryField) {
  Scene s = test::small_scene();
  const Renderer r(s);
  const nlohmann::json j = r.labels(test::start_state(s)).to_json();
  for (const char* k : {"K", "dist", "T_camera_world", "width", "height", "effects"})
    EXPECT_TRUE(j["camera"].contains(k)) << k;
  for (const char* k : {"centre_world", "centre_px", "grid_px", "visible", "occluded_fraction", "block_px"})
    EXPECT_TRUE(j["identifier"].contains(k)) << k;
  EXPECT_EQ(j["camera"]["T_camera_world"].size(), 4u);
  EXPECT_EQ(j["identifier"]["grid_px"].size(), 9u);
  EXPECT_TRUE(j["relative"].contains("x"));
  EXPECT_TRUE(j["robots"]["leader"].contains("theta"));
  EXPECT_TRUE(j["identifier"]["visible"].get<bool>());
}

TEST(Intrinsics, FromFieldOfView) {
  CameraOptics o;
  o.width = 640;
  o.height = 480;
  o.hfov_deg = 90.0;
  const Intrinsics in = resolve_intrinsics(o);
  EXPECT_NEAR(in.fx, 320.0, 1e-9);
  EXPECT_NEAR(in.fy, 320.0, 1e-9);
  EXPECT_NEAR(in.cx, 319.5, 1e-12);
  EXPECT_NEAR(in.cy, 239.5, 1e-12);
}

TEST(Distortion, InverseRoundTripsAndMatchesProjectPoints) {
  const std::array<double, 5> d{-0.3, 0.1, 0.002, -0.001, -0.02};
  for (double x = -0.6; x <= 0.6; x += 0.15) {
    for (double y = -0.45; y <= 0.45; y += 0.15) {
      const Eigen::Vector2d xd = distort_normalised(d, {x, y});
      const auto back = undistort_normalised(d, xd);
      ASSERT_TRUE(back.has_value()) << x << " " << y;
      EXPECT_NEAR(back->x(), x, 1e-10);
      EXPECT_NEAR(back->y(), y, 1e-10);
      // Same polynomial as OpenCV.
      std::vector<cv::Point3d> obj{{x, y, 1.0}};
      std::vector<cv::Point2d> img;
      const cv::Mat K = cv::Mat::eye(3, 3, CV_64F), D(1, 5, CV_64F, const_cast<double*>(d.data()));
      cv::projectPoints(obj, cv::Mat::zeros(3, 1, CV_64F), cv::Mat::zeros(3, 1, CV_64F), K, D, img);
      EXPECT_NEAR(img[0].x, xd.x(), 1e-12);
      EXPECT_NEAR(img[0].y, xd.y(), 1e-12);
    }
  }
}

TEST(Lighting, ColourTemperatureIsWhiteAt6500AndWarmBelow) {
  const Eigen::Vector3d w = colour_temperature_rgb(6500.0);
  EXPECT_NEAR(w.x(), 1.0, 1e-12);
  EXPECT_NEAR(w.y(), 1.0, 1e-12);
  EXPECT_NEAR(w.z(), 1.0, 1e-12);
  for (double T : {2000.0, 3000.0, 4500.0, 9000.0, 20000.0}) {
    SCOPED_TRACE(T);
    const Eigen::Vector3d c = colour_temperature_rgb(T);
    EXPECT_NEAR(0.2126 * c.x() + 0.7152 * c.y() + 0.0722 * c.z(), 1.0, 1e-12);
    if (T < 6500.0) {
      EXPECT_GT(c.x(), c.y());
      EXPECT_GT(c.y(), c.z());
    } else {
      EXPECT_LT(c.x(), c.y());
      EXPECT_LT(c.y(), c.z());
    }
  }
  EXPECT_GT(colour_temperature_rgb(2000.0).x() / colour_temperature_rgb(2000.0).z(),
            colour_temperature_rgb(3000.0).x() / colour_temperature_rgb(3000.0).z());
}

TEST(Lighting, ScheduleRampsLinearly) {
  LightingConfig cfg;
  cfg.lights = {Light{"ambient", {0, 0, -1}, {0, 0, 2}, 2.0, 6500.0}};
  cfg.schedule = {LightingEvent{4.0, 0.25, 0.0, 0.0}, LightingEvent{1.0, 0.5, 0.0, 2.0}};  // unsorted
  auto g = [&](double t) { return lights_at(cfg, t)[0].rgb.y(); };
  EXPECT_NEAR(g(0.0), 2.0, 1e-12);
  EXPECT_NEAR(g(1.0), 2.0, 1e-12);
  EXPECT_NEAR(g(2.0), 1.5, 1e-12);  // half-way through the ramp to 1.0
  EXPECT_NEAR(g(3.0), 1.0, 1e-12);
  EXPECT_NEAR(g(3.9), 1.0, 1e-12);
  EXPECT_NEAR(g(4.0), 0.5, 1e-12);  // a step (ramp 0)
}

TEST(Lighting, ScheduleChangesTemperature) {
  LightingConfig cfg;
  cfg.lights = {Light{"ambient", {0, 0, -1}, {0, 0, 2}, 1.0, 6500.0}};
  cfg.schedule = {LightingEvent{1.0, 1.0, 3000.0, 0.0}};
  const Eigen::Vector3d before = lights_at(cfg, 0.5)[0].rgb, after = lights_at(cfg, 1.5)[0].rgb;
  EXPECT_NEAR(before.x(), before.z(), 1e-12);
  EXPECT_LT((after - colour_temperature_rgb(3000.0)).norm(), 1e-12);
}

}  // namespace
}  // namespace lfsim::sim
