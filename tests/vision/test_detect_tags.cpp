// Golden cases for the fiducial detectors: a stored frame of each tag, captured through
// the default CMOS camera at 320x240, and its labels (tests/data/tags/KIND.expected: the
// family and id, then the labelled corners in the library's order and the centre, all
// projected from the plate's geometry, not read from the image).
#include "lfsim/vision/detector.hpp"
#include "lfsim/vision/image_file.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

namespace lfsim::vision {
namespace {

// The camera's demosaicing and sRGB curve pull a dark square's edges inward on every
// side alike (measured: up to 0.48 px for apriltag, 0.91 px for aruco on this 29 px tag);
// the shifts cancel at the centre (measured 0.05 and 0.10 px).
constexpr double kCornerTolPx = 1.0;
constexpr double kCentreTolPx = 0.15;

struct Expected {
  std::string family;
  int id = -1;
  TagCorners corners;
  cv::Point2d centre;
};

Expected read_expected(const std::string& path) {
  std::ifstream in(path);
  std::string line, text;
  while (std::getline(in, line))
    if (!line.empty() && line[0] != '#') text += line + "\n";
  std::istringstream s(text);
  Expected e;
  s >> e.family >> e.id;
  for (cv::Point2d& p : e.corners) s >> p.x >> p.y;
  s >> e.centre.x >> e.centre.y;
  if (!s) ADD_FAILURE() << path << ": unreadable";
  return e;
}

void check_golden(const std::string& kind) {
  SCOPED_TRACE(kind);
  const std::string base = std::string(LFSIM_TEST_DATA_DIR) + "/tags/" + kind;
  const Expected e = read_expected(base + ".expected");
  const cv::Mat img = read_image(base + ".png");
  DetectorConfig cfg;
  cfg.tag.family = e.family;
  cfg.tag.id = e.id;
  const Detection d = make_detector(kind, cfg)->detect(img);
  ASSERT_TRUE(d.found);
  EXPECT_EQ(d.id, e.id);
  ASSERT_TRUE(d.corners.has_value());
  for (std::size_t i = 0; i < 4; ++i) {
    SCOPED_TRACE("corner " + std::to_string(i));
    EXPECT_NEAR((*d.corners)[i].x, e.corners[i].x, kCornerTolPx);
    EXPECT_NEAR((*d.corners)[i].y, e.corners[i].y, kCornerTolPx);
  }
  EXPECT_NEAR(d.u, e.centre.x, kCentreTolPx);
  EXPECT_NEAR(d.v, e.centre.y, kCentreTolPx);
  // Another id of the family is not reported.
  cfg.tag.id = e.id + 1;
  EXPECT_FALSE(make_detector(kind, cfg)->detect(img).found);
}

TEST(DetectTagGolden, AprilTag) { check_golden("apriltag"); }
TEST(DetectTagGolden, Aruco) { check_golden("aruco"); }

}  // namespace
}  // namespace lfsim::vision
