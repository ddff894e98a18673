// Colour-robustness stress tests (lfsim stress, docs/stress.md): sweeps of colour cast,
// illumination, colour temperature, noise, blur, JPEG quality, and the identifier's
// distance and angle, running every detector on the same images at each cell.
#pragma once

#include "lfsim/sim/scene.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace lfsim::harness {

struct StressOptions {
  bool quick = false;           // a small grid (under a minute at 640x480)
  int samples = 0;              // positives per cell; 0 = 6 quick, 16 full
  int negatives = 0;            // identifier-free images per cell; 0 = 3 quick, 6 full
  std::vector<std::string> detectors{"paper", "refined", "opencv"};
  double correct_px = 1.0;      // px, a detection within this of the true centre is correct
  double envelope_rate = 0.99;  // a cell is inside a detector's envelope at this correct rate
};

// One (sweep cell, detector) result.
struct StressCell {
  std::string sweep;     // cast_illumination | temperature | noise | blur | jpeg | distance | angle
  double a = 0.0;        // the sweep's parameter (cast: green gain; see docs/stress.md)
  double b = 0.0;        // second parameter (cast_illumination: illumination scale), else 0
  std::string detector;
  int samples = 0;       // positives
  int found = 0;         // positives with a detection
  int correct = 0;       // detections within correct_px
  int negatives = 0;
  int false_positives = 0;  // detections on negatives
  double centre_error_median_px = 0.0;  // over found positives; NaN if none

  double detection_rate() const { return samples ? double(correct) / samples : 0.0; }
  double false_positive_rate() const { return negatives ? double(false_positives) / negatives : 0.0; }
};

struct StressResult {
  std::vector<StressCell> cells;
  // The axes of each sweep, in order (for heat maps and envelopes).
  std::vector<double> casts, illuminations, temperatures, noises, blurs, jpegs, distances, angles;
  nlohmann::json summary;  // per detector: the envelope in which it keeps envelope_rate
  int width = 0, height = 0;
};

// Runs the sweeps on `scene`'s camera, lighting and identifier. Deterministic for a
// given scene (its seed) and options.
StressResult run_stress(const sim::Scene& scene, const StressOptions& options);

// The cells of one sweep and detector, in axis order.
std::vector<const StressCell*> cells_of(const StressResult& r, const std::string& sweep,
                                        const std::string& detector);

}  // namespace lfsim::harness
