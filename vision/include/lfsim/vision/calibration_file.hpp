// The calibration file (JSON) and the correspondence CSV read by `lfsim calibrate`.
// Format: docs/vision-calibration.md, "Calibration file".
#pragma once

#include "lfsim/vision/calibration.hpp"
#include "lfsim/vision/homography.hpp"

#include <optional>
#include <string>
#include <vector>

namespace lfsim::vision {

inline constexpr const char* kCalibrationFormat = "lfsim-calibration";
inline constexpr int kCalibrationFormatVersion = 1;

// Limits of what a calibration file and `lfsim calibrate` / `measure` accept
// (docs/vision-calibration.md, "Calibration file"): far beyond any robot's, short of
// values whose products overflow a double.
inline constexpr double kMaxPlaneHeightM = 10.0;     // m, identifier plane above the floor
// kMaxHomographyEntry and kMaxHomographyCondition: homography.hpp (calibrate() refuses
// the fits beyond them, so that a file it writes always loads).
inline constexpr double kMaxSigmaPx = 1000.0;        // px, pixel noise for the covariance
inline constexpr double kMaxCorrespondenceCoordinate = 1e6;  // |x|, |y| in m and |u|, |v| in px

struct CalibrationFile {
  PlaneHomography homography;             // the calibrated m and depth sign
  std::optional<int> image_width;         // px, if known
  std::optional<int> image_height;        // px, if known
  std::optional<double> plane_height_m;   // m, identifier plane above the floor, if known
  std::string tool_version;               // lfsim version that wrote the file
  // Calibration statistics (absent from hand-written files).
  std::vector<PointResidual> residuals;
  std::optional<double> rms_world_ls_m;
  std::optional<double> rms_world_lm_m;
  std::optional<double> rms_px;
  std::optional<int> iterations;
};

// The file contents for a calibration result (tool_version = this build's version).
CalibrationFile make_calibration_file(const CalibrationResult& result);

// Writes `file` to `path` atomically (a temporary file beside it, then a rename), so
// that a reader never sees half a file (a device or FIFO is written in place, a symbolic
// link leads to its target: lfsim/io/atomic_file.hpp). Throws std::invalid_argument
// naming the path when it cannot name an output (a directory, a missing folder), and
// std::runtime_error naming it when the write fails (a full disk).
void save_calibration(const std::string& path, const CalibrationFile& file);

// The same contents as save_calibration() writes, as text (pretty-printed JSON).
std::string calibration_to_json(const CalibrationFile& file);

// Reads a calibration file. Throws std::invalid_argument naming the file and the key
// or value at fault: unreadable file, invalid JSON, wrong format or version, missing
// m, m not 8 finite numbers, depth_sign not +1 or -1, bad image size or plane height.
CalibrationFile load_calibration(const std::string& path);

// Parses JSON text as load_calibration() does; `name` is used in error messages.
CalibrationFile parse_calibration(const std::string& text, const std::string& name);

// Correspondences from a CSV file: a header line `x,y,u,v` or
// `x,y,u,v,sigma_px,sigma_m` (whitespace around fields allowed), then one point per line,
// x and y in metres, u and v in pixels, and the point's stated noise if the header has
// it (px, m; finite, >= 0, not both 0); blank lines are skipped. Throws
// std::invalid_argument naming file:line and the column and value at fault.
struct CorrespondenceTable {
  std::vector<Correspondence> points;
  std::vector<PointSigma> sigmas;  // one per point, or empty when the file states none
};
CorrespondenceTable read_correspondence_table(const std::string& path);

// Parses CSV text as read_correspondence_table() does; `name` is used in error messages.
CorrespondenceTable parse_correspondence_table(const std::string& text, const std::string& name);

// The points alone (any sigma columns are read, checked and dropped).
std::vector<Correspondence> read_correspondences_csv(const std::string& path);
std::vector<Correspondence> parse_correspondences_csv(const std::string& text,
                                                      const std::string& name);

}  // namespace lfsim::vision
