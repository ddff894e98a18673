// The paper's colour test (Section II), P_mark, the refined chroma test and the detector
// API's error handling.
#include "lfsim/test/synth_checker.hpp"

#include "lfsim/vision/colour.hpp"
#include "lfsim/vision/detector.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <limits>
#include <stdexcept>

namespace lfsim::vision {
namespace {

// Reference: the paper's formulas in exact rational arithmetic for f = num / den.
PixelClass reference(int r, int g, int b, std::int64_t num, std::int64_t den) {
  const std::int64_t s = 612 * r + 1202 * g + 233 * b;  // 2^11 G_T
  auto gt = [&](int x) { return den * 2048 * x > num * s; };   // x > f G_T
  auto lt = [&](int x) { return den * 2048 * x < num * s; };   // x < f G_T
  auto le = [&](int x) { return den * 2048 * x <= num * s; };  // x <= f G_T
  if (gt(r) && le(g) && lt(b)) return PixelClass::red;
  if (gt(g) && lt(r) && lt(b)) return PixelClass::green;
  return PixelClass::none;
}

TEST(ColourPaper, TypicalColours) {
  EXPECT_EQ(classify_paper(200, 40, 40), PixelClass::red);
  EXPECT_EQ(classify_paper(40, 160, 60), PixelClass::green);
  EXPECT_EQ(classify_paper(128, 128, 128), PixelClass::none);
  EXPECT_EQ(classify_paper(40, 60, 200), PixelClass::none);
  EXPECT_EQ(classify_paper(0, 0, 0), PixelClass::none);  // G_T = 0: nothing is > 0
  EXPECT_EQ(classify_paper(255, 255, 255), PixelClass::none);
}

// Exhaustive agreement with the exact rational formulas on a dense grid, for the paper's
// factor and two others.
TEST(ColourPaper, MatchesExactFormulasOnGrid) {
  for (const auto& [num, den, f] : {std::tuple{23, 20, 1.15}, std::tuple{1, 1, 1.0},
                                    std::tuple{13, 10, 1.3}}) {
    SCOPED_TRACE(f);
    for (int r = 0; r < 256; r += 3)
      for (int g = 0; g < 256; g += 3)
        for (int b = 0; b < 256; b += 5)
          ASSERT_EQ(classify_paper(static_cast<std::uint8_t>(r), static_cast<std::uint8_t>(g),
                                   static_cast<std::uint8_t>(b), f),
                    reference(r, g, b, num, den))
              << r << ' ' << g << ' ' << b;
  }
}

// The `<=` edge: G exactly equal to f G_T still counts for red; R exactly equal to f G_T
// does not count for green (strict <). Count the exact-equality pixels for f = num / den.
struct EdgeCount {
  int red_edge = 0, green_edge = 0;
};
EdgeCount check_edges(std::int64_t num, std::int64_t den, double f) {
  EdgeCount n;
  for (int r = 0; r < 256; ++r)
    for (int g = 0; g < 256; ++g)
      for (int b = 0; b < 256; ++b) {
        const std::int64_t s = 612 * r + 1202 * g + 233 * b;
        auto eq = [&](int x) { return den * 2048 * x == num * s; };
        auto gt = [&](int x) { return den * 2048 * x > num * s; };
        auto lt = [&](int x) { return den * 2048 * x < num * s; };
        const auto px = classify_paper(static_cast<std::uint8_t>(r), static_cast<std::uint8_t>(g),
                                       static_cast<std::uint8_t>(b), f);
        if (eq(g) && gt(r) && lt(b)) {
          ++n.red_edge;
          EXPECT_EQ(px, PixelClass::red) << r << ' ' << g << ' ' << b;
        }
        if (eq(r) && gt(g) && lt(b)) {
          ++n.green_edge;
          EXPECT_EQ(px, PixelClass::none) << r << ' ' << g << ' ' << b;
        }
      }
  return n;
}

TEST(ColourPaper, EqualityEdges) {
  // With f = 1: both edges occur in 8-bit RGB and are decided as the paper writes them.
  const EdgeCount one = check_edges(1, 1, 1.0);
  EXPECT_GT(one.red_edge, 0);
  EXPECT_GT(one.green_edge, 0);
  // With the paper's f = 1.15 neither can occur: G = f G_T with R > f G_T would need
  // f (612 R + 1202 G) / 2^11 <= G < R, i.e. f < 2^11 / 1814 = 1.129 (and likewise for
  // the green test). So at 1.15 the `<=` never changes a pixel; this pins that fact.
  const EdgeCount paper = check_edges(23, 20, 1.15);
  EXPECT_EQ(paper.red_edge, 0);
  EXPECT_EQ(paper.green_edge, 0);
}

TEST(ColourPaper, RejectsBadFactor) {
  EXPECT_THROW(PaperClassifier(0.0), std::invalid_argument);
  EXPECT_THROW(PaperClassifier(-1.0), std::invalid_argument);
  EXPECT_THROW(PaperClassifier(std::nan("")), std::invalid_argument);
}

TEST(ColourRefined, WhiteBalanceUndoesAGlobalCast) {
  const cv::Mat grey = test::grey_image(64, 48, 100);
  const cv::Mat cast = test::colour_cast(grey, test::Rgb{0.8, 1.4, 0.9});
  const WhiteBalance wb = estimate_white_balance(cast);
  const cv::Vec3b p = cast.at<cv::Vec3b>(10, 10);
  const double b = p[0] * wb.gain_bgr[0], g = p[1] * wb.gain_bgr[1], r = p[2] * wb.gain_bgr[2];
  EXPECT_NEAR(r / g, 1.0, 0.03);
  EXPECT_NEAR(b / g, 1.0, 0.03);
}

TEST(ColourRefined, ClassifiesIdentifierColoursUnderGreenCast) {
  // A cast the paper's fixed factor cannot absorb: the green block's R stays below f G_T
  // but the red block's R no longer exceeds it.
  cv::Mat img = test::floor_texture(96, 64, 3);
  test::draw_patch(img, {24, 32}, {16, 16}, 0, test::Rgb{150, 70, 60});
  test::draw_patch(img, {72, 32}, {16, 16}, 0, test::Rgb{60, 150, 70});
  const cv::Mat cast = test::colour_cast(img, test::Rgb{0.7, 1.45, 0.85});
  const ChromaClassifier cls(estimate_white_balance(cast), ChromaConfig{});
  const auto at = [&](int u, int v) { return cast.ptr<std::uint8_t>(v) + 3 * u; };
  EXPECT_EQ(cls(at(24, 32)), PixelClass::red);
  EXPECT_EQ(cls(at(72, 32)), PixelClass::green);
  EXPECT_EQ(cls(at(48, 10)), PixelClass::none);  // floor
  const PaperClassifier paper;
  EXPECT_NE(paper(at(24, 32)), PixelClass::red);
}

// A printed green (cyan and yellow inks) reflects nearly as much blue as green: it is green
// for refined as it is for the paper's test, while sky and water (blue above green) are not.
TEST(ColourRefined, PrintedBluishGreenIsGreenSkyIsNot) {
  const ChromaClassifier cls;  // unit gains: the pixels as given
  const PaperClassifier paper;
  const auto bgr = [](int r, int g, int b) {
    return std::array<std::uint8_t, 3>{static_cast<std::uint8_t>(b), static_cast<std::uint8_t>(g),
                                       static_cast<std::uint8_t>(r)};
  };
  // Printed greens measured in photo composites (R, G, B), b/g 0.8-0.9.
  for (const auto& p : {bgr(62, 148, 123), bgr(40, 115, 92), bgr(49, 143, 117), bgr(35, 118, 98)}) {
    EXPECT_EQ(paper(p.data()), PixelClass::green);
    EXPECT_EQ(cls(p.data()), PixelClass::green);
    EXPECT_TRUE(cls.is_green(p.data()));
  }
  // Blue above green: sky, sea, a teal wall.
  for (const auto& p : {bgr(90, 160, 220), bgr(20, 120, 170), bgr(60, 140, 160)}) {
    EXPECT_EQ(cls(p.data()), PixelClass::none);
    EXPECT_FALSE(cls.is_green(p.data()));
  }
  // With blue weighed fully (the former test) the printed green is not green.
  ChromaConfig full;
  full.green_blue_weight = 1.0;
  const ChromaClassifier strict(WhiteBalance{}, full);
  EXPECT_EQ(strict(bgr(62, 148, 123).data()), PixelClass::none);
}

// P_mark on an axis-aligned checker whose blocks are whole pixels: red at bottom-left
// columns [c-b, c-1], rows [c, c+b-1], etc. With b >= k, the test passes exactly for
// i in [c-k, c-1], j in [c, c+k-1] (a k x k square of grid points), see docs/paper.md.
TEST(PMark, PassRegionIsExactlyKByK) {
  const int c = 30, b = 12;
  cv::Mat img = test::grey_image(64, 64);
  const cv::Vec3b red(40, 45, 190), green(70, 150, 40);
  for (int v = c - b; v < c + b; ++v)
    for (int u = c - b; u < c + b; ++u) {
      const bool left = u < c, top = v < c;
      img.at<cv::Vec3b>(v, u) = (left == top) ? green : red;  // top-left green, top-right red
    }
  for (const int k : {5, 10}) {
    SCOPED_TRACE(k);
    int hits = 0;
    for (int j = 0; j < 64; ++j)
      for (int i = 0; i < 64; ++i) {
        const bool expect = i >= c - k && i <= c - 1 && j >= c && j <= c + k - 1;
        ASSERT_EQ(p_mark(img, i, j, k), expect) << i << ' ' << j;
        hits += expect;
      }
    EXPECT_EQ(hits, k * k);
  }
  // Probes outside the image are a miss, not an error.
  EXPECT_FALSE(p_mark(img, 60, 30, 10));
  EXPECT_FALSE(p_mark(img, 25, 5, 10));
}

TEST(PMark, ColourSwappedCheckerNeverPasses) {
  test::CheckerSpec spec;
  spec.H = test::checker_homography(32, 32, 12, 0);
  std::swap(spec.red, spec.green);
  cv::Mat img = test::grey_image(64, 64);
  test::draw_checker(img, spec);
  for (int j = 0; j < 64; ++j)
    for (int i = 0; i < 64; ++i) ASSERT_FALSE(p_mark(img, i, j, 10));
}

// A camera whose white balance sat at its limit (red gain 4, blue 0.44, measured on the
// photo corpus) turns the printed red salmon and the green cyan; the frame around is grey,
// so grey world changes nothing and the first pass's colour test finds no red. The retry's
// test by r - g alone and its ring about the diagonals' midpoint find the checker, at its
// centre; with the first pass's colour test in the retry, nothing is found.
TEST(DetectRefined, RetryFindsACheckerWhoseRedTheCameraTurnedSalmon) {
  // Sharp synthetic checker (5 x 5 samples per pixel): the saddle fit is exact to well
  // under this; 0.25 px would be a centre pulled by one block.
  constexpr double kCentreTolPx = 0.1;
  test::CheckerSpec spec;
  spec.H = test::checker_homography(48.3, 47.6, 16, 5);
  spec.red = {191, 159, 141};
  spec.green = {1, 254, 195};
  spec.board = {150, 150, 150};
  cv::Mat img = test::grey_image(96, 96, 140);
  test::draw_checker(img, spec);
  const Detection d = detect_identifier(img);
  ASSERT_TRUE(d.found);
  EXPECT_NEAR(d.u, 48.3, kCentreTolPx);
  EXPECT_NEAR(d.v, 47.6, kCentreTolPx);
  DetectorConfig strict;
  strict.retry_chroma = strict.chroma;
  EXPECT_FALSE(detect_identifier(img, strict).found);
}

TEST(DetectorApi, RejectsBadImagesAndConfig) {
  EXPECT_THROW(detect_identifier(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(detect_identifier(cv::Mat(10, 10, CV_8UC1, cv::Scalar(0))), std::invalid_argument);
  DetectorConfig cfg;
  cfg.coarse_interval_px = 0;
  EXPECT_THROW(detect_identifier(test::grey_image(32, 32), cfg), std::invalid_argument);
  cfg = {};
  cfg.refined_offsets_px.clear();
  EXPECT_THROW(detect_identifier(test::grey_image(32, 32), cfg), std::invalid_argument);
}

// The colour test's settings and gains out of range (NaN included) are refused with the key
// named, before any fixed-point table is built from them.
TEST(DetectorApi, RejectsColourSettingsOutOfRange) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct Bad {
    void (*set)(DetectorConfig&, double);
    double value;
    const char* key;
  };
  const Bad bad[] = {
      {[](DetectorConfig& c, double v) { c.chroma.margin = v; }, nan, "detector config: chroma.margin"},
      {[](DetectorConfig& c, double v) { c.chroma.margin = v; }, -0.1, "detector config: chroma.margin"},
      {[](DetectorConfig& c, double v) { c.chroma.floor_levels = v; }, 300, "detector config: chroma.floor_levels"},
      {[](DetectorConfig& c, double v) { c.retry_chroma.red_blue_weight = v; }, nan, "detector config: retry_chroma.red_blue_weight"},
      {[](DetectorConfig& c, double v) { c.retry_chroma.green_blue_weight = v; }, 1e9, "detector config: retry_chroma.green_blue_weight"},
      {[](DetectorConfig& c, double v) { c.white_balance.max_gain = v; }, 0.5, "detector config: white_balance.max_gain"},
      {[](DetectorConfig& c, double v) { c.white_balance.max_gain = v; }, nan, "detector config: white_balance.max_gain"},
  };
  for (const Bad& b : bad) {
    DetectorConfig cfg;
    b.set(cfg, b.value);
    try {
      detect_identifier(test::grey_image(32, 32), cfg);
      ADD_FAILURE() << b.key << " " << b.value << ": no exception";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(b.key), std::string::npos) << e.what();
    }
  }
  WhiteBalance wb;
  wb.gain_bgr[1] = nan;
  EXPECT_THROW(ChromaClassifier(wb, ChromaConfig{}), std::invalid_argument);
  wb.gain_bgr[1] = -kMaxChromaGain * 2;
  EXPECT_THROW(ChromaClassifier(wb, ChromaConfig{}), std::invalid_argument);
  wb.gain_bgr[1] = kMaxChromaGain;
  EXPECT_NO_THROW(ChromaClassifier(wb, ChromaConfig{}));
}

TEST(DetectorApi, MakeDetectorByName) {
  for (const std::string name : {"paper", "refined", "opencv_baseline", "apriltag", "aruco"}) {
    const auto d = make_detector(name);
    EXPECT_EQ(d->name(), name);
    EXPECT_FALSE(d->detect(test::grey_image(64, 48)).found);
  }
  try {
    make_detector("sift");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("paper, refined, opencv_baseline, apriltag, aruco"), std::string::npos);
  }
}

// The baseline finds a clean, large identifier near its centre (it is a fair yardstick).
TEST(DetectorApi, BaselineFindsCleanIdentifier) {
  cv::Mat img = test::floor_texture(320, 240, 5);
  test::CheckerSpec spec;
  spec.H = test::checker_homography(150.5, 110.5, 20, 0);
  test::draw_checker(img, spec);
  const Detection d = detect_opencv_baseline(img);
  ASSERT_TRUE(d.found);
  EXPECT_NEAR(d.u, 150.5, 3.0);
  EXPECT_NEAR(d.v, 110.5, 3.0);
}

// Same input, same output, bit for bit.
TEST(DetectorApi, Deterministic) {
  const test::SampleFrame f = test::make_sample_frame();
  const Detection a = detect_identifier(f.image), b = detect_identifier(f.image);
  EXPECT_EQ(a.u, b.u);
  EXPECT_EQ(a.v, b.v);
  EXPECT_EQ(a.marks, b.marks);
}

}  // namespace
}  // namespace lfsim::vision

namespace lfsim::vision {
namespace {

// The early-exit tests used by the refined scan agree with the full classifier everywhere.
TEST(ColourRefined, FastTestsMatchClassifier) {
  WhiteBalance wb;
  wb.gain_bgr = {1.3, 0.8, 1.1};
  const ChromaClassifier cls(wb, ChromaConfig{});
  for (int r = 0; r < 256; r += 3)
    for (int g = 0; g < 256; g += 3)
      for (int b = 0; b < 256; b += 3) {
        const std::uint8_t p[3] = {static_cast<std::uint8_t>(b), static_cast<std::uint8_t>(g),
                                   static_cast<std::uint8_t>(r)};
        ASSERT_EQ(cls.is_red(p), cls(p) == PixelClass::red) << r << ' ' << g << ' ' << b;
        ASSERT_EQ(cls.is_green(p), cls(p) == PixelClass::green) << r << ' ' << g << ' ' << b;
      }
}

// The early exits are thresholds on the stored red (or green) for each stored green (or red),
// derived from the gain tables: they must decide exactly as the balanced values do, at every
// pair (r, g), for gains at the clamps, gains of 1 with the retry's colour test, a negative
// gain (its table decreases, where the thresholds must stand aside), the largest margin the
// thresholds take (3), one above it (where they stand aside too), and no floor. b = 0 is
// where the thresholds (the full tests with b' = 0) are tight.
TEST(ColourRefined, FastTestsMatchClassifierOnEveryRedGreenPair) {
  struct Case {
    const char* name;
    std::array<double, 3> gain_bgr;
    ChromaConfig chroma;
  };
  const Case cases[] = {{"grey world", {1.3, 0.8, 1.1}, ChromaConfig{}},
                        {"clamps", {2.5, 0.4, 2.5}, ChromaConfig{}},
                        {"clamps swapped", {0.4, 2.5, 0.4}, ChromaConfig{}},
                        {"retry", {1.0, 1.0, 1.0}, DetectorConfig{}.retry_chroma},
                        {"negative gain", {1.0, -0.5, 1.2}, ChromaConfig{}},
                        {"margin 3", {1.2, 0.9, 1.1}, ChromaConfig{3.0, 6.0, 0.7, 1.0}},
                        {"margin above 3", {1.2, 0.9, 1.1}, ChromaConfig{3.5, 6.0, 0.7, 1.0}},
                        {"no floor", {0.7, 1.4, 1.0}, ChromaConfig{0.22, 0.0, 0.7, 1.0}}};
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    WhiteBalance wb;
    wb.gain_bgr = c.gain_bgr;
    const ChromaClassifier cls(wb, c.chroma);
    for (int r = 0; r < 256; ++r)
      for (int g = 0; g < 256; ++g)
        for (const int b : {0, 37, 128, 255}) {
          const std::uint8_t p[3] = {static_cast<std::uint8_t>(b), static_cast<std::uint8_t>(g),
                                     static_cast<std::uint8_t>(r)};
          ASSERT_EQ(cls.is_red(p), cls(p) == PixelClass::red) << r << ' ' << g << ' ' << b;
          ASSERT_EQ(cls.is_green(p), cls(p) == PixelClass::green) << r << ' ' << g << ' ' << b;
        }
  }
}

}  // namespace
}  // namespace lfsim::vision
