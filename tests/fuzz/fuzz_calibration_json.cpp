// The calibration file of `lfsim measure --calibration FILE U V`: parsed, then measured
// with at a few pixels, then written and read back (the file must survive its own round
// trip).
#include "lfsim/vision/calibration_file.hpp"
#include "lfsim/vision/homography.hpp"

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace lv = lfsim::vision;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  lv::CalibrationFile file;
  try {
    file = lv::parse_calibration(text, "fuzz.json");
  } catch (const std::invalid_argument&) {
    return 0;
  }
  const double w = file.image_width.value_or(640), h = file.image_height.value_or(480);
  const double pixels[][2] = {{0.0, 0.0}, {w / 2, h / 2}, {w - 1, h - 1}, {-1e6, 1e6}};
  for (const auto& p : pixels) {
    const lv::PlaneMeasurement m = lv::measure(file.homography, p[0], p[1], 0.5);
    if (!m.ok && m.reason.empty()) __builtin_trap();  // a refusal always says why
  }
  const lv::CalibrationFile again = lv::parse_calibration(lv::calibration_to_json(file), "written.json");
  if (again.homography.m != file.homography.m || again.homography.depth_sign != file.homography.depth_sign)
    __builtin_trap();
  return 0;
}
