// Accuracy of both detector modes on clean synthetic checkers: a grid of sub-pixel
// offsets, block sizes, rotations and perspective tilts. The test prints the table quoted
// in docs/vision-detection.md:
//   build/tests/lfsim_vision_tests --gtest_filter='DetectAccuracy.*'
#include "lfsim/test/synth_checker.hpp"

#include "lfsim/vision/detector.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

namespace lfsim::vision {
namespace {

using test::CheckerSpec;

struct Case {
  double block_px, rot_deg;
  bool persp;  // strong perspective: tilt (0.25, -0.15) per block, aspect 0.75, shear 0.2
};

struct Stats {
  int n = 0, found = 0;
  double median = 0, p95 = 0, max = 0;
};

Stats run_grid(const DetectorConfig& cfg, const Case& c, int offsets_per_axis) {
  std::vector<double> err;
  Stats s;
  const int size = static_cast<int>(std::max(64.0, 4.0 * c.block_px + 40.0));
  for (int oy = 0; oy < offsets_per_axis; ++oy)
    for (int ox = 0; ox < offsets_per_axis; ++ox) {
      cv::Mat img = test::grey_image(size, size);
      CheckerSpec spec;
      const double cu = size / 2 + static_cast<double>(ox) / offsets_per_axis + 0.13;
      const double cv_ = size / 2 + static_cast<double>(oy) / offsets_per_axis + 0.07;
      spec.H = c.persp ? test::checker_homography(cu, cv_, c.block_px, c.rot_deg, 0.25, -0.15, 0.75, 0.2)
                       : test::checker_homography(cu, cv_, c.block_px, c.rot_deg);
      test::draw_checker(img, spec);
      const Detection d = detect_identifier(img, cfg);
      ++s.n;
      if (!d.found) continue;
      ++s.found;
      err.push_back(std::hypot(d.u - cu, d.v - cv_));
    }
  if (err.empty()) return s;
  std::sort(err.begin(), err.end());
  s.median = err[err.size() / 2];
  s.p95 = err[std::min(err.size() - 1, static_cast<std::size_t>(0.95 * static_cast<double>(err.size())))];
  s.max = err.back();
  return s;
}

void print_row(const char* mode, const Case& c, const Stats& s) {
  std::printf("| %-7s | %5.1f | %4.0f | %-5s | %3d/%-3d | %6.3f | %6.3f | %6.3f |\n", mode,
              c.block_px, c.rot_deg, c.persp ? "yes" : "no", s.found, s.n, s.median, s.p95, s.max);
}

void print_header() {
  std::printf("| mode    | block px | rot deg | persp | found   | median px | p95 px | max px |\n");
  std::printf("|---------|-------|------|-------|---------|--------|--------|--------|\n");
}

// Refined: its documented target (docs/vision-detection.md), median error <= 0.1 px on clean images over offsets,
// rotations up to 30 degrees and perspective. Per case, the median must meet it and
// every offset must be found.
constexpr double kRefinedMedianTolPx = 0.1;
// Worst case per cell: the saddle fit on bilinearly resampled pixels locks slightly towards
// pixel positions (largest, ~0.09 px, for axis-aligned edges); 8-bit quantisation and 1/25
// px supersampling add a few hundredths.
constexpr double kRefinedMaxTolPx = 0.25;
constexpr double kRefinedSmallPerspTolPx = 0.6;

TEST(DetectAccuracy, RefinedSubPixelOverOffsetsRotationsPerspective) {
  DetectorConfig cfg;  // refined
  print_header();
  for (double block : {6.0, 10.0, 20.0, 40.0})
    for (double rot : {0.0, 10.0, 20.0, 30.0})
      for (bool persp : {false, true}) {
        const Case c{block, rot, persp};
        SCOPED_TRACE(testing::Message() << "block " << block << " rot " << rot << " persp " << persp);
        const Stats s = run_grid(cfg, c, 4);
        print_row("refined", c, s);
        EXPECT_EQ(s.found, s.n);
        if (block < 10 && persp) {
          // Under this strong perspective a 6-px block shrinks to ~3.5 px on its far side:
          // the window cannot stay clear of the outer edges and the estimate is pulled.
          EXPECT_LE(s.max, kRefinedSmallPerspTolPx);
        } else {
          EXPECT_LE(s.median, kRefinedMedianTolPx);
          EXPECT_LE(s.max, kRefinedMaxTolPx);
        }
      }
}

// Small blocks, below the paper's k_i: found by refined at small rotations.
TEST(DetectAccuracy, RefinedFindsFourPixelBlocks) {
  DetectorConfig cfg;
  for (double block : {4.0, 5.0})
    for (double rot : {0.0, 5.0}) {
      const Case c{block, rot, false};
      SCOPED_TRACE(testing::Message() << "block " << block << " rot " << rot);
      const Stats s = run_grid(cfg, c, 4);
      print_row("refined", c, s);
      EXPECT_EQ(s.found, s.n);
      EXPECT_LE(s.median, 0.2);
    }
}

// Paper mode: Algorithm 1's mean of fine marks. Axis-aligned blocks >= k_i are found and
// the mean sits within a pixel; under rotation and tilt it is biased by up to a few
// pixels (docs/paper.md), which is what `refined` removes.
constexpr double kPaperAlignedTolPx = 1.0;
constexpr double kPaperSkewedTolPx = 4.0;

TEST(DetectAccuracy, PaperModeAlignedAndSkewed) {
  DetectorConfig cfg;
  cfg.mode = DetectMode::paper;
  print_header();
  for (double block : {10.0, 20.0, 40.0})
    for (double rot : {0.0, 10.0, 20.0})
      for (bool persp : {false, true}) {
        const Case c{block, rot, persp};
        SCOPED_TRACE(testing::Message() << "block " << block << " rot " << rot << " persp " << persp);
        const Stats s = run_grid(cfg, c, 4);
        print_row("paper", c, s);
        if (rot == 0.0 && !persp) {
          EXPECT_EQ(s.found, s.n);
          EXPECT_LE(s.max, kPaperAlignedTolPx);
        } else if (s.found > 0) {
          EXPECT_LE(s.max, kPaperSkewedTolPx);
        }
      }
}

// A block narrower than k_i / 2 can never pass the paper's coarse test (the four probes
// cannot fall into the four blocks): the paper's limit that refined lifts.
TEST(DetectAccuracy, PaperModeMissesBlocksBelowHalfCoarseOffset) {
  DetectorConfig cfg;
  cfg.mode = DetectMode::paper;
  const Stats s = run_grid(cfg, Case{4.0, 0.0, false}, 3);
  EXPECT_EQ(s.found, 0);
}

}  // namespace
}  // namespace lfsim::vision
