// The rendered image against its labels: the identifier's saddle point, the pinhole
// projection of markers, occlusion, lighting, determinism.
#include "render_test_util.hpp"
#include "lfsim/core/angles.hpp"

#include "lfsim/sim/dataset/coco.hpp"
#include "lfsim/sim/geometry.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <iterator>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace lfsim::sim {
namespace {

// cornerSubPix on a saddle whose edges are integrated over 4 MSAA samples x 2x2
// supersampling (16 samples per pixel) and, with distortion, bilinearly remapped:
// edge positions are quantised to 1/8 px. Largest error seen over the cases below: 0.063 px.
constexpr double kSaddleTolPx = 0.1;
// A fronto-parallel square's centroid is the projection of its centre. With 4 MSAA
// samples x 4x4 supersampling an axis-aligned edge is quantised to 1/16 px, so the
// centroid (mean of two opposite edges) is off by at most 1/16 px.
constexpr double kMarkerTolPx = 0.0625;

// Red minus green of the radiance (positive on red blocks, negative on green, a saddle
// at the centre), blurred by a 1 px Gaussian. Two lines crossing at a point are
// symmetric under reflection through it, so the blur does not move the saddle; it
// widens the edges, which removes the bias that cornerSubPix's squared-gradient weights
// have on a one-pixel step (up to 0.06 px).
cv::Mat red_minus_green(const cv::Mat& radiance) {
  std::vector<cv::Mat> ch;
  cv::split(radiance, ch);
  cv::Mat d = ch[0] - ch[1], blurred;
  cv::GaussianBlur(d, blurred, cv::Size(0, 0), 1.0);
  return blurred;
}

cv::Point2f saddle(const cv::Mat& radiance, const Eigen::Vector2d& guess, double block_px) {
  std::vector<cv::Point2f> pts{cv::Point2f(static_cast<float>(guess.x()), static_cast<float>(guess.y()))};
  cv::Mat img = red_minus_green(radiance);
  const int win = std::max(2, static_cast<int>(0.6 * block_px));
  cv::cornerSubPix(img, pts, cv::Size(win, win), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
  return pts[0];
}

TEST(Image, SaddlePointMatchesCentreLabel) {
  for (bool distorted : {false, true}) {
    Scene s = test::small_scene(320, 240);
    s.camera.supersample = 2;
    s.camera.msaa_samples = 4;
    if (distorted) s.camera.dist = {-0.25, 0.08, 0.001, -0.001, 0.0};
    s.leader.identifier.block_size_m = 0.05;
    Renderer r(s);
    struct Case {
      double range, lateral, heading;
    };
    for (const Case c : {Case{0.6, 0.0, 0.0}, Case{1.0, 0.1, 0.2}, Case{1.5, -0.35, -0.3}, Case{0.8, 0.25, 0.5},
                         Case{2.2, 0.3, 0.0}}) {
      SCOPED_TRACE(::testing::Message() << "distorted " << distorted << " range " << c.range << " lateral "
                                        << c.lateral << " heading " << c.heading);
      const Pose2 follower{0.0, 0.0, 0.0};
      const Pose2 leader{c.range + 0.3, c.lateral, c.heading};
      const RenderOutput& out = r.render({0.0, leader, follower});
      ASSERT_TRUE(out.labels.visible);
      ASSERT_GT(out.labels.block_px, 6.0);
      const Eigen::Vector2d centre = *out.labels.centre_px;
      // Start 1.5 px off so that the refinement has something to do.
      const cv::Point2f p = saddle(out.radiance, centre + Eigen::Vector2d(1.5, -1.0), out.labels.block_px);
      EXPECT_NEAR(p.x, centre.x(), kSaddleTolPx);
      EXPECT_NEAR(p.y, centre.y(), kSaddleTolPx);
    }
  }
}

// At one sample per pixel the box-filtered checker (camera.pattern_filter: box) gives
// every pixel on an internal edge its exact area coverage, so the saddle is found
// within a few hundredths of a pixel; point-sampled (none), the edges snap to whole
// pixels and the saddle is off by up to half a pixel. Largest error seen over the cases
// below: 0.034 px filtered, 0.43 px point-sampled.
constexpr double kFilteredSaddleTolPx = 0.08;

TEST(Image, SaddlePointAtOneSamplePerPixelNeedsThePatternFilter) {
  for (const char* filter : {"box", "none"}) {
    Scene s = test::small_scene(320, 240);
    s.camera.pattern_filter = filter;
    s.leader.identifier.block_size_m = 0.05;
    Renderer r(s);
    double worst = 0.0;
    // Lateral offsets that put the saddle at different sub-pixel phases.
    for (const double lateral : {0.0, 0.0013, 0.0027, 0.0041, 0.0055, 0.0069}) {
      SCOPED_TRACE(::testing::Message() << filter << " lateral " << lateral);
      const RenderOutput& out = r.render({0.0, {1.1, lateral, 0.05}, {0.0, 0.0, 0.0}});
      ASSERT_TRUE(out.labels.visible);
      const Eigen::Vector2d centre = *out.labels.centre_px;
      const cv::Point2f p = saddle(out.radiance, centre + Eigen::Vector2d(1.5, -1.0), out.labels.block_px);
      worst = std::max(worst, std::hypot(p.x - centre.x(), p.y - centre.y()));
    }
    if (std::string(filter) == "box") {
      EXPECT_LT(worst, kFilteredSaddleTolPx);
    } else {
      EXPECT_GT(worst, 2.0 * kFilteredSaddleTolPx);  // the check above would fail without the filter
    }
  }
}

TEST(Image, IdentifierLayoutAsSeenFromBehind) {
  Scene s = test::small_scene(160, 120, 0.9);
  Renderer r(s);
  const RenderOutput& out = r.render(test::start_state(s));
  const auto& g = *out.labels.grid_px;
  auto at = [&](const Eigen::Vector2d& p) {
    return out.radiance.at<cv::Vec3f>(static_cast<int>(std::lround(p.y())), static_cast<int>(std::lround(p.x())));
  };
  auto mid = [&](int a, int b) { return at(0.5 * (g[static_cast<std::size_t>(a)] + g[static_cast<std::size_t>(b)])); };
  EXPECT_GT(mid(0, 4)[1], 2 * mid(0, 4)[0]);  // top left green
  EXPECT_GT(mid(1, 5)[0], 2 * mid(1, 5)[1]);  // top right red
  EXPECT_GT(mid(3, 7)[0], 2 * mid(3, 7)[1]);  // bottom left red
  EXPECT_GT(mid(4, 8)[1], 2 * mid(4, 8)[0]);  // bottom right green
}

// Small bright squares facing a level camera on a black background: each one's
// intensity centroid must be the pinhole projection of its centre.
TEST(Image, MarkerCentroidsArePinholeProjections) {
  Scene s = test::small_scene(320, 240);
  s.camera.supersample = 4;
  s.camera.msaa_samples = 4;
  s.camera.fx = 300.0;
  s.camera.fy = 290.0;
  s.camera.cx = 161.3;
  s.camera.cy = 117.8;
  s.follower.camera.tilt_deg = 0.0;
  s.follower.camera.height_m = 0.3;
  s.world.walls = false;
  s.world.floor = {"plain", {0.0, 0.0, 0.0}, 1.0};
  s.leader.start = {-5.0, 0.0, 0.0};  // behind the camera
  s.lighting.lights = {Light{"ambient", {0, 0, -1}, {0, 0, 2}, 1.0, 6500.0}};
  const std::vector<Eigen::Vector3d> centres{{1.5, 0.0, 0.3}, {1.2, 0.35, 0.45}, {2.0, -0.6, 0.1}, {1.0, -0.2, 0.42}};
  for (const Eigen::Vector3d& c : centres) {
    // A 3 cm square, 1 mm thick, in a plane x = const (parallel to the image plane).
    s.distractors.push_back({"plate", {c.x(), c.y(), c.z()}, {0.001, 0.03, 0.03}, {1.0, 1.0, 1.0}});
  }
  Renderer r(s);
  const RenderOutput& out = r.render(test::start_state(s));
  const Eigen::Isometry3d T_cw = Eigen::Isometry3d(out.labels.T_camera_world);
  for (const Eigen::Vector3d& c : centres) {
    SCOPED_TRACE(c.transpose());
    // The visible face is the one nearer the camera.
    const Eigen::Vector3d face = c - Eigen::Vector3d(0.0005, 0, 0);
    const Eigen::Vector2d p = *project_camera_point(r.intrinsics(), T_cw * face);
    const int x0 = static_cast<int>(p.x()) - 12, y0 = static_cast<int>(p.y()) - 12;
    double sw = 0, su = 0, sv = 0;
    for (int v = y0; v < y0 + 25; ++v) {
      for (int u = x0; u < x0 + 25; ++u) {
        const double w = out.radiance.at<cv::Vec3f>(v, u)[1];
        sw += w;
        su += w * u;
        sv += w * v;
      }
    }
    ASSERT_GT(sw, 10.0);
    EXPECT_NEAR(su / sw, p.x(), kMarkerTolPx);
    EXPECT_NEAR(sv / sw, p.y(), kMarkerTolPx);
  }
}

TEST(Image, OcclusionByAnObstacle) {
  Scene s = test::small_scene(160, 120, 1.2);
  {
    Renderer r(s);
    EXPECT_DOUBLE_EQ(r.render(test::start_state(s)).labels.occluded_fraction, 0.0);
  }
  // The checker spans y in [-0.04, 0.04] seen from x < 0.85; a box at x = 0.5 covering
  // y < 0 (seen from the camera on the axis) hides about half of it.
  Obstacle half;
  half.pose = {0.5, -0.1, 0.0};
  half.size = {0.02, 0.2};
  half.height = 0.4;
  s.world.obstacles = {half};
  {
    Renderer r(s);
    const FrameLabels L = r.render(test::start_state(s)).labels;
    EXPECT_GT(L.occluded_fraction, 0.35);
    EXPECT_LT(L.occluded_fraction, 0.65);
  }
  Obstacle full = half;
  full.pose = {0.5, 0.0, 0.0};
  full.size = {0.02, 0.4};
  s.world.obstacles = {full};
  {
    Renderer r(s);
    const FrameLabels L = r.render(test::start_state(s)).labels;
    EXPECT_DOUBLE_EQ(L.occluded_fraction, 1.0);
    EXPECT_FALSE(L.visible);
    // Without drawing, only the image border counts.
    EXPECT_DOUBLE_EQ(r.labels(test::start_state(s)).occluded_fraction, 0.0);
  }
}

// Per-point occlusion: a box hides the checker's right-hand column (world y < 0 is the
// plate's right as the camera sees it), and the labels say so point by point, as does the
// COCO export (v = 1: labelled, not visible).
TEST(Image, GridPointsHiddenByAnObstacleAreLabelledOccluded) {
  Scene s = test::small_scene(160, 120, 1.2);
  {
    Renderer r(s);
    const FrameLabels L = r.render(test::start_state(s)).labels;
    ASSERT_TRUE(L.grid_occluded);
    for (std::size_t k = 0; k < 9; ++k) EXPECT_FALSE((*L.grid_occluded)[k]) << "g" << k / 3 << k % 3;
    EXPECT_FALSE(r.labels(test::start_state(s)).grid_occluded) << "nothing drawn, nothing to tell";
  }
  // The box spans y in [-0.21, -0.01] at x = 0.5: its edge's shadow on the plate falls
  // between the middle column (y = 0) and the right one (y = -0.04, tested at -0.0375).
  Obstacle column;
  column.pose = {0.5, -0.11, 0.0};
  column.size = {0.02, 0.2};
  column.height = 0.4;
  s.world.obstacles = {column};
  Renderer r(s);
  const FrameLabels L = r.render(test::start_state(s)).labels;
  ASSERT_TRUE(L.grid_occluded);
  ASSERT_TRUE(L.visible);  // a third of the checker hidden: still a positive
  const std::array<bool, 9> expected{false, false, true, false, false, true, false, false, true};
  for (std::size_t k = 0; k < 9; ++k) EXPECT_EQ((*L.grid_occluded)[k], expected[k]) << "g" << k / 3 << k % 3;

  nlohmann::json labels = L.to_json();
  labels["index"] = 0;
  labels["seed"] = 1;
  const nlohmann::json coco = dataset::build_coco({{"000000000.png", labels}});
  ASSERT_EQ(coco["annotations"].size(), 1u);
  const nlohmann::json& kp = coco["annotations"][0]["keypoints"];
  for (std::size_t k = 0; k < 9; ++k) EXPECT_EQ(kp[3 * k + 2], expected[k] ? 1 : 2) << "g" << k / 3 << k % 3;
  EXPECT_EQ(coco["annotations"][0]["num_keypoints"], 9);  // occluded points are labelled
}

// A box like the one above, 5 mm further left, over a tag: its right-hand corners (as the camera sees it) are hidden, and
// the COCO export marks them v = 1. apriltag's corner order: bottom-left, bottom-right,
// top-right, top-left.
TEST(Image, TagCornersHiddenByAnObstacleAreLabelledOccluded) {
  Scene s = test::small_scene(160, 120, 1.2);
  s.leader.identifier.kind = "apriltag";
  {
    Renderer r(s);
    const FrameLabels L = r.render(test::start_state(s)).labels;
    ASSERT_TRUE(L.tag && L.tag->corners_occluded);
    for (std::size_t k = 0; k < 4; ++k) EXPECT_FALSE((*L.tag->corners_occluded)[k]) << "corner " << k;
    EXPECT_FALSE(r.labels(test::start_state(s)).tag->corners_occluded) << "nothing drawn, nothing to tell";
  }
  Obstacle column;
  column.pose = {0.5, -0.105, 0.0};  // edge at y = -0.005: its shadow falls inside the tag's right half
  column.size = {0.02, 0.2};
  column.height = 0.4;
  s.world.obstacles = {column};
  Renderer r(s);
  const FrameLabels L = r.render(test::start_state(s)).labels;
  ASSERT_TRUE(L.tag && L.tag->corners_occluded);
  const std::array<bool, 4> expected{false, true, true, false};
  for (std::size_t k = 0; k < 4; ++k) EXPECT_EQ((*L.tag->corners_occluded)[k], expected[k]) << "corner " << k;
  nlohmann::json labels = L.to_json();
  labels["index"] = 0;
  labels["seed"] = 1;
  const nlohmann::json coco = dataset::build_coco({{"000000000.png", labels}});
  ASSERT_EQ(coco["annotations"].size(), 1u);
  const nlohmann::json& kp = coco["annotations"][0]["keypoints"];
  // Printed top-left, top-right, bottom-right, bottom-left, centre: the right ones hidden.
  const std::array<int, 5> v{2, 1, 1, 2, 2};
  for (std::size_t k = 0; k < 5; ++k) EXPECT_EQ(kp[3 * k + 2], v[k]) << "keypoint " << k;
}

TEST(Image, OutOfViewIsNotVisible) {
  Scene s = test::small_scene(160, 120);
  Renderer r(s);
  // 1 m ahead, 3 m to the left: far outside a 60 degree field of view.
  const FrameLabels L = r.render({0.0, {1.0, 3.0, 0.0}, {0.0, 0.0, 0.0}}).labels;
  EXPECT_FALSE(L.visible);
  EXPECT_DOUBLE_EQ(L.occluded_fraction, 1.0);
  // Leader turned round: the plate faces away from the camera.
  const FrameLabels back = r.render({0.0, {1.0, 0.0, kPi}, {0.0, 0.0, 0.0}}).labels;
  EXPECT_FALSE(back.visible);
}

TEST(Image, LightingScheduleScalesRadiance) {
  Scene s = test::small_scene(160, 120);
  s.lighting.schedule = {LightingEvent{1.0, 0.5, 0.0, 2.0}, LightingEvent{5.0, 1.0, 3000.0, 0.0}};
  Renderer r(s);
  const cv::Vec3f p0 = r.render(test::start_state(s, 0.0)).radiance.clone().at<cv::Vec3f>(110, 80);
  const cv::Vec3f p2 = r.render(test::start_state(s, 2.0)).radiance.clone().at<cv::Vec3f>(110, 80);
  const cv::Vec3f p4 = r.render(test::start_state(s, 4.0)).radiance.clone().at<cv::Vec3f>(110, 80);
  const cv::Vec3f p6 = r.render(test::start_state(s, 6.0)).radiance.clone().at<cv::Vec3f>(110, 80);
  ASSERT_GT(p0[1], 0.05f);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(p2[k] / p0[k], 0.75, 1e-5);  // half-way down the ramp to 0.5
    EXPECT_NEAR(p4[k] / p0[k], 0.5, 1e-5);
  }
  // Back to full intensity at 3000 K: the floor turns warm.
  const Eigen::Vector3d c = colour_temperature_rgb(3000.0).cwiseQuotient(colour_temperature_rgb(5500.0));
  EXPECT_NEAR(p6[0] / p0[0], c.x(), 1e-4);
  EXPECT_NEAR(p6[2] / p0[2], c.z(), 1e-4);
}

// The colour buffer is never cleared (the renderer's black enclosure covers every
// pixel instead): an image must not depend on what the frame before it drew. A small
// arena without walls, seen up to its edge and beyond; the leader fills the view in the
// first frame and is gone in the second.
TEST(Image, NoPixelKeepsThePreviousFrame) {
  Scene s = test::small_scene(160, 120);
  s.world.walls = false;
  s.world.size = {3.0, 3.0};
  s.follower.start = {0.6, 0.0, 0.0};  // 0.9 m from the arena's edge, looking out
  Renderer used(s), fresh(s);
  const RenderState near{0.0, {1.0, 0.0, 0.0}, s.follower.start};
  const RenderState gone{0.0, {-1.2, 1.2, 0.0}, s.follower.start};
  const cv::Mat first = used.render(near).radiance.clone();
  const cv::Mat second = used.render(gone).radiance.clone();
  const cv::Mat expected = fresh.render(gone).radiance.clone();
  EXPECT_GT(cv::norm(first, second, cv::NORM_INF), 0.05);  // the leader did cover pixels
  EXPECT_EQ(test::fnv1a(second), test::fnv1a(expected));
  // Above the horizon and beyond the arena's floor: radiance 0, whatever the light.
  EXPECT_EQ(second.at<cv::Vec3f>(0, 80), cv::Vec3f(0, 0, 0));
  EXPECT_EQ(second.at<cv::Vec3f>(55, 80), cv::Vec3f(0, 0, 0));
  EXPECT_GT(second.at<cv::Vec3f>(119, 80)[1], 0.01f);  // the floor at the bottom row
}

// Back faces are culled (renderer.cpp): every mesh is wound about the normal of the side it
// is seen from, so culling must change no pixel and no label. Each scene below is drawn
// over a sequence of poses, the camera turning and moving so that a culled face that
// should show would leave the previous frame's pixels (the colour buffer is not cleared),
// by a renderer that culls and one that draws every face: every mesh kind the renderer
// builds (floor, walls, enclosure, box, cylinder and polyline obstacles, box, sphere and
// plate distractors, the body, the wheels, the plate in each look), both layers, both
// pattern filters, multisampling and supersampling, a distorted lens. With multisampling a
// sample that lies exactly on a silhouette edge may differ (below).
TEST(Image, CullingBackFacesChangesNoPixel) {
  std::vector<std::pair<std::string, Scene>> scenes;
  Scene base = test::small_scene(160, 120, 1.0);
  base.world.size = {4.0, 4.0};
  Obstacle box, post, fence;
  box.pose = {0.9, 0.9, 0.4};
  post.shape = "circle";
  post.pose = {1.2, -0.7, 0.0};
  fence.shape = "polyline";
  fence.pose = {1.5, 0.0, 0.0};
  fence.points = {{0.0, 0.5}, {0.3, 0.9}, {0.0, 1.3}};
  base.world.obstacles = {box, post, fence};
  base.distractors = {{"box", {1.6, -0.3, 0.05}, {0.1, 0.1, 0.1}, {0.8, 0.05, 0.05}},
                      {"sphere", {1.4, 0.35, 0.12}, {0.1, 0.12, 0.1}, {0.05, 0.6, 0.05}},
                      {"plate", {1.1, -0.35, 0.2}, {0.01, 0.12, 0.12}, {0.2, 0.5, 0.7}}};
  scenes.emplace_back("tiles, walls, obstacles, distractors", base);
  Scene open = base;
  open.world.walls = false;
  open.world.floor = Material("wood", {0.5, 0.4, 0.3}, 0.6);
  open.leader.identifier.frame_colour = "none";
  open.leader.identifier.block_aspect = 1.6;
  scenes.emplace_back("no walls, wood, no frame", open);
  Scene glossy = base;
  glossy.world.floor = Material("carpet", {0.4, 0.4, 0.45}, 0.5);
  glossy.leader.identifier.material = "glossy";
  glossy.leader.identifier.inks = "print";
  glossy.camera.dist = {-0.2, 0.05, 0, 0, 0};
  scenes.emplace_back("glossy plate, carpet, distorted", glossy);
  Scene tag = base;
  tag.leader.identifier.kind = "apriltag";
  tag.camera.msaa_samples = 4;
  scenes.emplace_back("apriltag, 4x multisampling", tag);
  Scene point = base;
  point.camera.pattern_filter = "none";
  point.camera.supersample = 2;
  point.lighting.lights.push_back({"point", {0, 0, -1}, {0.5, 0.0, 1.5}, 0.8, 4000.0});
  scenes.emplace_back("point-sampled, supersampled, point light", point);
  const std::vector<RenderState> poses = {{0.0, {1.0, 0.0, 0.0}, {0.0, 0.0, 0.0}},
                                          {0.1, {0.9, 0.2, 0.3}, {0.1, 0.0, 0.5}},
                                          {0.2, {-0.5, 1.2, 2.0}, {0.2, 0.3, 1.9}},
                                          {0.3, {0.6, 0.1, -0.2}, {-0.4, -0.2, 3.1}},
                                          {0.4, {1.2, -0.5, 0.0}, {0.3, -0.4, -0.6}}};
  for (const auto& [name, scene] : scenes) {
    for (const RenderLayers layers : {RenderLayers::all, RenderLayers::foreground}) {
      SCOPED_TRACE(name + (layers == RenderLayers::all ? ", whole scene" : ", foreground"));
      Scene every_face = scene;
      every_face.render.cull_back_faces = false;
      Renderer culled(scene, layers), drawn(every_face, layers);
      for (std::size_t k = 0; k < poses.size(); ++k) {
        SCOPED_TRACE("pose " + std::to_string(k));
        const RenderOutput a = culled.render(poses[k]);
        const cv::Mat ra = a.radiance.clone(), ca = a.coverage.empty() ? cv::Mat() : a.coverage.clone();
        const nlohmann::json la = a.labels.to_json();
        const RenderOutput b = drawn.render(poses[k]);
        if (scene.camera.msaa_samples == 1) {
          EXPECT_EQ(test::fnv1a(ra), test::fnv1a(b.radiance));
        } else {
          // A sample exactly on a silhouette edge: the fill rule gives it to the face that
          // faces away (whose winding on screen is the other one) and not to the front face,
          // so without culling that face colours it. It should show what lies behind, as it
          // does with culling; at 4 samples such samples fall in a few pixels per frame.
          cv::Mat d;
          cv::absdiff(ra, b.radiance, d);
          cv::Mat any;
          cv::transform(d, any, cv::Matx13f(1, 1, 1));
          EXPECT_LE(cv::countNonZero(any), 3);
        }
        EXPECT_EQ(ca.empty(), b.coverage.empty());
        if (!ca.empty() && !b.coverage.empty()) {
          EXPECT_EQ(test::fnv1a(ca), test::fnv1a(b.coverage));
        }
        EXPECT_EQ(la, b.labels.to_json());
      }
    }
  }
}

// The golden renders, ONE table for every back-end: llvmpipe draws the same bytes through
// EGL and OSMesa, so each case has one hash, recorded on the renderer string below
// (Debian 12's Mesa 22.3.6, LLVM 15) and skipped on any other.
constexpr const char* kGoldenRenderer = "llvmpipe (LLVM 15.0.6, 256 bits) | 4.5 (Core Profile) Mesa 22.3.6";
struct GoldenCase {
  const char* name;
  Scene (*scene)();
  RenderState state;
  std::uint64_t srgb8_hash;  // test::fnv1a of test::srgb8(radiance)
};
const GoldenCase kGoldenCases[] = {
    {"distorted-with-sphere",
     [] {
       Scene s = test::small_scene(160, 120);
       s.distractors.push_back({"sphere", {1.4, 0.3, 0.1}, {0.1, 0.1, 0.1}, {0.05, 0.6, 0.05}});
       s.camera.dist = {-0.2, 0.05, 0, 0, 0};
       return s;
     },
     {0.5, {1.0, 0.05, 0.1}, {0.0, 0.0, 0.0}},
     1096768806192518325ull},
};

Scene on_backend(Scene s, const std::string& backend) {
  s.render.backend = backend;
  return s;
}

// Every golden case on every back-end built in.
class Golden : public testing::TestWithParam<std::tuple<std::string, std::size_t>> {};

// Determinism: llvmpipe's results depend only on the Mesa/LLVM build and the CPU's
// vector width, so two renders in one process give the same bytes, and the golden hash
// holds for the renderer string it names.
TEST_P(Golden, DeterministicAndGolden) {
  const auto& [backend, index] = GetParam();
  const GoldenCase& c = kGoldenCases[index];
  SCOPED_TRACE(c.name);
  const Scene s = on_backend(c.scene(), backend);
  Renderer a(s), b(s);
  ASSERT_EQ(a.backend(), backend);
  const cv::Mat ia = a.render(c.state).radiance.clone();
  const cv::Mat ib = b.render(c.state).radiance.clone();
  const cv::Mat ia2 = a.render(c.state).radiance.clone();
  EXPECT_EQ(test::fnv1a(ia), test::fnv1a(ib));
  EXPECT_EQ(test::fnv1a(ia), test::fnv1a(ia2));
  const std::string gl = a.gl_description();
  if (gl.find(kGoldenRenderer) == std::string::npos) {
    GTEST_SKIP() << "golden hash recorded on " << kGoldenRenderer << "; this is " << gl;
  }
  EXPECT_EQ(test::fnv1a(test::srgb8(ia)), c.srgb8_hash);
}

INSTANTIATE_TEST_SUITE_P(Backends, Golden,
                         testing::Combine(testing::ValuesIn(built_render_backends()),
                                          testing::Range<std::size_t>(0, std::size(kGoldenCases))),
                         [](const testing::TestParamInfo<Golden::ParamType>& p) {
                           std::string name = std::get<0>(p.param) + "_" + kGoldenCases[std::get<1>(p.param)].name;
                           for (char& ch : name)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return name;
                         });

// Both back-ends in one process and one thread, drawing in turns: each context calls
// through its own table of entry points, so neither draws with the other's objects.
TEST(Backends, TakeTurnsInOneThreadWithTheSameBytes) {
  const std::vector<std::string>& built = built_render_backends();
  if (built.size() < 2) GTEST_SKIP() << "one back-end built in";
  const GoldenCase& c = kGoldenCases[0];
  Renderer egl(on_backend(c.scene(), "egl"));
  Renderer osmesa(on_backend(c.scene(), "osmesa"));
  const std::uint64_t first = test::fnv1a(egl.render(c.state).radiance);
  EXPECT_EQ(test::fnv1a(osmesa.render(c.state).radiance), first);
  EXPECT_EQ(test::fnv1a(egl.render(c.state).radiance), first);
  Renderer egl_again(on_backend(c.scene(), "egl"));  // made while osmesa's context is current
  EXPECT_EQ(test::fnv1a(osmesa.render(c.state).radiance), first);
  EXPECT_EQ(test::fnv1a(egl_again.render(c.state).radiance), first);
  EXPECT_EQ(osmesa.backend(), "osmesa");
  EXPECT_EQ(egl_again.backend(), "egl");
}

// auto takes EGL wherever an EGL context can be made, OSMesa only otherwise; the labels
// name the back-end that drew.
TEST(Backends, AutoTakesEglWhereItInitialises) {
  const Scene s = test::small_scene(64, 48);
  Renderer automatic(s);
  const std::vector<std::string>& built = built_render_backends();
  const bool has_egl = std::find(built.begin(), built.end(), "egl") != built.end();
  bool egl_works = false;
  if (has_egl) {
    try {
      Renderer egl(on_backend(s, "egl"));
      egl_works = true;
    } catch (const std::runtime_error&) {
    }
  }
  EXPECT_EQ(automatic.backend(), egl_works ? "egl" : "osmesa");
  const FrameLabels labels = automatic.render(test::start_state(s)).labels;
  EXPECT_EQ(labels.render_backend, automatic.backend());
  EXPECT_EQ(labels.to_json()["render"]["backend"], automatic.backend());
}

// A name this build lacks is refused before any context is made.
TEST(Backends, UnknownOrMissingBackendIsBadInput) {
  Scene s = test::small_scene(64, 48);
  EXPECT_THROW(Renderer(on_backend(s, "vulkan")), std::invalid_argument);
  for (const std::string name : {"egl", "osmesa"}) {
    const std::vector<std::string>& built = built_render_backends();
    if (std::find(built.begin(), built.end(), name) != built.end()) continue;
    SCOPED_TRACE(name);
    EXPECT_THROW(validate(on_backend(s, name)), core::ConfigError);
    EXPECT_THROW(Renderer(on_backend(s, name)), std::invalid_argument);
  }
}

}  // namespace
}  // namespace lfsim::sim
