// The stress sweep's look and surroundings axes, the photo rate of each cell (PhotoCorpus
// with the cell's conditions), and the transfer verdict between rendered and photo rates.
#include "lfsim/harness/calibrate_sim.hpp"
#include "stress_test_util.hpp"
#include "lfsim/sim/render/renderer.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace lfsim::harness {
namespace {

using test::nominal_grid;
using test::stress_scene;

// One value per camera and geometry axis, a normal and a saturating illumination, two
// looks and three surroundings: 13 cells of 3 renders and 6 composites each.
StressOptions small_grid() {
  StressOptions o;
  o.quick = true;
  o.detectors = {"refined"};
  o.samples = 3;
  o.negatives = 1;
  o.photo_samples = 6;
  o.grid = nominal_grid();
  o.grid.illuminations = {1.0, 100.0};
  o.grid.noises = {30};
  o.grid.appearances = {"white-primary", "none-print-a0.6"};
  o.grid.backgrounds = {"enclosure", "photo", "composite"};
  return o;
}

void expect_one_transfer_row_per_cell(const StressResult& r);

class StressPhotoRate : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { first_ = new StressResult(run_stress(stress_scene(), small_grid())); }
  static void TearDownTestSuite() {
    delete first_;
    first_ = nullptr;
  }
  static const StressCell& cell(const std::string& sweep, double a, double b = 0.0) {
    for (const StressCell* c : cells_of(*first_, sweep, "refined"))
      if (c->a == a && c->b == b) return *c;
    throw std::logic_error("no such cell");
  }
  static StressResult* first_;
};
StressResult* StressPhotoRate::first_ = nullptr;

TEST_F(StressPhotoRate, EveryCellHasItsPhotoCompositesAndATransferRow) {
  ASSERT_EQ(cells_of(*first_, "appearance", "refined").size(), 2u);
  ASSERT_EQ(cells_of(*first_, "background", "refined").size(), 3u);
  for (const StressCell& c : first_->cells) {
    SCOPED_TRACE(c.sweep + " " + c.variant + " " + std::to_string(c.a));
    EXPECT_EQ(c.photo_samples, 6);
    EXPECT_LE(c.photo_correct, c.photo_samples);
    // Identifier-free photographs where the rendered cell has negatives (not distance, angle).
    EXPECT_EQ(c.photo_negatives, c.negatives > 0 ? 1 : 0);
    EXPECT_LE(c.photo_false_positives, c.photo_negatives);
  }
  EXPECT_EQ(cells_of(*first_, "appearance", "refined")[1]->variant, "none-print-a0.6");
  EXPECT_EQ(cells_of(*first_, "appearance", "refined")[1]->a, 0.6);
  EXPECT_EQ(cells_of(*first_, "background", "refined")[1]->variant, "photo");
  expect_one_transfer_row_per_cell(*first_);
}

// 100x the exposure clips the plate to white on the photographs as in the renders: the
// composites follow the cell's brightness, not the corpus's own random one.
TEST_F(StressPhotoRate, ASaturatedCellHasALowerPhotoRateThanNominal) {
  const StressCell& nominal = cell("cast_illumination", 1.0, 1.0);
  const StressCell& bright = cell("cast_illumination", 1.0, 100.0);
  EXPECT_GT(nominal.photo_rate(), 0.5);
  EXPECT_EQ(bright.photo_rate(), 0.0);
  EXPECT_LT(bright.detection_rate(), nominal.detection_rate());
}

// A lighter grid than the fixture's (one look, photographs on the walls only), twice.
TEST(StressPhotoRuns, TwoRunsGiveTheSameBytes) {
  StressOptions o = small_grid();
  o.grid.illuminations = {1.0};
  o.grid.appearances = {"none-print"};
  o.grid.backgrounds = {"photo-walls"};
  const StressResult first = run_stress(stress_scene(), o), second = run_stress(stress_scene(), o);
  EXPECT_EQ(stress_results_csv(first), stress_results_csv(second));
  EXPECT_EQ(stress_transfer_csv(first), stress_transfer_csv(second));
  EXPECT_EQ(stress_report(first, o, 1.0), stress_report(second, o, 1.0));
}

// Every transfer row is one cell's rendered and photo rates with the stated margin.
void expect_one_transfer_row_per_cell(const StressResult& r) {
  std::stringstream csv(stress_transfer_csv(r));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "sweep,a,b,variant,detector,samples,rendered_rate,photo_samples,photo_rate,difference,margin,verdict");
  std::size_t rows = 0;
  while (std::getline(csv, line)) {
    ++rows;
    EXPECT_TRUE(line.ends_with(",agrees") || line.ends_with(",differs")) << line;
  }
  EXPECT_EQ(rows, r.cells.size());
}

// The same frame with two looks: the look reaches the renderer (and only through the scene:
// the same look twice gives the same radiance).
TEST(StressLook, TheAppearanceAxisChangesTheRenderedImage) {
  sim::Scene scene = stress_scene();
  scene.camera.msaa_samples = 1;
  const lfsim::Pose2 follower = scene.follower.start;
  auto render = [&](const std::string& look) {
    const sim::Scene s = with_stress_look(scene, parse_stress_look(look));
    sim::Renderer renderer(s);
    return renderer.render({0.0, leader_pose_for(s, follower, {0.0, 0.8}), follower}).radiance.clone();
  };
  const cv::Mat white_primary = render("white-primary"), none_print = render("none-print-a0.6");
  const cv::Mat again = render("white-primary");
  EXPECT_EQ(cv::norm(white_primary, again, cv::NORM_INF), 0.0);
  // A frame of albedo 0.85 replaced by the surroundings and blocks of another width: many
  // pixels change by far more than a render's rounding.
  cv::Mat diff;
  cv::absdiff(white_primary, none_print, diff);
  const cv::Mat changed = diff.reshape(1) > 0.05;
  EXPECT_GT(cv::countNonZero(changed), 50);
}

TEST(StressLook, NamesParseIntoTheScenesKeys) {
  const StressLook l = parse_stress_look("grey-print-glossy-a1.6");
  EXPECT_EQ(l.frame_colour, "grey");
  EXPECT_EQ(l.inks, "print");
  EXPECT_EQ(l.material, "glossy");
  EXPECT_EQ(l.block_aspect, 1.6);
  EXPECT_EQ(parse_stress_look("none-primary").block_aspect, 1.0);
  for (const char* bad : {"white", "white-print-a0.1", "white-print-glossy-glossy", "white-print-a", "red-print",
                          "white-print-a1-glossy-x"}) {
    SCOPED_TRACE(bad);
    EXPECT_THROW(parse_stress_look(bad), std::invalid_argument);
  }
}

StressCell cell_with(int samples, int correct, int photo_samples, int photo_correct) {
  StressCell c;
  c.sweep = "noise";
  c.a = 30;
  c.detector = "refined";
  c.samples = c.found = samples;
  c.correct = correct;
  c.photo_samples = photo_samples;
  c.photo_correct = photo_correct;
  return c;
}

// The margin is max(0.15, 2 sqrt(p1 (1 - p1) / n1 + p2 (1 - p2) / n2)), worked here by hand.
TEST(StressTransfer, TheVerdictUsesTheStatedMargin) {
  struct Case {
    int n1, k1, n2, k2;
    double margin;
    bool agrees;
  };
  const Case cases[] = {
      {6, 6, 8, 8, 0.15, true},                                      // both perfect: the floor
      {6, 6, 8, 4, 2 * std::sqrt(0.25 / 8), false},                  // 0.5 apart > 0.354
      {6, 3, 8, 4, 2 * std::sqrt(0.25 / 6 + 0.25 / 8), true},        // equal rates
      {6, 5, 8, 8, 2 * std::sqrt(5.0 / 36 / 6), true},               // 0.167 apart < 0.304
      {100, 100, 100, 80, 2 * std::sqrt(0.16 / 100), false},         // 0.2 apart > 0.15
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(std::to_string(c.k1) + "/" + std::to_string(c.n1) + " vs " + std::to_string(c.k2) + "/" +
                 std::to_string(c.n2));
    const StressCell cell = cell_with(c.n1, c.k1, c.n2, c.k2);
    const TransferRow t = transfer_of(cell);
    EXPECT_DOUBLE_EQ(t.difference, double(c.k1) / c.n1 - double(c.k2) / c.n2);
    EXPECT_NEAR(t.margin, std::max(0.15, c.margin), 1e-12);
    EXPECT_EQ(t.agrees, c.agrees);
  }
}

StressResult hand_built() {
  StressResult r;
  r.width = 320;
  r.height = 240;
  r.cells.push_back(cell_with(6, 6, 8, 8));
  r.cells.push_back(cell_with(6, 6, 8, 2));
  r.cells.back().a = 100;
  r.cells.push_back(cell_with(6, 6, 0, 0));  // no composites: not in the transfer table
  r.cells.back().a = 200;
  r.cells.back().photo_negatives = 0;
  r.cells[0].photo_negatives = 4;
  r.cells[0].photo_false_positives = 1;
  nlohmann::json env;
  for (const char* key : {"illumination_scale", "green_gain", "colour_temperature_k", "read_noise_e", "blur_px",
                          "jpeg_quality", "distance_m", "angle_deg"})
    env[key] = nlohmann::json::array({0.5, 2.0});
  env["cast_illumination_cells"] = nlohmann::json::array();
  env["cast_illumination_cells_total"] = 0;
  env["false_positive_rate"] = 0.0;
  env["photo_false_positive_rate"] = 0.25;
  r.summary["refined"] = env;
  return r;
}

TEST(StressTransfer, ReportAndCsvNameTheCellsThatDoNotAgree) {
  const StressResult r = hand_built();
  EXPECT_EQ(stress_transfer(r).size(), 2u);
  StressOptions o;
  o.detectors = {"refined"};
  o.photo_samples = 8;
  const std::string md = stress_report(r, o, 1.0);
  EXPECT_NE(md.find("## Transfer"), std::string::npos) << md;
  EXPECT_NE(md.find("| refined | 1 of 2 (50%) | 1 | 0 | 0.25 |"), std::string::npos) << md;
  EXPECT_NE(md.find("  - noise 100: rendered 100%, photo 25% (+75 points; margin 31)"), std::string::npos) << md;
  const std::string csv = stress_transfer_csv(r);
  EXPECT_NE(csv.find("\nnoise,30,0,,refined,6,1,8,1,0,0.15,agrees\n"), std::string::npos) << csv;
  EXPECT_NE(csv.find("\nnoise,100,0,,refined,6,1,8,0.25,0.75,"), std::string::npos) << csv;
  EXPECT_EQ(csv.find("noise,200"), std::string::npos) << csv;
  std::stringstream results(stress_results_csv(r));
  std::string header, first;
  std::getline(results, header);
  std::getline(results, first);
  EXPECT_TRUE(first.ends_with(",8,8,1,4,1,0.25")) << first;
  EXPECT_EQ(stress_summary(r, o, 1.0)["_grid"]["photo_samples"].get<int>(), 8);
}

}  // namespace
}  // namespace lfsim::harness
