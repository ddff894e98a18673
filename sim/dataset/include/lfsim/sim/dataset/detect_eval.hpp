// Scoring identifier detectors on a labelled dataset (`lfsim detect-eval`,
// docs/vision-detection.md "Scoring a dataset"): every sample of one or more datasets of
// any format, read by the dataset checker, through each detector, compared with the
// labelled identifier centre; rates per block-size group and per variant, false positives
// on the negatives, the paper/refined property, and the targets.
#pragma once

#include "lfsim/vision/detector.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace lfsim::sim::dataset {

struct DetectEvalConfig {
  std::vector<std::string> detectors{"paper", "refined", "opencv_baseline"};  // names for make
  double found_px = 3.0;   // px; a detection within this of the labelled centre is found (typ. 3)
  double strict_px = 1.0;  // px; the property's bound on `refined` where `paper` is found (typ. 1)
  // Makes the detector of a name (vision::make_detector); tests swap one in.
  std::function<std::unique_ptr<vision::IdentifierDetector>(const std::string&)> make =
      [](const std::string& name) { return vision::make_detector(name); };
};

// The targets the refined detector is held to; each detector is scored against them.
struct DetectTargets {
  double found_ge12 = 98.0;  // %, found within found_px, blocks >= 12 px
  double found_8_12 = 95.0;  // %, blocks 8-12 px
  double median_px = 0.3;    // px, median error of the found positives (all groups)
  double fp_pct = 1.0;       // %, false positives on the negatives
};

// Found share and errors of one detector on one set of positives.
struct DetectScore {
  std::uint64_t n = 0, found = 0;
  std::vector<double> errors_px;  // of the found ones
  double found_pct() const;       // 0 when n == 0
  double median_px() const;       // NaN when nothing was found
};

// One detector's answer on one sample.
struct DetectAnswer {
  bool found = false;
  double u = 0, v = 0;   // px, when found
  double error_px = 0;   // px to the labelled centre, when found and the sample is a positive
};

struct DetectEvalSample {
  std::string id;           // "DIR:K" (K the 9-digit sample key)
  bool positive = false;    // identifier visible with a labelled centre
  double block_px = 0;      // labels' identifier.block_px
  std::string group;        // ">= 12 px", "8-12 px", "< 8 px" (positives)
  std::vector<std::pair<std::string, std::string>> variants;  // (variant, value)
  // Positives: how far the weaker ink leans its own way as stored, 8-bit levels (the smaller
  // of the red blocks' mean R - G and the green blocks' G - R at the block centres; variant
  // "weaker ink" in bands); NaN on negatives, for a tag, and where the grid is not labelled
  // or a block centre is outside the image.
  double weaker_ink_levels = NAN;
  std::vector<DetectAnswer> answers;                          // one per detector
};

struct DetectEvalReport {
  std::vector<std::string> detectors;
  std::vector<DetectEvalSample> samples;
  double found_px = 3.0, strict_px = 1.0;
  // (variant, value) -> one score per detector; variant "group" holds the block-size groups,
  // "all" the positives together.
  std::map<std::pair<std::string, std::string>, std::vector<DetectScore>> rows;
  // Negatives per background kind ("all" too): count, and false positives per detector.
  std::map<std::string, std::pair<std::uint64_t, std::vector<std::uint64_t>>> negatives;
  // The property: positives where paper is within found_px; of those, where refined is not
  // within strict_px. Empty ids and paper_found 0 when paper or refined was not run.
  bool property_run = false;
  std::uint64_t paper_found = 0;
  std::vector<std::string> violations;

  std::uint64_t positives() const;
};

// Reads every dataset in `dirs` with check_dataset() and scores the detectors. Bad input
// (a directory that is no dataset, a sample with broken labels or image: any problem
// dataset-check would report) throws std::invalid_argument with that problem ("FILE: key:
// what"). Deterministic: the same datasets give the same report.
DetectEvalReport evaluate_detectors(const std::vector<std::filesystem::path>& dirs, const DetectEvalConfig& cfg = {});

// One target of one detector.
struct TargetResult {
  std::string what;      // e.g. "found >= 12 px"
  std::string detector;
  double value = 0, bound = 0;
  bool at_least = true;  // value >= bound passes (else value <= bound)
  bool measured = false; // false when no sample counts (value NaN, not a pass)
  bool pass = false;
};
std::vector<TargetResult> check_targets(const DetectEvalReport& r, const DetectTargets& t = {});

// The printed tables (markdown), the JSON summary and the per-sample CSV.
std::string format_report(const DetectEvalReport& r, const DetectTargets& t = {});
nlohmann::ordered_json report_json(const DetectEvalReport& r, const DetectTargets& t = {});
std::string report_csv(const DetectEvalReport& r);

}  // namespace lfsim::sim::dataset
