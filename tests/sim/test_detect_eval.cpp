// Scoring the detectors on a dataset (lfsim::sim::dataset::evaluate_detectors, `lfsim
// detect-eval`) on the committed photo-corpus subset (tests/data/photo-corpus/README.md):
// the report against an independent count made here from the label files and the
// detectors, the targets and the property, and mutations that those assertions catch.
#include "lfsim/sim/dataset/detect_eval.hpp"

#include "lfsim/test/cli.hpp"
#include "lfsim/test/files.hpp"
#include "lfsim/vision/detector.hpp"
#include "lfsim/vision/image_file.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
namespace ds = lfsim::sim::dataset;
using nlohmann::json;

const fs::path kSubset = fs::path(LFSIM_TEST_DATA_DIR) / "photo-corpus";
constexpr double kFoundPx = 3.0;   // the tool's default: a detection within this is the identifier
constexpr double kStrictPx = 1.0;  // refined's bound where paper is found (the property)

std::vector<fs::path> subset_dirs() { return {kSubset / "render", kSubset / "composite"}; }

const ds::DetectEvalReport& subset_report() {
  static const ds::DetectEvalReport r = ds::evaluate_detectors(subset_dirs());
  return r;
}

// What the targets and the property say about `detector` in `r`, one line per failure.
std::vector<std::string> failures(const ds::DetectEvalReport& r, const std::string& detector) {
  std::vector<std::string> out;
  for (const ds::TargetResult& t : ds::check_targets(r))
    if (t.detector == detector && !t.pass) out.push_back(t.what + " " + std::to_string(t.value));
  for (const std::string& id : r.violations) out.push_back("property: " + id);
  return out;
}

// The labels read directly (not through the dataset reader) and refined run on every image.
struct Independent {
  int positives = 0, negatives = 0, refined_fp = 0;
  std::map<std::string, std::pair<int, int>> groups;  // name -> (n, refined found)
  int paper_found = 0, violations = 0;
};

Independent count_independently() {
  Independent c;
  auto paper = lfsim::vision::make_detector("paper");
  auto refined = lfsim::vision::make_detector("refined");
  for (const fs::path& dir : subset_dirs())
    for (const auto& e : fs::directory_iterator(dir / "labels")) {
      std::ifstream in(e.path());
      const json labels = json::parse(in);
      const cv::Mat img = lfsim::vision::read_image((dir / "images" / (e.path().stem().string() + ".jpg")).string());
      const lfsim::vision::Detection p = paper->detect(img), q = refined->detect(img);
      const json& id = labels["identifier"];
      if (!id["visible"].get<bool>()) {
        ++c.negatives;
        c.refined_fp += q.found;
        continue;
      }
      ++c.positives;
      const double u = id["centre_px"][0], v = id["centre_px"][1], b = id["block_px"];
      const auto err = [&](const lfsim::vision::Detection& d) { return d.found ? std::hypot(d.u - u, d.v - v) : INFINITY; };
      auto& g = c.groups[b >= 12 ? ">= 12 px" : b >= 8 ? "8-12 px" : "< 8 px"];
      ++g.first;
      g.second += err(q) <= kFoundPx;
      if (err(p) <= kFoundPx) {
        ++c.paper_found;
        c.violations += !(err(q) <= kStrictPx);
      }
    }
  return c;
}

TEST(DetectEval, SubsetReportAgreesWithAnIndependentCount) {
  const ds::DetectEvalReport& r = subset_report();
  const Independent c = count_independently();
  ASSERT_GT(c.positives, 0);
  ASSERT_GT(c.negatives, 0);  // the subset holds negatives: the FP assertions mean something
  EXPECT_EQ(r.samples.size(), static_cast<std::size_t>(c.positives + c.negatives));
  EXPECT_EQ(r.positives(), static_cast<std::uint64_t>(c.positives));
  const int refined = 1;  // detectors: paper, refined, opencv_baseline
  ASSERT_EQ(r.detectors.at(refined), "refined");
  for (const auto& [group, n_found] : c.groups) {
    SCOPED_TRACE(group);
    const auto& row = r.rows.at({"group", group});
    EXPECT_EQ(row[refined].n, static_cast<std::uint64_t>(n_found.first));
    EXPECT_EQ(row[refined].found, static_cast<std::uint64_t>(n_found.second));
  }
  EXPECT_EQ(r.negatives.at("all").first, static_cast<std::uint64_t>(c.negatives));
  EXPECT_EQ(r.negatives.at("all").second[refined], static_cast<std::uint64_t>(c.refined_fp));
  EXPECT_EQ(r.paper_found, static_cast<std::uint64_t>(c.paper_found));
  EXPECT_EQ(r.violations.size(), static_cast<std::size_t>(c.violations));
}

// The CSV's per-detector columns: `_answered` is any reported centre (a false positive on a
// negative), `_within_found_px` a positive's centre within found_px, which is what the
// tables count.
TEST(DetectEval, CsvSeparatesAnsweredFromFoundWithinTheTolerance) {
  const ds::DetectEvalReport& r = subset_report();
  std::istringstream in(ds::report_csv(r));
  std::string line;
  std::getline(in, line);
  const auto split = [](const std::string& l) {
    std::vector<std::string> f;
    std::stringstream ss(l);
    for (std::string x; std::getline(ss, x, ',');) f.push_back(x);
    if (!l.empty() && l.back() == ',') f.emplace_back();
    return f;
  };
  const std::vector<std::string> head = split(line);
  const auto col = [&](const std::string& name) {
    const auto it = std::find(head.begin(), head.end(), name);
    EXPECT_NE(it, head.end()) << name;
    return static_cast<std::size_t>(it - head.begin());
  };
  const std::size_t answered = col("refined_answered"), within = col("refined_within_found_px"),
                    positive = col("positive");
  EXPECT_EQ(std::find(head.begin(), head.end(), "refined_found"), head.end());
  const int refined = 1;
  ASSERT_EQ(r.detectors.at(refined), "refined");
  std::size_t i = 0;
  for (; std::getline(in, line); ++i) {
    ASSERT_LT(i, r.samples.size());
    const std::vector<std::string> f = split(line);
    ASSERT_EQ(f.size(), head.size()) << line;
    const ds::DetectAnswer& a = r.samples[i].answers[refined];
    EXPECT_EQ(f[answered], a.found ? "1" : "0");
    if (f[positive] == "1") {
      const bool ok = a.found && a.error_px <= kFoundPx;
      EXPECT_EQ(f[within], ok ? "1" : "0") << r.samples[i].id;
    } else {
      EXPECT_EQ(f[within], "") << r.samples[i].id;
    }
  }
  EXPECT_EQ(i, r.samples.size());
}

// Every variant the corpus draws appears in the report: both sources, photo walls and
// floor, composite backgrounds, each camera stage on and off.
TEST(DetectEval, SubsetCoversTheVariants) {
  const ds::DetectEvalReport& r = subset_report();
  for (const auto& [variant, value] :
       std::vector<std::pair<std::string, std::string>>{{"source", "render"}, {"source", "composite"},
                                                        {"background", "composite"}, {"background", "photo walls"},
                                                        {"defocus", "on"}, {"sharpen", "on"}, {"yuv", "on"},
                                                        {"yuv", "off"}, {"inks", "print"}, {"material", "glossy"}}) {
    SCOPED_TRACE(variant + " = " + value);
    EXPECT_TRUE(r.rows.count({variant, value}));
  }
}

// The "weaker ink" of a positive, recomputed here from its label file and image: the 3 x 3
// pixel means of R - G at the four block centres (cv::mean over each window), red on the
// top-right / bottom-left diagonal. Most of the subset's identifiers keep both inks at 50
// levels or more, which none would with the diagonals the wrong way round; the bands' rows
// count every positive once.
TEST(DetectEval, WeakerInkIsTheStoredChromaAtTheBlockCentres) {
  const ds::DetectEvalReport& r = subset_report();
  std::size_t checked = 0, strong = 0;
  for (const ds::DetectEvalSample& s : r.samples) {
    SCOPED_TRACE(s.id);
    if (!s.positive) {
      EXPECT_TRUE(std::isnan(s.weaker_ink_levels));
      continue;
    }
    const std::size_t colon = s.id.rfind(':');
    const fs::path dir = s.id.substr(0, colon);
    const std::string key = s.id.substr(colon + 1);
    std::ifstream in(dir / "labels" / (key + ".json"));
    const json labels = json::parse(in);
    const cv::Mat img = lfsim::vision::read_image((dir / "images" / (key + ".jpg")).string());
    const json& g = labels["identifier"]["grid_px"];
    std::vector<double> rg;
    bool inside = true;
    for (const auto& [i, j] : std::vector<std::pair<int, int>>{{0, 0}, {0, 1}, {1, 0}, {1, 1}}) {
      double u = 0, v = 0;
      for (const int n : {3 * i + j, 3 * i + j + 1, 3 * i + j + 3, 3 * i + j + 4}) {
        u += g[n][0].get<double>() / 4;
        v += g[n][1].get<double>() / 4;
      }
      const cv::Rect window(static_cast<int>(std::lround(u)) - 1, static_cast<int>(std::lround(v)) - 1, 3, 3);
      inside = inside && (window & cv::Rect(0, 0, img.cols, img.rows)) == window;
      if (!inside) break;
      const cv::Scalar m = cv::mean(img(window));
      rg.push_back(m[2] - m[1]);
    }
    if (!inside) {
      EXPECT_TRUE(std::isnan(s.weaker_ink_levels));
      ++checked;
      continue;
    }
    const double red = (rg[1] + rg[2]) / 2, green = -(rg[0] + rg[3]) / 2;
    EXPECT_NEAR(s.weaker_ink_levels, std::min(red, green), 1e-9);
    strong += s.weaker_ink_levels >= 50;
    ++checked;
  }
  EXPECT_EQ(checked, r.positives());
  EXPECT_GT(2 * strong, checked);
  std::uint64_t banded = 0;
  for (const auto& [key, sc] : r.rows)
    if (key.first == "weaker ink") banded += sc.front().n;
  EXPECT_EQ(banded, r.positives());
}

// A tag has no inks: its positives get no weaker-ink number and the band "-" (the committed
// two-image AprilTag dataset of the fuzzing seeds).
TEST(DetectEval, TagsHaveNoWeakerInk) {
  ds::DetectEvalConfig cfg;
  cfg.detectors = {"refined"};
  const ds::DetectEvalReport r =
      ds::evaluate_detectors({fs::path(LFSIM_SOURCE_DIR) / "tests" / "fuzz" / "dataset" / "coco-apriltag"}, cfg);
  ASSERT_GT(r.positives(), 0u);
  for (const ds::DetectEvalSample& s : r.samples) {
    EXPECT_TRUE(std::isnan(s.weaker_ink_levels)) << s.id;
    for (const auto& [variant, value] : s.variants) {
      if (variant == "weaker ink") {
        EXPECT_EQ(value, "-") << s.id;
      }
    }
  }
  EXPECT_TRUE(r.rows.count({"weaker ink", "-"}));
}

TEST(DetectEval, RefinedHasNoMoreFalsePositivesThanTheTarget) {
  const ds::DetectEvalReport& r = subset_report();
  for (const ds::TargetResult& t : ds::check_targets(r))
    if (t.detector == "refined" && t.what == "false positives") {
      EXPECT_TRUE(t.measured);
      EXPECT_TRUE(t.pass) << t.value << " % false positives";
    }
}

// Where blocks are under 8 px (most of the 320 x 240 subset), refined's sub-pixel centre is
// no worse than paper's mean of fine marks: chroma at those sizes is smoothed before the
// saddle fit (DetectorConfig::smooth_min_offset_px), without which refined's median there
// was 0.36 px against paper's 0.20 px.
TEST(DetectEval, RefinedCentreAtSmallBlocksIsNoWorseThanPapers) {
  const ds::DetectEvalReport& r = subset_report();
  const int paper = 0, refined = 1;
  ASSERT_EQ(r.detectors.at(paper), "paper");
  ASSERT_EQ(r.detectors.at(refined), "refined");
  const auto& row = r.rows.at({"group", "< 8 px"});
  ASSERT_GT(row[paper].found, 3u);
  ASSERT_GE(row[refined].found, row[paper].found);
  EXPECT_LE(row[refined].median_px(), row[paper].median_px());
}

// The targets and the property on the subset (the table in docs/vision-detection.md,
// "Scoring a dataset"): met since green joined the saddle fit (median 0.321 -> 0.231 px).
TEST(DetectEval, RefinedMeetsTheTargetsAndThePropertyOnTheSubset) {
  const std::vector<std::string> f = failures(subset_report(), "refined");
  EXPECT_TRUE(f.empty()) << f.size() << " failures, first: " << (f.empty() ? "" : f.front());
}

// refined's answer moved by 1.5 px right and down (2.1 px): mostly still found (within 3
// px), no longer within 1 px.
class Shifted : public lfsim::vision::IdentifierDetector {
 public:
  lfsim::vision::Detection detect(const cv::Mat& bgr8) override {
    lfsim::vision::Detection d = inner_->detect(bgr8);
    d.u += 1.5;
    d.v += 1.5;
    return d;
  }
  std::string name() const override { return "refined"; }

 private:
  std::unique_ptr<lfsim::vision::IdentifierDetector> inner_ = lfsim::vision::make_detector("refined");
};

// Mutations the assertions above must catch: a detector that finds look-alikes
// (opencv_baseline) in refined's place fails the false-positive target; refined 1.5 px off
// breaks the property on more samples than refined itself does.
TEST(DetectEval, MutationsAreCaught) {
  ds::DetectEvalConfig cfg;
  cfg.make = [](const std::string& name) {
    return lfsim::vision::make_detector(name == "refined" ? "opencv_baseline" : name);
  };
  const ds::DetectEvalReport lookalikes = ds::evaluate_detectors(subset_dirs(), cfg);
  bool fp_fails = false;
  for (const ds::TargetResult& t : ds::check_targets(lookalikes))
    fp_fails = fp_fails || (t.detector == "refined" && t.what == "false positives" && !t.pass);
  EXPECT_TRUE(fp_fails);

  cfg.make = [](const std::string& name) -> std::unique_ptr<lfsim::vision::IdentifierDetector> {
    if (name == "refined") return std::make_unique<Shifted>();
    return lfsim::vision::make_detector(name);
  };
  const ds::DetectEvalReport shifted = ds::evaluate_detectors(subset_dirs(), cfg);
  ASSERT_GT(shifted.paper_found, 0u);
  EXPECT_GT(shifted.violations.size(), subset_report().violations.size());
  EXPECT_FALSE(failures(shifted, "refined").empty());
}

TEST(DetectEval, BrokenLabelsAreBadInputNamingFileAndKey) {
  lfsim::test::ScratchDir dir("detect-eval-broken");
  fs::copy(kSubset / "render", dir.path() / "ds", fs::copy_options::recursive);
  const fs::path label = dir.path() / "ds" / "labels" / "000000003.json";
  json j;
  {
    std::ifstream in(label);
    j = json::parse(in);
  }
  j["identifier"].erase("block_px");
  std::ofstream(label) << j.dump();
  try {
    ds::evaluate_detectors({dir.path() / "ds"});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("000000003.json: identifier.block_px"), std::string::npos) << what;
  }
}

}  // namespace
