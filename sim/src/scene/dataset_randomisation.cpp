// Validation of DatasetRandomisation built in code; scene files are checked by the
// `dataset:` section parser (scene/parse_dataset.cpp) with the same ranges.
#include "lfsim/sim/dataset_randomisation.hpp"

#include "lfsim/sim/camera/cmos.hpp"

#include <algorithm>
#include <sstream>
#include <stdexcept>

namespace lfsim::sim {
namespace {

std::string fmt(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

[[noreturn]] void fail(const std::string& key, const std::string& what) {
  throw std::invalid_argument("dataset." + key + ": " + what);
}

template <typename T>
void check_interval(const std::string& key, const std::array<T, 2>& v, dataset_limits::Interval in) {
  const double lo = in.lo, hi = in.hi;
  for (T x : v)
    if (!(x >= lo && x <= hi)) fail(key, "value " + fmt(double(x)) + " out of range (allowed in [" + fmt(lo) + ", " + fmt(hi) + "])");
  if (v[0] > v[1]) fail(key, "min " + fmt(double(v[0])) + " > max " + fmt(double(v[1])) + " (allowed [min, max] with min <= max)");
}

void check_value(const std::string& key, double v, dataset_limits::Interval in) {
  const double lo = in.lo, hi = in.hi;
  if (!(v >= lo && v <= hi)) fail(key, "value " + fmt(v) + " out of range (allowed in [" + fmt(lo) + ", " + fmt(hi) + "])");
}

void check_names(const std::string& key, const std::vector<std::string>& names,
                 const std::vector<std::string>& allowed, std::size_t min_size) {
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  if (names.size() < min_size) fail(key, "expected at least " + std::to_string(min_size) + " name (allowed: " + list + ")");
  for (const auto& n : names)
    if (std::find(allowed.begin(), allowed.end(), n) == allowed.end())
      fail(key, "unknown value '" + n + "' (allowed: " + list + ")");
}

}  // namespace

void validate(const DatasetRandomisation& c) {
  namespace L = dataset_limits;
  check_interval("range_m", c.range_m, L::range_m);
  check_value("bearing_max_deg", c.bearing_max_deg, L::bearing_max_deg);
  check_value("yaw_max_deg", c.yaw_max_deg, L::yaw_max_deg);
  check_value("out_of_view_share", c.out_of_view_share, L::share);
  check_value("occluded_share", c.occluded_share, L::share);
  if (c.out_of_view_share + c.occluded_share > 1.0 + 1e-12)
    fail("occluded_share", "out_of_view_share + occluded_share = " + fmt(c.out_of_view_share + c.occluded_share) +
                               " > 1 (allowed: shares of all samples, summing to at most 1)");
  check_interval("light_scale", c.light_scale, L::light_scale);
  check_interval("colour_temperature_k", c.colour_temperature_k, L::colour_temperature_k);
  check_interval("colour_cast.red", c.colour_cast.red, L::cast_gain);
  check_interval("colour_cast.green", c.colour_cast.green, L::cast_gain);
  check_interval("colour_cast.blue", c.colour_cast.blue, L::cast_gain);
  check_names("camera_presets", c.camera_presets, cmos_preset_names(), 1);
  const DistractorRandomisation& d = c.distractors;
  check_interval("distractors.count", d.count, {0.0, double(L::max_distractors)});
  check_names("distractors.shapes", d.shapes, L::distractor_shapes, 1);
  check_names("distractors.colours", d.colours, L::distractor_colours, 1);
  check_interval("distractors.size_m", d.size_m, L::distractor_size_m);
  check_interval("distractors.range_m", d.range_m, L::distractor_range_m);
  check_value("distractors.bearing_max_deg", d.bearing_max_deg, L::distractor_bearing_max_deg);
  const FloorRandomisation& f = c.floor;
  check_names("floor.patterns", f.patterns, L::floor_patterns, 0);
  check_interval("floor.albedo", f.albedo, L::floor_albedo);
  check_value("floor.tint", f.tint, L::floor_tint);
  check_interval("floor.tile_size_m", f.tile_size_m, L::floor_tile_size_m);
}

}  // namespace lfsim::sim
