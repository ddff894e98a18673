// The stress sweep's options and text outputs, without running a sweep.
#include "lfsim/harness/stress.hpp"

#include "lfsim/test/files.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace lfsim::harness {
namespace {

StressResult two_cells() {
  StressResult r;
  r.width = 640;
  r.height = 480;
  StressCell c;
  c.sweep = "blur";
  c.a = 0.1;
  c.detector = "refined";
  c.samples = 16;
  c.found = 16;
  c.correct = 15;
  c.negatives = 6;
  c.false_positives = 1;
  c.centre_error_median_px = 0.123456789;
  r.cells.push_back(c);
  c.a = 4;
  c.found = 0;
  c.correct = 0;
  c.centre_error_median_px = std::numeric_limits<double>::quiet_NaN();
  r.cells.push_back(c);
  nlohmann::json env;
  for (const char* key : {"illumination_scale", "green_gain", "colour_temperature_k", "read_noise_e", "blur_px",
                          "jpeg_quality", "distance_m", "angle_deg"})
    env[key] = nlohmann::json::array({0.5, 2.0});
  env["blur_px"] = nullptr;
  env["cast_illumination_cells"] = nlohmann::json::array({{1.0, 1.0}});
  env["cast_illumination_cells_total"] = 4;
  env["false_positive_rate"] = 1.0 / 6;
  r.summary["refined"] = env;
  return r;
}

StressOptions refined_only() {
  StressOptions o;
  o.detectors = {"refined"};
  return o;
}

TEST(StressWriters, ResultsCsvHeaderAndValues) {
  std::stringstream csv(stress_results_csv(two_cells()));
  std::string header, first, second;
  std::getline(csv, header);
  std::getline(csv, first);
  std::getline(csv, second);
  EXPECT_EQ(header,
            "sweep,a,b,variant,detector,samples,found,correct,detection_rate,negatives,false_positives,"
            "false_positive_rate,centre_error_median_px,photo_samples,photo_correct,photo_rate,photo_negatives,"
            "photo_false_positives,photo_false_positive_rate");
  // No photo composites: their rates are empty, as NaN is.
  EXPECT_EQ(first, "blur,0.1,0,,refined,16,16,15,0.9375,6,1,0.16666666666666666,0.123456789,0,0,,0,0,");
  EXPECT_TRUE(second.ends_with(",refined,16,0,0,0,6,1,0.16666666666666666,,0,0,,0,0,")) << second;  // NaN: empty
}

TEST(StressWriters, SummaryKeepsTheEnvelopesAndAddsTheGrid) {
  StressOptions o = refined_only();
  o.quick = true;
  const nlohmann::json s = stress_summary(two_cells(), o, 12.5);
  EXPECT_EQ(s["refined"]["green_gain"][1].get<double>(), 2.0);
  EXPECT_EQ(s["_grid"]["quick"].get<bool>(), true);
  EXPECT_EQ(s["_grid"]["width"].get<int>(), 640);
  EXPECT_EQ(s["_grid"]["seconds"].get<double>(), 12.5);
  EXPECT_EQ(s["_grid"]["envelope_rate"].get<double>(), 0.99);
}

TEST(StressWriters, ReportStatesEveryEnvelope) {
  const std::string md = stress_report(two_cells(), refined_only(), 12.34);
  EXPECT_NE(md.find("Images 640x480, full grid, 2 cells, 12.3 s."), std::string::npos) << md;
  EXPECT_NE(md.find("| refined | 0.5 to 2x | 0.5 to 2x | 0.5 to 2 K | 0.5 to 2 e- | fails at the nominal value |"),
            std::string::npos)
      << md;
  EXPECT_NE(md.find("| 1 of 4 | 0.167 |"), std::string::npos) << md;
  EXPECT_NE(md.find("Below that already at the nominal value of: motion blur."), std::string::npos) << md;
}

TEST(StressOptions, DefaultGridsAreTheDocumentedOnes) {
  StressOptions o;
  o.quick = true;
  EXPECT_EQ(o.resolved_grid().casts, (std::vector<double>{0.7, 1.0, 1.6, 2.5}));
  EXPECT_EQ(o.resolved_samples(), 6);
  o.quick = false;
  o.grid.distances = {1.0, 2.0};
  const StressGrid g = o.resolved_grid();
  EXPECT_EQ(g.distances, (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(g.angles, (std::vector<double>{0, 15, 30, 45, 60, 70}));
  EXPECT_EQ(o.resolved_negatives(), 6);
}

TEST(StressOptions, BadValuesNameTheKeyAndRange) {
  StressOptions o;
  o.grid.jpegs = {100, 50.5};
  try {
    validate(o);
    FAIL() << "a fractional JPEG quality was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "stress option jpegs: 50.5 is outside the allowed range [1, 100] (whole numbers)");
  }
  o = StressOptions{};
  o.detectors = {"sift"};
  EXPECT_THROW(validate(o), std::invalid_argument);
}

TEST(StressOptions, GridFileSetsOptionsAndReportsTheLine) {
  const test::ScratchDir dir("lfsim-stress-grid");
  const std::filesystem::path good = dir / "good.yaml", bad = dir / "bad.yaml";
  test::write_text(good, "quick: true\nsamples: 3\ndistances: [0.5, 1]\ndetectors: [paper, refined]\n");
  test::write_text(bad, "quick: true\nangles: [0, 95]\n");
  StressOptions o;
  load_stress_grid(good.string(), o);
  EXPECT_TRUE(o.quick);
  EXPECT_EQ(o.samples, 3);
  EXPECT_EQ(o.grid.distances, (std::vector<double>{0.5, 1.0}));
  EXPECT_EQ(o.detectors, (std::vector<std::string>{"paper", "refined"}));
  try {
    load_stress_grid(bad.string(), o);
    FAIL() << "an angle of 95 deg was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), bad.string() + ":2: angles: 95 is outside the allowed range [0, 89]");
  }
  std::filesystem::remove(good);
  std::filesystem::remove(bad);
}

}  // namespace
}  // namespace lfsim::harness
