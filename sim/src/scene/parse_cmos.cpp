// Scene section read by the CMOS camera model.
#include "scene/sections.hpp"

namespace lfsim::sim::scene_parse {

void parse_cmos(const yaml::Reader& r, CmosConfig& out) {
  out.preset = r.get_enum("preset", out.preset,
                          {"ideal", "normal", "green-cast", "weak-light", "bright-light"});
  r.finish();
}

}  // namespace lfsim::sim::scene_parse
