// Refined mode under image degradations, paper mode and the OpenCV baseline beside it, and
// both modes on scenes without the identifier.
#include "lfsim/test/synth_checker.hpp"

#include "lfsim/vision/detector.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <functional>
#include <string>
#include <vector>

namespace lfsim::vision {
namespace {

using test::Rgb;

struct Condition {
  std::string name;
  std::function<cv::Mat(const cv::Mat&)> apply;
};

std::vector<Condition> conditions() {
  return {
      {"clean", [](const cv::Mat& m) { return m.clone(); }},
      {"green cast", [](const cv::Mat& m) { return test::colour_cast(m, Rgb{0.8, 1.4, 0.85}); }},
      {"red cast", [](const cv::Mat& m) { return test::colour_cast(m, Rgb{1.4, 0.85, 0.8}); }},
      {"blue cast", [](const cv::Mat& m) { return test::colour_cast(m, Rgb{0.8, 0.9, 1.45}); }},
      {"weak light", [](const cv::Mat& m) { return test::add_noise(test::colour_cast(m, Rgb{0.22, 0.22, 0.22}), 1.5, 3); }},
      {"bright light", [](const cv::Mat& m) { return test::colour_cast(m, Rgb{1.7, 1.7, 1.7}, 25); }},
      {"noise s=8", [](const cv::Mat& m) { return test::add_noise(m, 8.0, 5); }},
      {"blur s=1.5", [](const cv::Mat& m) { return test::blur(m, 1.5); }},
      {"jpeg q=75", [](const cv::Mat& m) { return test::jpeg(m, 75); }},
      {"dim+cast+blur+noise", [](const cv::Mat& m) {
         const cv::Mat c = test::colour_cast(m, Rgb{0.3, 0.45, 0.28});  // dim, green-heavy
         return test::add_noise(test::blur(c, 0.8), 2.5, 9);
       }},
  };
}

struct Scene {
  cv::Mat image;
  cv::Point2d centre;
};

// 320 x 240 textured floor, the identifier (block ~block_px, turned, mild perspective)
// and a red and a green distractor.
Scene identifier_scene(double block_px, double rot_deg, std::uint64_t seed) {
  Scene s;
  s.image = test::floor_texture(320, 240, seed);
  test::draw_patch(s.image, {60, 180}, {30, 24}, 10, Rgb{185, 40, 38});
  test::draw_patch(s.image, {270, 50}, {22, 34}, -15, Rgb{45, 140, 60});
  test::CheckerSpec spec;
  spec.H = test::checker_homography(171.3, 118.6, block_px, rot_deg, 0.08, -0.05, 0.9, 0.05);
  test::draw_checker(s.image, spec);
  s.centre = test::checker_centre(spec.H);
  return s;
}

// Refined: found within this of the truth under every condition. Noise, JPEG and blur
// move a saddle fit on ~10-px blocks by a few hundredths to tenths of a pixel.
constexpr double kRobustTolPx = 0.5;
// Paper mode on 16-px blocks: found under every condition, within this. Its centre is the
// corner of the coarse grid refined by the paper's block walk; measured 0.03-0.25 px
// (docs/vision-detection.md), so 0.5 px leaves twice the worst case.
constexpr double kPaperTolPx = 0.5;
// Paper mode on 8-px blocks mostly misses (blocks between k_i / 2 and k_i pass its coarse
// test only on a small region); when it does report, the centre is as good as on 16 px.
// The OpenCV baseline's centre is the midpoint of two blob centroids: on a clean checker
// within this (measured 0.95-1.98 px: its masks lose the anti-aliased edge pixels).
constexpr double kBaselineCleanTolPx = 2.5;
// Under a strong red or green cast the floor enters one of its masks and the midpoint
// moves by more than this (measured 7.7-11.4 px): what the structure check buys.
constexpr double kBaselineCastMinErrPx = 5.0;

double error_px(const Detection& d, cv::Point2d truth) { return std::hypot(d.u - truth.x, d.v - truth.y); }

// The error of each mode is also recorded as a test property ("<mode> err px", -1 for a
// miss): build/tests/lfsim_vision_tests --gtest_filter='DetectRobust.*' --gtest_output=json
// gives the table of docs/vision-detection.md.
TEST(DetectRobust, RefinedUnderCastsIlluminationNoiseBlurJpeg) {
  DetectorConfig paper_cfg;
  paper_cfg.mode = DetectMode::paper;
  for (const double block : {8.0, 16.0}) {
    const Scene base = identifier_scene(block, 12.0, 11);
    for (const Condition& c : conditions()) {
      const std::string name = c.name + " block " + std::to_string(static_cast<int>(block));
      SCOPED_TRACE(name);
      const cv::Mat img = c.apply(base.image);
      const Detection r = detect_identifier(img);
      const Detection p = detect_identifier(img, paper_cfg);
      const Detection o = detect_opencv_baseline(img);
      const std::pair<const char*, const Detection*> modes[] = {{"paper", &p}, {"refined", &r}, {"opencv_baseline", &o}};
      for (const auto& [mode, d] : modes)
        ::testing::Test::RecordProperty(name + ": " + mode + " err px",
                                        std::to_string(d->found ? error_px(*d, base.centre) : -1.0));

      ASSERT_TRUE(r.found);
      EXPECT_LE(error_px(r, base.centre), kRobustTolPx);

      if (block >= 16.0) {

        EXPECT_TRUE(p.found);

      }
      if (p.found) {
        EXPECT_LE(error_px(p, base.centre), kPaperTolPx);
      }

      if (c.name == "weak light") {
        EXPECT_FALSE(o.found) << "its fixed V and S floors reject the dark blocks";
      } else {
        ASSERT_TRUE(o.found);
        EXPECT_GT(error_px(o, base.centre), error_px(r, base.centre)) << "refined beats the baseline";
        if (c.name == "clean" || c.name == "blue cast" || c.name == "bright light" || c.name == "noise s=8") {
          EXPECT_LE(error_px(o, base.centre), kBaselineCleanTolPx);
        }
        if (c.name == "green cast" || c.name == "red cast") {
          EXPECT_GT(error_px(o, base.centre), kBaselineCastMinErrPx);
        }
      }
    }
  }
}

// Heavy JPEG compression of small, dim identifiers: JPEG keeps chroma at half resolution
// and quantises it coarsely (the "Known limits" section of docs/vision-detection.md).
// Well-exposed frames: found within this down to quality 40 (measured 0.016-0.65 px; the
// largest, quality 40 with 16 px blocks, was 0.57 px before green joined the saddle fit:
// under 4:2:0 green and chroma share the same half-resolution Cr error,
// docs/vision-detection.md, "Green in the saddle fit").
constexpr double kHeavyJpegTolPx = 0.7;
// Dim (x0.3, green-heavy) frames may be missed (8-px blocks at quality 60 are), but a
// reported centre is within this (measured 0.22-0.79 px).
constexpr double kHeavyJpegDimTolPx = 1.0;

TEST(DetectRobust, HeavyJpeg) {
  for (const double block : {8.0, 16.0})
    for (const int q : {40, 60, 80})
      for (const bool dim : {false, true}) {
        // Appended piecewise: GCC 12 warns falsely on "q" + std::string under -Wrestrict.
        std::string name = "quality ";
        name.append(std::to_string(q)).append(dim ? " dim" : "").append(" block ");
        name.append(std::to_string(static_cast<int>(block)));
        SCOPED_TRACE(name);
        const Scene base = identifier_scene(block, 12.0, 11);
        const cv::Mat img =
            test::jpeg(dim ? test::colour_cast(base.image, Rgb{0.3, 0.45, 0.28}) : base.image, q);
        const Detection r = detect_identifier(img);
        ::testing::Test::RecordProperty(name + ": refined err px",
                                        std::to_string(r.found ? error_px(r, base.centre) : -1.0));
        if (!dim) {
          ASSERT_TRUE(r.found);
          EXPECT_LE(error_px(r, base.centre), kHeavyJpegTolPx);
        } else if (r.found) {
          EXPECT_LE(error_px(r, base.centre), kHeavyJpegDimTolPx);
        }
      }
}

// Scenes with red and green things that are not the identifier. Refined may not report a
// detection under a neutral, a strongly green-cast and a weak exposure. Paper mode is held
// to the neutral exposure only: under a green cast its fixed factor turns the floor
// "green", and an L of three blocks plus floor is then a checker to it.
std::vector<std::pair<std::string, cv::Mat>> non_identifier_scenes() {
  std::vector<std::pair<std::string, cv::Mat>> out;
  const Rgb red{185, 40, 38}, green{45, 140, 60};
  auto floor = [](std::uint64_t seed) { return test::floor_texture(320, 240, seed); };
  {
    cv::Mat m = floor(21);
    for (int n = 0; n < 4; ++n) {
      test::draw_patch(m, {40.0 + 70 * n, 60}, {28, 22}, 8.0 * n, red);
      test::draw_patch(m, {55.0 + 70 * n, 170}, {24, 30}, -6.0 * n, green);
    }
    out.emplace_back("separate red and green patches", m);
  }
  {
    cv::Mat m = floor(22);
    // Touching pairs: red|green side by side, green|red side by side.
    test::draw_patch(m, {60, 60}, {20, 20}, 0, red);
    test::draw_patch(m, {80, 60}, {20, 20}, 0, green);
    test::draw_patch(m, {200, 60}, {20, 20}, 5, green);
    test::draw_patch(m, {220, 62}, {20, 20}, 5, red);
    // Stacked pairs: red above green, green above red.
    test::draw_patch(m, {60, 160}, {20, 20}, 0, red);
    test::draw_patch(m, {60, 180}, {20, 20}, 0, green);
    test::draw_patch(m, {150, 160}, {20, 20}, 0, green);
    test::draw_patch(m, {150, 180}, {20, 20}, 0, red);
    // L-shape: three blocks of the checker, the fourth missing.
    test::draw_patch(m, {250, 160}, {16, 16}, 0, green);
    test::draw_patch(m, {266, 160}, {16, 16}, 0, red);
    test::draw_patch(m, {250, 176}, {16, 16}, 0, red);
    out.emplace_back("red|green pairs and an L of three blocks", m);
  }
  {
    // A 2x2 checker with the colours swapped (top row red | green): not the identifier.
    cv::Mat m = floor(23);
    test::CheckerSpec spec;
    spec.H = test::checker_homography(160.4, 120.2, 14, 8);
    std::swap(spec.red, spec.green);
    test::draw_checker(m, spec);
    out.emplace_back("colour-swapped checker", m);
  }
  {
    // Red and green stripes (a flag-like pattern): long pairs of edges but no 2x2 corner.
    cv::Mat m = floor(24);
    for (int n = 0; n < 6; ++n)
      test::draw_patch(m, {160, 40.0 + 30 * n}, {200, 14}, 0, n % 2 ? red : green);
    out.emplace_back("red/green stripes", m);
  }
  return out;
}

TEST(DetectRobust, NoDetectionOnScenesWithoutTheIdentifier) {
  DetectorConfig paper_cfg;
  paper_cfg.mode = DetectMode::paper;
  for (const auto& [name, img] : non_identifier_scenes()) {
    for (const Condition& c : {conditions()[0], conditions()[1], conditions()[4]}) {
      SCOPED_TRACE(name + " / " + c.name);
      const cv::Mat m = c.apply(img);
      const Detection r = detect_identifier(m);
      EXPECT_FALSE(r.found) << "refined at " << r.u << ", " << r.v;
      if (c.name == "clean") {
        const Detection p = detect_identifier(m, paper_cfg);
        EXPECT_FALSE(p.found) << "paper at " << p.u << ", " << p.v;
      }
    }
  }
}

// The baseline pairs any red blob with the nearest green one: it reports the pairs scene
// as an identifier. Pinned so that the comparison in the docs stays true.
TEST(DetectRobust, OpenCvBaselineIsFooledByRedGreenPairs) {
  const auto scenes = non_identifier_scenes();
  EXPECT_TRUE(detect_opencv_baseline(scenes[1].second).found);
}

}  // namespace
}  // namespace lfsim::vision
