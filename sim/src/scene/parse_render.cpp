// Scene sections read by the renderer: camera optics, lighting, distractors.
#include "scene/sections.hpp"

namespace lfsim::sim::scene_parse {

void parse_camera_optics(const yaml::Reader& r, CameraOptics& out) {
  using yaml::Range;
  out.width = r.get_int("width", out.width, Range::closed(16, 8192));
  out.height = r.get_int("height", out.height, Range::closed(16, 8192));
  out.hfov_deg = r.get("hfov_deg", out.hfov_deg, {1.0, 179.0, false, false});
  out.fx = r.get("fx", out.fx, Range::non_negative());
  out.fy = r.get("fy", out.fy, Range::non_negative());
  out.cx = r.get("cx", out.cx);
  out.cy = r.get("cy", out.cy);
  out.dist = r.get_array<5>("dist", out.dist, Range::closed(-10.0, 10.0));
  out.rate_hz = r.get("rate_hz", out.rate_hz, Range::closed(0.1, 1000.0));
  out.exposure_s = r.get("exposure_s", out.exposure_s, Range::closed(1e-6, 1.0));
  out.msaa_samples = r.get_int("msaa_samples", out.msaa_samples, Range::closed(1, 4));
  if (out.msaa_samples == 3) r.fail("msaa_samples", "3 is not a sample count (allowed 1, 2, 4)");
  out.supersample = r.get_int("supersample", out.supersample, Range::closed(1, 4));
  r.finish();
}

void parse_lighting(const yaml::Reader& r, LightingConfig& out) {
  using yaml::Range;
  if (r.has("lights")) {
    out.lights.clear();
    for (const yaml::Reader& lr : r.list("lights")) {
      Light l;
      l.type = lr.get_enum("type", l.type, {"ambient", "directional", "point"});
      l.direction = lr.get_array<3>("direction", l.direction);
      l.position = lr.get_array<3>("position", l.position);
      l.intensity = lr.get("intensity", l.intensity, Range::non_negative());
      l.colour_temperature_k = lr.get("colour_temperature_k", l.colour_temperature_k,
                                      Range::closed(1000.0, 40000.0));
      lr.finish();
      out.lights.push_back(l);
    }
  } else {
    r.list("lights");
  }
  out.schedule.clear();
  for (const yaml::Reader& er : r.list("schedule")) {
    LightingEvent e;
    e.t = er.get("t", e.t, Range::non_negative());
    e.scale = er.get("scale", e.scale, Range::non_negative());
    e.colour_temperature_k = er.get("colour_temperature_k", e.colour_temperature_k,
                                    Range::closed(0.0, 40000.0));
    e.ramp_s = er.get("ramp_s", e.ramp_s, Range::non_negative());
    er.finish();
    out.schedule.push_back(e);
  }
  r.finish();
}

void parse_distractor(const yaml::Reader& r, Distractor& out) {
  using yaml::Range;
  out.shape = r.get_enum("shape", out.shape, {"box", "sphere", "plate"});
  out.position = r.get_array<3>("position", out.position);
  out.size = r.get_array<3>("size", out.size, Range::positive());
  out.colour = r.get_array<3>("colour", out.colour, Range::closed(0.0, 1.0));
  r.finish();
}

}  // namespace lfsim::sim::scene_parse
