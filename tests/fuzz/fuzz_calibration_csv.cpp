// The correspondence CSV of `lfsim calibrate POINTS.csv`, and what the command does with
// it: the fit, for every objective, and the calibration file it would write, which
// `lfsim measure --calibration` must then read back.
#include "lfsim/vision/calibration.hpp"
#include "lfsim/vision/calibration_file.hpp"

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace lv = lfsim::vision;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<lv::Correspondence> points;
  try {
    points = lv::parse_correspondences_csv(text, "fuzz.csv");
  } catch (const std::invalid_argument&) {
    return 0;
  }
  for (const lv::RefineObjective objective :
       {lv::RefineObjective::kPlaneError, lv::RefineObjective::kReprojectionError, lv::RefineObjective::kJoint}) {
    lv::CalibrationOptions options;
    options.objective = objective;
    lv::CalibrationResult result;
    try {
      result = lv::calibrate(points, options);
    } catch (const std::invalid_argument&) {
      continue;  // too few, collinear or duplicate points: reported, not a failure
    }
    // What `calibrate --out` writes, `measure` reads: no exception is allowed here.
    const lv::CalibrationFile written = lv::make_calibration_file(result);
    const lv::CalibrationFile read = lv::parse_calibration(lv::calibration_to_json(written), "written.json");
    if (read.homography.m != written.homography.m) __builtin_trap();
  }
  return 0;
}
