// Golden case: the bundled sample frame tests/data/sample.png and its expected centre in
// tests/data/sample.expected ("u v tolerance_px", the truth from the generator).
//
// Both files come from test::make_sample_frame (lfsim/test/synth_checker.hpp). To
// regenerate them: build/tools/lfsim_make_sample_frame tests/data
#include "lfsim/test/synth_checker.hpp"

#include "lfsim/vision/detector.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <string>

namespace lfsim::vision {
namespace {

const std::string kPng = std::string(LFSIM_TEST_DATA_DIR) + "/sample.png";
const std::string kExpected = std::string(LFSIM_TEST_DATA_DIR) + "/sample.expected";
// The expected centre is the generator's truth, to the file's 6 decimals.
constexpr double kExpectedDigitsPx = 1e-6;

// The stored PNG is what the generator makes (lossless PNG, deterministic generator): the
// file and its description cannot drift apart.
TEST(SampleImage, FileMatchesGenerator) {
  const cv::Mat stored = cv::imread(kPng, cv::IMREAD_COLOR);
  ASSERT_FALSE(stored.empty()) << kPng;
  const test::SampleFrame f = test::make_sample_frame();
  ASSERT_EQ(stored.size(), f.image.size());
  cv::Mat diff;
  cv::absdiff(stored, f.image, diff);
  double max_diff = 0;
  cv::minMaxLoc(diff.reshape(1), nullptr, &max_diff);
  // A libm differing in the last bit may flip a rounding somewhere: at most one level.
  EXPECT_LE(max_diff, 1.0);
}

// The stored centre is the generator's: the description cannot drift from the image.
TEST(SampleImage, ExpectedCentreMatchesGenerator) {
  std::ifstream in(kExpected);
  double u = 0, v = 0, tol = 0;
  in >> u >> v >> tol;
  ASSERT_TRUE(in) << kExpected << ": expected 'u v tolerance_px'";
  const test::SampleFrame f = test::make_sample_frame();
  EXPECT_NEAR(u, f.centre.x, kExpectedDigitsPx);
  EXPECT_NEAR(v, f.centre.y, kExpectedDigitsPx);
}

TEST(SampleImage, RefinedFindsTheGoldenCentre) {
  std::ifstream in(kExpected);
  ASSERT_TRUE(in) << kExpected;
  double u = 0, v = 0, tol = 0;
  in >> u >> v >> tol;
  ASSERT_TRUE(in) << kExpected << ": expected 'u v tolerance_px'";
  const cv::Mat img = cv::imread(kPng, cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << kPng;
  const Detection d = detect_identifier(img);
  ASSERT_TRUE(d.found);
  EXPECT_NEAR(d.u, u, tol);
  EXPECT_NEAR(d.v, v, tol);
}

}  // namespace
}  // namespace lfsim::vision
