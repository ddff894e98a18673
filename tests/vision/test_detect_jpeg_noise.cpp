// Refined mode under heavy JPEG compression (4:2:0 chroma) and on dark, noisy frames
// without the identifier. The JPEG table in docs/vision-detection.md is printed by
//   build/tests/lfsim_vision_tests --gtest_filter='DetectJpegNoise.*'
#include "lfsim/test/synth_checker.hpp"

#include "lfsim/vision/detector.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <vector>

namespace lfsim::vision {
namespace {

using test::Rgb;

struct JpegStats {
  int n = 0, found = 0;
  double median = 0;
};

double median_of(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// 320 x 240 textured floor with the identifier (block_px, rolled 12 deg, mild perspective)
// at 4 x 4 sub-pixel offsets of its centre, JPEG-compressed at `quality` by cv::imencode.
void run_jpeg(double block_px, int quality, JpegStats& refined, JpegStats& paper) {
  DetectorConfig paper_cfg;
  paper_cfg.mode = DetectMode::paper;
  std::vector<double> er, ep;
  for (int oy = 0; oy < 4; ++oy)
    for (int ox = 0; ox < 4; ++ox) {
      cv::Mat img = test::floor_texture(320, 240, 31);
      test::CheckerSpec spec;
      spec.H = test::checker_homography(160.1 + 0.25 * ox, 120.2 + 0.25 * oy, block_px, 12.0, 0.08, -0.05, 0.9, 0.05);
      test::draw_checker(img, spec);
      const cv::Point2d c = test::checker_centre(spec.H);
      const cv::Mat j = test::jpeg(img, quality);
      const Detection r = detect_identifier(j);
      const Detection p = detect_identifier(j, paper_cfg);
      ++refined.n;
      ++paper.n;
      if (r.found) ++refined.found, er.push_back(std::hypot(r.u - c.x, r.v - c.y));
      if (p.found) ++paper.found, ep.push_back(std::hypot(p.u - c.x, p.v - c.y));
    }
  refined.median = median_of(er);
  paper.median = median_of(ep);
}

// OpenCV's JPEG writer subsamples chroma 2 x 2 (4:2:0, libjpeg's default): a red/green
// pattern alternating every column with equal luma loses almost all of its chroma, while a
// grey pattern alternating in luma keeps most of its contrast. Pinned so that the tests
// below measure what they claim to.
TEST(DetectJpegNoise, OpenCvJpegSubsamplesChroma) {
  cv::Mat chroma(64, 64, CV_8UC3), luma(64, 64, CV_8UC3);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      chroma.at<cv::Vec3b>(y, x) = x % 2 ? cv::Vec3b(60, 90, 200) : cv::Vec3b(60, 153, 70);  // B, G, R
      luma.at<cv::Vec3b>(y, x) = x % 2 ? cv::Vec3b(180, 180, 180) : cv::Vec3b(60, 60, 60);
    }
  auto swing = [](const cv::Mat& m, int ch0, int ch1) {
    double s = 0;
    for (int x = 16; x < 48; ++x) {
      const cv::Vec3b a = m.at<cv::Vec3b>(32, x), b = m.at<cv::Vec3b>(32, x + 1);
      s += std::abs((a[ch0] - a[ch1]) - (b[ch0] - b[ch1]));
    }
    return s / 32;
  };
  const double chroma_in = swing(chroma, 2, 1), chroma_out = swing(test::jpeg(chroma, 95), 2, 1);
  const cv::Mat lj = test::jpeg(luma, 95);
  double luma_out = 0;
  for (int x = 16; x < 48; ++x) luma_out += std::abs(lj.at<cv::Vec3b>(32, x)[1] - lj.at<cv::Vec3b>(32, x + 1)[1]);
  luma_out /= 32;
  EXPECT_LT(chroma_out, 0.2 * chroma_in);  // R - G alternation: 4:2:0 averages it away
  EXPECT_GT(luma_out, 0.7 * 120);          // luma alternation: kept at full resolution
}

// Quality 50 and 20 with 4:2:0 chroma. Refined must find every identifier at quality 50
// and all but 2 of 16 at quality 20, with a median error <= 0.6 px, and be at least as
// good as paper mode (found count, and median within 0.05 px of paper's or better).
TEST(DetectJpegNoise, RefinedUnderHeavyJpegAtLeastAsGoodAsPaper) {
  std::printf("| jpeg quality | block px | refined found | refined median px | paper found | paper median px |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (const int q : {50, 20})
    for (const double block : {10.0, 14.0}) {
      SCOPED_TRACE("quality " + std::to_string(q) + " block " + std::to_string(block));
      JpegStats r, p;
      run_jpeg(block, q, r, p);
      std::printf("| %d | %.0f | %d/%d | %.3f | %d/%d | %.3f |\n", q, block, r.found, r.n, r.median, p.found,
                  p.n, p.median);
      // Measured: q50 16/16 (medians 0.50 and 0.18 px), q20 14/16 and 16/16 (0.39, 0.31).
      EXPECT_GE(r.found, q >= 50 ? r.n : r.n - 2);
      EXPECT_LE(r.median, 0.6);
      EXPECT_GE(r.found, p.found);
      if (p.found > 0) {
        EXPECT_LE(r.median, p.median + 0.05);
      }
    }
}

// A frame whose top half is black sky under heavy read noise (clipped at 0, so the dark
// pixels take random red, green and blue casts), the bottom half a floor. Relative to
// their brightness, such pixels are strongly coloured; the ring's minimum signal in terms
// of the image's chroma noise keeps them from forming a checker.
cv::Mat dark_sky_and_noise(cv::Mat img, double sigma, std::uint64_t seed) {
  img(cv::Rect(0, 0, img.cols, img.rows / 2)).setTo(cv::Scalar(2, 2, 2));
  // Demosaicing correlates neighbouring pixels: noise blurred by 0.6 px, scaled by 1.9 to
  // keep about sigma per channel.
  cv::Mat n(img.size(), CV_32FC3), f;
  cv::RNG rng(seed);
  rng.fill(n, cv::RNG::NORMAL, 0.0, sigma * 1.9);
  cv::GaussianBlur(n, n, cv::Size(0, 0), 0.6);
  img.convertTo(f, CV_32FC3);
  f += n;
  cv::Mat out;
  f.convertTo(out, CV_8UC3);
  return out;
}

TEST(DetectJpegNoise, DarkNoiseIsNotACheckerButTheIdentifierStillIs) {
  DetectorConfig unguarded;
  unguarded.ring_min_signal_sigmas = 0;
  int false_positives = 0, unguarded_false_positives = 0, found = 0, trials = 0;
  for (const double sigma : {6.0, 12.0, 20.0})
    for (std::uint64_t seed = 1; seed <= 8; ++seed) {
      SCOPED_TRACE("sigma " + std::to_string(sigma) + " seed " + std::to_string(seed));
      const cv::Mat m = dark_sky_and_noise(test::floor_texture(320, 240, 100 + seed), sigma, 100 + seed);
      ++trials;
      const Detection d = detect_identifier(m);
      EXPECT_FALSE(d.found) << "at " << d.u << ", " << d.v;
      false_positives += d.found;
      unguarded_false_positives += detect_identifier(m, unguarded).found;
      // Positive control: the same noise with the identifier on the floor.
      cv::Mat img = test::floor_texture(320, 240, 100 + seed);
      test::CheckerSpec spec;
      spec.H = test::checker_homography(170.3, 180.6, 12.0, 8.0);
      test::draw_checker(img, spec);
      img = dark_sky_and_noise(img, sigma, 100 + seed);
      const Detection p = detect_identifier(img);
      const cv::Point2d c = test::checker_centre(spec.H);
      if (p.found && std::hypot(p.u - c.x, p.v - c.y) < 1.0) ++found;
    }
  std::printf("dark noise: %d/%d false positives (without the minimum signal: %d/%d); identifier found %d/%d\n",
              false_positives, trials, unguarded_false_positives, trials, found, trials);
  EXPECT_EQ(found, trials);
  // The condition is what rejects them: without it, dark noise does form checkers.
  EXPECT_GT(unguarded_false_positives, 0);
}

// In weak light a dark green ink keeps little of its r - g while the red keeps much: the
// green sectors fall below the minimum signal that dark noise never reaches, the red ones
// stay far above it. The weak-ink rule (ring_weak_ink_floor, ring_strong_ink_factor) finds
// such identifiers; the same frames without one give no detection.
TEST(DetectJpegNoise, AWeakInkBesideAStrongOneIsFoundAndNoiseStillIsNot) {
  DetectorConfig every_sector;  // the floor on every sector, as before the rule
  every_sector.ring_weak_ink_floor = 1.0;
  int found = 0, found_every_sector = 0, false_positives = 0, trials = 0;
  for (const double sigma : {5.0, 7.0})
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
      SCOPED_TRACE("sigma " + std::to_string(sigma) + " seed " + std::to_string(seed));
      cv::Mat floor = test::floor_texture(320, 240, 200 + seed) * 0.3;
      cv::Mat img = floor.clone();
      test::CheckerSpec spec;
      spec.H = test::checker_homography(160.4, 176.7, 12.0, 6.0);
      spec.red = {120, 32, 28};
      spec.green = {34, 46, 36};
      spec.board = {62, 62, 60};
      test::draw_checker(img, spec);
      img = dark_sky_and_noise(img, sigma, 200 + seed);
      ++trials;
      const cv::Point2d c = test::checker_centre(spec.H);
      const Detection d = detect_identifier(img);
      if (d.found && std::hypot(d.u - c.x, d.v - c.y) < 1.0) ++found;
      const Detection e = detect_identifier(img, every_sector);
      if (e.found && std::hypot(e.u - c.x, e.v - c.y) < 1.0) ++found_every_sector;
      const Detection n = detect_identifier(dark_sky_and_noise(floor, sigma, 200 + seed));
      EXPECT_FALSE(n.found) << "at " << n.u << ", " << n.v;
      false_positives += n.found;
    }
  std::printf("weak green ink: found %d/%d (every sector at the floor: %d/%d); without it %d/%d false positives\n",
              found, trials, found_every_sector, trials, false_positives, trials);
  // Measured: 11/12 found, 3/12 with every sector held to the floor; no false positive.
  EXPECT_GE(found, trials - 1);
  // The rule is what finds them: with every sector held to the floor most are missed.
  EXPECT_LT(found_every_sector, trials / 2);
}

TEST(DetectJpegNoise, WeakInkSettingsOutOfRangeAreRefused) {
  for (const double bad : {0.0, -0.5, 1.5}) {
    DetectorConfig c;
    c.ring_weak_ink_floor = bad;
    EXPECT_THROW(detect_identifier(cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(0)), c), std::invalid_argument) << bad;
  }
  DetectorConfig c;
  c.ring_strong_ink_factor = 0.5;
  EXPECT_THROW(detect_identifier(cv::Mat(8, 8, CV_8UC3, cv::Scalar::all(0)), c), std::invalid_argument);
}

}  // namespace
}  // namespace lfsim::vision
