// Scene section read by `lfsim dataset`: the domain-randomisation ranges
// (lfsim/sim/dataset_randomisation.hpp, docs/scenes.md "dataset").
//
//   dataset:
//     range_m: [0.3, 2.5]
//     occluded_share: 0.1
//     distractors: {count: [0, 6]}
//     floor: {patterns: [tiles, carpet, wood, plain]}
#include "lfsim/sim/camera/cmos.hpp"
#include "scene/sections.hpp"

#include <sstream>

namespace lfsim::sim::scene_parse {
namespace {

using yaml::Range;
namespace L = dataset_limits;

Range closed(L::Interval in) { return Range::closed(in.lo, in.hi); }

std::string fmt(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}

// A [min, max] pair, each end in `range`, min <= max.
std::array<double, 2> get_interval(const yaml::Reader& r, const std::string& key,
                                   const std::array<double, 2>& fallback, Range range) {
  const std::array<double, 2> v = r.get_array<2>(key, fallback, range);
  if (v[0] > v[1])
    r.fail(key, "min " + fmt(v[0]) + " > max " + fmt(v[1]) + " (allowed [min, max] with min <= max)");
  return v;
}

std::array<int, 2> get_int_interval(const yaml::Reader& r, const std::string& key,
                                    const std::array<int, 2>& fallback, int lo, int hi) {
  const std::vector<double> v =
      r.get_vector(key, {double(fallback[0]), double(fallback[1])}, Range::closed(lo, hi), 2);
  for (std::size_t i = 0; i < 2; ++i)
    if (v[i] != static_cast<double>(static_cast<int>(v[i])))
      r.fail(key, "element " + std::to_string(i) + " = " + fmt(v[i]) + " is not an integer");
  const std::array<int, 2> out{static_cast<int>(v[0]), static_cast<int>(v[1])};
  if (out[0] > out[1])
    r.fail(key, "min " + std::to_string(out[0]) + " > max " + std::to_string(out[1]) +
                    " (allowed [min, max] with min <= max)");
  return out;
}

void parse_colour_cast(const yaml::Reader& r, ColourCastRandomisation& out) {
  const Range gain = closed(L::cast_gain);
  out.red = get_interval(r, "red", out.red, gain);
  out.green = get_interval(r, "green", out.green, gain);
  out.blue = get_interval(r, "blue", out.blue, gain);
  r.finish();
}

void parse_distractors(const yaml::Reader& r, DistractorRandomisation& out) {
  out.count = get_int_interval(r, "count", out.count, 0, L::max_distractors);
  out.shapes = r.get_string_list("shapes", out.shapes, L::distractor_shapes);
  out.colours = r.get_string_list("colours", out.colours, L::distractor_colours);
  out.size_m = get_interval(r, "size_m", out.size_m, closed(L::distractor_size_m));
  out.range_m = get_interval(r, "range_m", out.range_m, closed(L::distractor_range_m));
  out.bearing_max_deg = r.get("bearing_max_deg", out.bearing_max_deg, closed(L::distractor_bearing_max_deg));
  r.finish();
}

void parse_floor(const yaml::Reader& r, FloorRandomisation& out) {
  out.patterns = r.get_string_list("patterns", out.patterns, L::floor_patterns, 0);
  out.albedo = get_interval(r, "albedo", out.albedo, closed(L::floor_albedo));
  out.tint = r.get("tint", out.tint, closed(L::floor_tint));
  out.tile_size_m = get_interval(r, "tile_size_m", out.tile_size_m, closed(L::floor_tile_size_m));
  if (out.patterns.empty()) {
    // Without patterns the floor is world.floor: a range given here would be ignored.
    for (const char* key : {"albedo", "tint", "tile_size_m"})
      if (r.has(key)) r.fail(key, "used only with floor.patterns (empty: the floor is world.floor, unchanged)");
  }
  r.finish();
}

}  // namespace

void parse_dataset(const yaml::Reader& r, DatasetRandomisation& out) {
  out.range_m = get_interval(r, "range_m", out.range_m, closed(L::range_m));
  out.bearing_max_deg = r.get("bearing_max_deg", out.bearing_max_deg, closed(L::bearing_max_deg));
  out.yaw_max_deg = r.get("yaw_max_deg", out.yaw_max_deg, closed(L::yaw_max_deg));
  out.out_of_view_share = r.get("out_of_view_share", out.out_of_view_share, closed(L::share));
  out.occluded_share = r.get("occluded_share", out.occluded_share, closed(L::share));
  if (out.out_of_view_share + out.occluded_share > 1.0 + 1e-12)
    r.fail(r.has("occluded_share") ? "occluded_share" : "out_of_view_share",
           "out_of_view_share + occluded_share = " + fmt(out.out_of_view_share + out.occluded_share) +
               " > 1 (allowed: shares of all samples, summing to at most 1)");
  out.light_scale = get_interval(r, "light_scale", out.light_scale, closed(L::light_scale));
  out.colour_temperature_k =
      get_interval(r, "colour_temperature_k", out.colour_temperature_k, closed(L::colour_temperature_k));
  parse_colour_cast(r.child("colour_cast"), out.colour_cast);
  out.camera_presets = r.get_string_list("camera_presets", out.camera_presets, cmos_preset_names());
  parse_distractors(r.child("distractors"), out.distractors);
  parse_floor(r.child("floor"), out.floor);
  r.finish();
}

}  // namespace lfsim::sim::scene_parse
