// Refined against paper on photo composites (lfsim/sim/dataset/photo_corpus.hpp): the identifier on
// real photographs under perspective, with white-balance casts, exposure, blur, noise and
// JPEG, none of it made by the renderer. The corpus is generated here from the installed
// wallpapers (setup.sh installs mate-backgrounds and ukui-wallpapers) with a fixed seed.
#include "lfsim/sim/dataset/photo_corpus.hpp"
#include "lfsim/vision/detector.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

namespace {

using lfsim::sim::dataset::PhotoCorpus;
using lfsim::sim::dataset::PhotoSample;
using lfsim::vision::Detection;
using lfsim::vision::DetectMode;
using lfsim::vision::DetectorConfig;

constexpr std::uint64_t kSeed = 20260101;
constexpr int kImages = 200;
constexpr double kFoundTolPx = 3.0;   // farther than this is not the identifier
constexpr double kStrictTolPx = 1.0;  // refined's bound where paper is within kFoundTolPx
// Measured with this seed (docs/vision-detection.md, "Photographs"): paper within 3 px on 103
// identifiers, refined not within 1 px on 1 of them; blocks >= 12 px 68/68, 8-12 px 35/35;
// false positives 1/54. The bounds sit about one image beyond the measured values.
constexpr double kMaxPaperOnlyShare = 0.02;
constexpr double kFloorLargeBlocks = 0.98;
constexpr double kFloorMediumBlocks = 0.95;
constexpr double kMaxFalsePositiveShare = 0.04;

struct Tally {
  int n = 0, hits = 0;
  double rate() const { return n ? static_cast<double>(hits) / n : 1.0; }
};

bool within(const Detection& d, const PhotoSample& s, double tol) {
  return d.found && std::hypot(d.u - s.u, d.v - s.v) <= tol;
}

TEST(DetectPhotos, RefinedHoldsWherePaperFindsAndOnFloorsPerGroup) {
  std::unique_ptr<PhotoCorpus> corpus;
  try {
    corpus = std::make_unique<PhotoCorpus>(lfsim::sim::dataset::default_photo_dirs());
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  DetectorConfig paper_cfg;
  paper_cfg.mode = DetectMode::paper;
  const DetectorConfig refined_cfg;
  int paper_ok = 0, paper_only = 0, negatives = 0, false_pos = 0;
  Tally large, medium;
  std::string paper_only_list;
  for (int i = 0; i < kImages; ++i) {
    const PhotoSample s = corpus->make(kSeed, static_cast<std::uint64_t>(i));
    const Detection refined = lfsim::vision::detect_identifier(s.bgr8, refined_cfg);
    if (!s.has_identifier) {
      ++negatives;
      false_pos += refined.found;
      continue;
    }
    const Detection paper = lfsim::vision::detect_identifier(s.bgr8, paper_cfg);
    if (within(paper, s, kFoundTolPx)) {
      ++paper_ok;
      if (!within(refined, s, kStrictTolPx)) {
        ++paper_only;
        paper_only_list.append(" ").append(std::to_string(i));
      }
    }
    Tally* group = s.block_px >= 12 ? &large : s.block_px >= 8 ? &medium : nullptr;
    if (group) {
      ++group->n;
      group->hits += within(refined, s, kFoundTolPx);
    }
  }
  std::printf("paper within 3 px %d, refined not within 1 px of those %d; blocks >= 12 px %d/%d, 8-12 px %d/%d; "
              "false positives %d/%d\n",
              paper_ok, paper_only, large.hits, large.n, medium.hits, medium.n, false_pos, negatives);
  ASSERT_GT(paper_ok, 50) << "corpus too small to judge";
  EXPECT_LE(paper_only, kMaxPaperOnlyShare * paper_ok) << "paper within 3 px, refined not within 1 px:" << paper_only_list;
  EXPECT_GE(large.rate(), kFloorLargeBlocks) << large.hits << "/" << large.n;
  EXPECT_GE(medium.rate(), kFloorMediumBlocks) << medium.hits << "/" << medium.n;
  ASSERT_GT(negatives, 20);
  EXPECT_LE(false_pos, kMaxFalsePositiveShare * negatives) << false_pos << "/" << negatives;
}

// The same corpus without the retry on unbalanced pixels: refined then misses identifiers
// whose printed green the grey-world balance turned blue (the failure the retry fixes), so
// the comparison above can fail.
TEST(DetectPhotos, WithoutTheUnbalancedRetryRefinedMissesWhatPaperFinds) {
  std::unique_ptr<PhotoCorpus> corpus;
  try {
    corpus = std::make_unique<PhotoCorpus>(lfsim::sim::dataset::default_photo_dirs());
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  DetectorConfig paper_cfg;
  paper_cfg.mode = DetectMode::paper;
  DetectorConfig refined_cfg;
  refined_cfg.refined_unbalanced_retry = false;
  int paper_ok = 0, paper_only = 0;
  for (int i = 0; i < kImages / 4; ++i) {
    const PhotoSample s = corpus->make(kSeed, static_cast<std::uint64_t>(i));
    if (!s.has_identifier) continue;
    if (!within(lfsim::vision::detect_identifier(s.bgr8, paper_cfg), s, kFoundTolPx)) continue;
    ++paper_ok;
    paper_only += !within(lfsim::vision::detect_identifier(s.bgr8, refined_cfg), s, kStrictTolPx);
  }
  EXPECT_GT(paper_only, kMaxPaperOnlyShare * paper_ok) << paper_only << "/" << paper_ok;
}

// The same corpus's identifier-free images without the two checks against look-alikes:
// the edge-direction test (parallel red/green stripes) and the stored-pixel sign (grey
// world turning a one-coloured scene's dark pixels red and green). Each check is what keeps
// the false positives within the bound above.
TEST(DetectPhotos, WithoutTheLookAlikeChecksFalsePositivesRise) {
  std::unique_ptr<PhotoCorpus> corpus;
  try {
    corpus = std::make_unique<PhotoCorpus>(lfsim::sim::dataset::default_photo_dirs());
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  DetectorConfig loose;
  loose.min_edge_direction_ratio = 0.0;
  loose.ring_stored_sign = false;
  const DetectorConfig refined_cfg;
  int negatives = 0, loose_fp = 0, refined_fp = 0;
  for (int i = 0; i < kImages; ++i) {
    const PhotoSample s = corpus->make(kSeed, static_cast<std::uint64_t>(i));
    if (s.has_identifier) continue;
    ++negatives;
    loose_fp += lfsim::vision::detect_identifier(s.bgr8, loose).found;
    refined_fp += lfsim::vision::detect_identifier(s.bgr8, refined_cfg).found;
  }
  EXPECT_GT(loose_fp, kMaxFalsePositiveShare * negatives) << loose_fp << "/" << negatives;
  EXPECT_LT(refined_fp, loose_fp);
}

}  // namespace
