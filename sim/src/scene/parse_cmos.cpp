// Scene section read by the CMOS camera model (docs/camera.md, "Scene keys").
//
//   cmos:
//     preset: green-cast          # applied first ...
//     noise: {read_noise_e: 6}    # ... then any stage parameter overrides it
//     schedule:
//       - {t: 12, ramp_s: 2, white_balance_gains: [1.0, 1.0, 1.0]}
#include "lfsim/sim/camera/cmos.hpp"
#include "scene/read_table.hpp"
#include "scene/sections.hpp"

namespace lfsim::sim {

// Whether an event sets a parameter is whether the file gives it.
void read_beyond_table(const yaml::Reader& r, CmosEvent& e) {
  if (!r.has("t")) r.fail("t", "missing (the time of the change, s)");
  e.set_white_balance_gains = r.has("white_balance_gains");
  e.set_colour_matrix = r.has("colour_matrix");
  e.set_illumination_scale = r.has("illumination_scale");
}

namespace scene_parse {

void parse_cmos(const yaml::Reader& r, CmosConfig& out) {
  // The preset replaces the whole configuration, so it is read before any override.
  if (r.has("preset")) out = cmos_preset(r.get_enum("preset", out.preset, cmos_preset_names()));
  read_table(r, cmos_tables::config(), out);
}

}  // namespace scene_parse
}  // namespace lfsim::sim
