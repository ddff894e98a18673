// Scene sections read by the renderer: camera optics, lighting, render settings, distractors.
#include "scene/read_table.hpp"
#include "scene/sections.hpp"

namespace lfsim::sim::scene_parse {

void parse_camera_optics(const yaml::Reader& r, CameraOptics& out) { read_table(r, render_tables::optics(), out); }

void parse_lighting(const yaml::Reader& r, LightingConfig& out) { read_table(r, render_tables::lighting(), out); }

void parse_render_settings(const yaml::Reader& r, RenderSettings& out) {
  read_table(r, render_tables::settings(), out);
}

void parse_distractor(const yaml::Reader& r, Distractor& out) { read_table(r, render_tables::distractor(), out); }

}  // namespace lfsim::sim::scene_parse
