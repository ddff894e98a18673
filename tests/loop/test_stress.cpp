// The stress sweep reproduces the paper's known failures and the refined detector's
// envelope contains the paper mode's.
#include "lfsim/harness/stress.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <string>
#include <utility>

namespace lfsim::harness {
namespace {

class StressSweep : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // The scene's own 640x480 (the quick sweep takes seconds). At 320x240 one cell
    // fails for refined and not for paper: green gain 1.6 at 8x light clips the red
    // blocks to (255, 200, 70), below refined's relative-chroma margin while paper's
    // looser factor still calls them red (docs/vision-detection.md, "Known limits").
    const sim::Scene scene = sim::default_scene();
    StressOptions o;
    o.quick = true;
    o.detectors = {"paper", "refined"};
    // Two looks and the scene's own surroundings, without photo composites: the photo rate
    // and the other axes have tests of their own (test_stress_transfer.cpp) at 320x240.
    o.grid.appearances = {"white-primary", "none-print-a0.6"};
    o.grid.backgrounds = {"enclosure"};
    o.photo_samples = 0;
    result_ = new StressResult(run_stress(scene, o));
  }
  static void TearDownTestSuite() {
    delete result_;
    result_ = nullptr;
  }
  static const StressCell& cell(const std::string& det, double cast, double illumination) {
    for (const StressCell* c : cells_of(*result_, "cast_illumination", det))
      if (c->a == cast && c->b == illumination) return *c;
    throw std::logic_error("no such cell");
  }
  static StressResult* result_;
};
StressResult* StressSweep::result_ = nullptr;

// One cell per grid point and detector, each in its sweep's axis order.
TEST_F(StressSweep, EveryGridPointHasOneCellPerDetector) {
  const StressResult& r = *result_;
  const std::pair<const char*, std::size_t> sweeps[] = {
      {"cast_illumination", r.casts.size() * r.illuminations.size()},
      {"temperature", r.temperatures.size()},
      {"noise", r.noises.size()},
      {"blur", r.blurs.size()},
      {"jpeg", r.jpegs.size()},
      {"distance", r.distances.size()},
      {"angle", r.angles.size()},
      {"appearance", r.appearances.size()},
      {"background", r.backgrounds.size()}};
  std::size_t total = 0;
  for (const char* det : {"paper", "refined"})
    for (const auto& [sweep, points] : sweeps) {
      SCOPED_TRACE(std::string(sweep) + " " + det);
      EXPECT_GT(points, 0u);
      EXPECT_EQ(cells_of(r, sweep, det).size(), points);
      total += points;
    }
  EXPECT_EQ(r.cells.size(), total);
  const std::vector<const StressCell*> temps = cells_of(r, "temperature", "refined");
  for (std::size_t i = 0; i < temps.size() && i < r.temperatures.size(); ++i) EXPECT_EQ(temps[i]->a, r.temperatures[i]);
}

// The counts of each cell are consistent: correct <= found <= samples, false positives
// <= negatives, and a median error exactly when something was found.
TEST_F(StressSweep, EveryCellsCountsAreConsistent) {
  for (const StressCell& c : result_->cells) {
    SCOPED_TRACE(c.sweep + " " + c.detector + " " + std::to_string(c.a) + " " + std::to_string(c.b));
    EXPECT_GT(c.samples, 0);
    EXPECT_GE(c.correct, 0);
    EXPECT_LE(c.correct, c.found);
    EXPECT_LE(c.found, c.samples);
    EXPECT_GE(c.false_positives, 0);
    EXPECT_LE(c.false_positives, c.negatives);
    EXPECT_EQ(std::isfinite(c.centre_error_median_px), c.found > 0);
    if (c.found > 0) {
      EXPECT_GE(c.centre_error_median_px, 0.0);
    }
  }
}

// At nominal both modes find every identifier; only the refined centre is held to the
// 1 px criterion here, since the paper's mean of marks is biased by up to a few pixels
// under perspective (docs/vision-detection.md).
TEST_F(StressSweep, BothModesWorkAtNominal) {
  const StressCell& paper = cell("paper", 1.0, 1.0);
  EXPECT_EQ(paper.found, paper.samples);
  EXPECT_EQ(cell("refined", 1.0, 1.0).detection_rate(), 1.0);
}

// The paper's fixed 1.15 factor on a luma threshold: a strong green cast pushes red
// blocks below the red test, and deep underexposure leaves too little contrast.
TEST_F(StressSweep, PaperModeKnownFailuresAreReproduced) {
  const double strongest_cast = result_->casts.back();
  const double darkest = result_->illuminations.front();
  EXPECT_LT(cell("paper", strongest_cast, 1.0).detection_rate(), 0.99);
  EXPECT_LT(cell("paper", 1.0, darkest).detection_rate(), 0.99);
  EXPECT_EQ(cell("refined", strongest_cast, 1.0).detection_rate(), 1.0);
}

TEST_F(StressSweep, RefinedEnvelopeContainsThePaperEnvelope) {
  const nlohmann::json& paper = result_->summary.at("paper");
  const nlohmann::json& refined = result_->summary.at("refined");
  for (const char* axis : {"illumination_scale", "green_gain", "colour_temperature_k", "read_noise_e", "blur_px",
                           "jpeg_quality", "distance_m", "angle_deg"}) {
    SCOPED_TRACE(axis);
    if (paper[axis].is_null()) continue;
    ASSERT_FALSE(refined[axis].is_null());
    const double p_lo = paper[axis][0].get<double>(), p_hi = paper[axis][1].get<double>();
    const double r_lo = refined[axis][0].get<double>(), r_hi = refined[axis][1].get<double>();
    EXPECT_LE(std::min(r_lo, r_hi), std::min(p_lo, p_hi));
    EXPECT_GE(std::max(r_lo, r_hi), std::max(p_lo, p_hi));
  }
  std::set<std::pair<double, double>> refined_cells;
  for (const auto& c : refined["cast_illumination_cells"])
    refined_cells.emplace(c[0].get<double>(), c[1].get<double>());
  for (const auto& c : paper["cast_illumination_cells"]) {
    SCOPED_TRACE(c.dump());
    EXPECT_TRUE(refined_cells.count({c[0].get<double>(), c[1].get<double>()}));
  }
}

}  // namespace
}  // namespace lfsim::harness
