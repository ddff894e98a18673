// Fiducial tags on the plate: the renderer's AprilTag and ArUco bitmaps decoded by the
// libraries' own detectors, their corners against the labels (which are projections of
// the plate's geometry, not read from the image), and the detectors' behaviour on images
// without the tag.
#include "render_test_util.hpp"

#include "lfsim/vision/detector.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace lfsim::sim {
namespace {

// A detector's corner against the projected corner. The edges are box-filtered over
// about one pixel and the detectors read 8-bit sRGB: the encoding puts the ramp's
// mid-grey at 21 % linear coverage, so a dark square's edges look about 0.3 px inside
// their true place (measured: up to 0.35 px, docs/fiducials.md); 0.5 px bounds that and
// the detectors' own line fits.
constexpr double kCornerTolPx = 0.5;

Scene tag_scene(const std::string& kind, int tag_id = 0, double range_m = 0.8) {
  Scene s = test::small_scene(640, 480, range_m);
  s.camera.supersample = 4;
  s.leader.identifier.kind = kind;
  s.leader.identifier.tag_id = tag_id;
  return s;
}

cv::Mat render_bgr(const Scene& s, FrameLabels* labels = nullptr) {
  Renderer r(s);
  const RenderOutput& out = r.render(test::start_state(s));
  if (labels != nullptr) *labels = out.labels;
  cv::Mat bgr;
  cv::cvtColor(test::srgb8(out.radiance), bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

void expect_decoded(const std::string& kind, int tag_id) {
  SCOPED_TRACE(kind + " id " + std::to_string(tag_id));
  const Scene s = tag_scene(kind, tag_id);
  FrameLabels labels;
  const cv::Mat bgr = render_bgr(s, &labels);
  ASSERT_TRUE(labels.tag.has_value());
  ASSERT_TRUE(labels.tag->corners_px.has_value());
  ASSERT_TRUE(labels.visible);
  vision::DetectorConfig cfg;
  cfg.tag.id = tag_id;
  cfg.tag.quad_decimate = 1;
  const vision::Detection d = vision::make_detector(kind, cfg)->detect(bgr);
  ASSERT_TRUE(d.found);
  EXPECT_EQ(d.id, tag_id);
  ASSERT_TRUE(d.corners.has_value());
  for (std::size_t i = 0; i < 4; ++i) {
    SCOPED_TRACE("corner " + std::to_string(i));
    const Eigen::Vector2d& want = (*labels.tag->corners_px)[i];
    const cv::Point2d got = (*d.corners)[i];
    EXPECT_NEAR(got.x, want.x(), kCornerTolPx);
    EXPECT_NEAR(got.y, want.y(), kCornerTolPx);
  }
  EXPECT_NEAR(d.u, labels.centre_px->x(), kCornerTolPx);
  EXPECT_NEAR(d.v, labels.centre_px->y(), kCornerTolPx);
}

TEST(TagRender, AprilTagDecodesWithLabelledCorners) { expect_decoded("apriltag", 0); }
TEST(TagRender, ArucoDecodesWithLabelledCorners) { expect_decoded("aruco", 0); }
TEST(TagRender, OtherIdsDecodeAsThemselves) {
  expect_decoded("apriltag", 17);
  expect_decoded("aruco", 33);
}

// Same scene, same bytes: two renderers draw the tag identically, and another id differs.
TEST(TagRender, Deterministic) {
  for (const std::string kind : {"apriltag", "aruco"}) {
    SCOPED_TRACE(kind);
    Scene s = tag_scene(kind);
    s.camera.supersample = 1;
    const std::uint64_t a = test::fnv1a(render_bgr(s)), b = test::fnv1a(render_bgr(s));
    EXPECT_EQ(a, b);
    s.leader.identifier.tag_id = 3;
    EXPECT_NE(test::fnv1a(render_bgr(s)), a);
  }
}

// Only the configured id is reported, and nothing where there is no tag: the checker
// plate, and a tag of the other kind.
TEST(TagDetect, NoFalsePositives) {
  const cv::Mat checker = render_bgr(tag_scene("checker"));
  const cv::Mat april17 = render_bgr(tag_scene("apriltag", 17));
  const cv::Mat aruco0 = render_bgr(tag_scene("aruco", 0));
  for (const std::string kind : {"apriltag", "aruco"}) {
    SCOPED_TRACE(kind);
    const auto det = vision::make_detector(kind);
    const vision::Detection d = det->detect(checker);
    EXPECT_FALSE(d.found);
    EXPECT_EQ(d.candidates, 0);
    EXPECT_FALSE(d.corners.has_value());
    EXPECT_FALSE(det->detect(april17).found);  // apriltag decodes 17 but reports only id 0
  }
  EXPECT_FALSE(vision::make_detector("apriltag")->detect(aruco0).found);
  EXPECT_EQ(vision::make_detector("apriltag")->detect(april17).candidates, 1);
}

TEST(TagDetect, BadConfigIsRejected) {
  auto bad = [](const std::string& kind, void (*set)(vision::TagDetectorConfig&)) {
    vision::DetectorConfig cfg;
    set(cfg.tag);
    EXPECT_THROW(vision::make_detector(kind, cfg), std::invalid_argument);
  };
  bad("apriltag", [](vision::TagDetectorConfig& t) { t.family = "DICT_4X4_50"; });
  bad("aruco", [](vision::TagDetectorConfig& t) { t.family = "tag36h11"; });
  bad("apriltag", [](vision::TagDetectorConfig& t) { t.id = 587; });
  bad("aruco", [](vision::TagDetectorConfig& t) { t.id = -1; });
  bad("apriltag", [](vision::TagDetectorConfig& t) { t.quad_decimate = 0.5; });
  bad("apriltag", [](vision::TagDetectorConfig& t) { t.nthreads = 0; });
  EXPECT_THROW(vision::make_detector("qr"), std::invalid_argument);
  EXPECT_THROW(vision::make_detector("aruco")->detect(cv::Mat(10, 10, CV_8UC1)), std::invalid_argument);
}

// The bitmap comes from the library's table: apriltag_to_image's black border ring and
// white quiet zone, drawMarker's border; ids are distinct images.
TEST(TagDetect, BitmapsHaveTheLibrariesLayout) {
  for (const vision::TagFamily& f : vision::tag_families()) {
    SCOPED_TRACE(f.name);
    const cv::Mat a = vision::tag_bitmap(f.kind, f.name, 0), b = vision::tag_bitmap(f.kind, f.name, f.ids - 1);
    ASSERT_EQ(a.rows, f.cells);
    ASSERT_EQ(a.cols, f.cells);
    const int q = (f.cells - f.black_cells) / 2;
    for (int i = 0; i < f.cells; ++i) {
      EXPECT_EQ(a.at<unsigned char>(0, i), 255);
      EXPECT_EQ(a.at<unsigned char>(i, f.cells - 1), 255);
    }
    for (int i = q; i < f.cells - q; ++i) {
      EXPECT_EQ(a.at<unsigned char>(q, i), 0);
      EXPECT_EQ(a.at<unsigned char>(i, q), 0);
    }
    EXPECT_GT(cv::norm(a, b, cv::NORM_L1), 0.0);
    EXPECT_THROW(vision::tag_bitmap(f.kind, f.name, f.ids), std::invalid_argument);
  }
}

// A far tag's cells, far below a pixel, average to grey under the box filter rather than
// alias to black or white: the pixel at its centre lies well between the white frame
// beside it and black.
TEST(TagRender, FarTagIsGreyNotAliased) {
  // 9 m in a 20 m arena: the depth buffer still separates the plate from the body 2 mm
  // in front of it (a far plane of 320 m), and a 32 mm tag's cells are 0.25 px.
  Scene s = tag_scene("apriltag", 0, 9.0);
  s.camera.supersample = 1;
  s.world.size = {20.0, 20.0};
  s.leader.identifier.block_size_m = 0.02;
  s.leader.identifier.border_m = 0.1;  // a wide white frame around the tag, the reference
  FrameLabels labels;
  Renderer r(s);
  const RenderOutput& out = r.render(test::start_state(s));
  labels = out.labels;
  ASSERT_TRUE(labels.tag && labels.tag->corners_px);
  const auto& c = *labels.tag->corners_px;
  const double side = (c[1] - c[0]).norm();
  ASSERT_LT(side / 8.0, 0.5);  // cells under half a pixel
  // The plate's centre pixel: black and white cells mixed, nowhere near either ink.
  const cv::Vec3f v = out.radiance.at<cv::Vec3f>(static_cast<int>(std::lround(labels.centre_px->y())),
                                                 static_cast<int>(std::lround(labels.centre_px->x())));
  const cv::Vec3f white_ref = out.radiance.at<cv::Vec3f>(static_cast<int>(std::lround(labels.centre_px->y())),
                                                         static_cast<int>(std::lround(labels.centre_px->x() - 3)));
  EXPECT_GT(v[1], 0.15f * white_ref[1]);
  EXPECT_LT(v[1], 0.85f * white_ref[1]);
}

}  // namespace
}  // namespace lfsim::sim
