// Scene configuration the renderer reads: the follower camera's optics and the lights.
// The CMOS sensor model that turns the rendered radiance into an 8-bit image is
// configured separately (lfsim/sim/camera/cmos_config.hpp).
#pragma once

#include "lfsim/core/config_table.hpp"

#include <array>
#include <string>
#include <vector>

namespace lfsim::sim {

// Pinhole intrinsics plus Brown distortion, OpenCV conventions.
struct CameraOptics {
  int width = 640;    // px
  int height = 480;   // px
  double hfov_deg = 60.0;  // deg, horizontal field of view; used when fx <= 0
  double fx = 0.0, fy = 0.0;  // px, focal lengths; 0 = derive from hfov_deg (square pixels)
  double cx = -1.0, cy = -1.0;  // px, principal point; < 0 = image centre ((w-1)/2, (h-1)/2)
  std::array<double, 5> dist{0, 0, 0, 0, 0};  // k1 k2 p1 p2 k3
  double rate_hz = 30.0;       // Hz, frame rate
  double exposure_s = 1.0 / 60.0;  // s, nominal exposure time (motion blur, CMOS model)
  // Pixel-area integration: each pixel is the mean of msaa_samples x supersample^2
  // point samples (GL multisampling, then a supersample x supersample box filter).
  // 1 x 1 = one sample at the pixel centre: aliased edges, quantised to whole pixels;
  // 4 x 2 puts edges within 1/16 px but costs about 5x (docs/performance.md).
  int msaa_samples = 1;  // 1 | 2 | 4; 4 = llvmpipe's maximum
  int supersample = 1;   // 1..4, render at this multiple of the resolution and box-filter
  // box: the procedural patterns (the identifier's checker and frame, the floor's and
  // walls' tiles, carpet, wood) are box-filtered over each pixel's footprint in the
  // fragment shader, so their edges carry exact area coverage at one sample per pixel;
  // none: point-sampled at the pixel centre (the images as they were before the filter).
  std::string pattern_filter = "box";  // box | none
};

// How the renderer gets its OpenGL context (docs/rendering.md, "Back-ends").
struct RenderSettings {
  // auto | egl | osmesa; auto: EGL (a GPU's EGL device, else Mesa's surfaceless
  // llvmpipe) when it initialises, OSMesa otherwise. llvmpipe gives the same bytes
  // through either.
  std::string backend = "auto";
  // C++ only, not a scene key: false draws the faces that face away from the camera too.
  // The pixels are the same (docs/rendering.md, "Back faces"); it is slower, and it is
  // there so that tests can check the meshes' winding against it.
  bool cull_back_faces = true;
};

// The back-ends built into this lfsim, in the order `auto` tries them ("egl", "osmesa").
const std::vector<std::string>& built_render_backends();

struct Light {
  std::string type = "directional";  // ambient | directional | point
  std::array<double, 3> direction{0.3, 0.2, -1.0};  // directional: direction of travel, W
  std::array<double, 3> position{0.0, 0.0, 2.5};    // m, point light position in W
  double intensity = 1.0;            // relative radiance scale
  double colour_temperature_k = 5500.0;  // K, light colour (6500 = neutral white)
};

// A change of lighting over time: from time t on, all lights are scaled by `scale`
// and their temperature replaced by `colour_temperature_k` (if > 0), ramping linearly
// over `ramp_s`.
struct LightingEvent {
  double t = 0.0;            // s
  double scale = 1.0;        // multiplier on every light's intensity
  double colour_temperature_k = 0.0;  // K, 0 = unchanged
  double ramp_s = 0.0;       // s, linear ramp from the previous state
};

struct LightingConfig {
  std::vector<Light> lights{
      Light{"ambient", {0, 0, -1}, {0, 0, 2.5}, 0.35, 5500.0},
      Light{"directional", {0.3, 0.2, -1.0}, {0, 0, 2.5}, 0.8, 5500.0}};
  std::vector<LightingEvent> schedule;
};

// Red and green objects that are not the identifier.
struct Distractor {
  std::string shape = "box";            // box | sphere | plate
  std::array<double, 3> position{1, 1, 0.1};  // m, centre in W
  std::array<double, 3> size{0.1, 0.1, 0.1};  // m
  std::array<double, 3> colour{0.8, 0.05, 0.05};  // linear RGB albedo

  bool operator==(const Distractor&) const = default;
};

// The limits of the camera:, lighting: and distractors: keys, read by the scene parser
// and by validate(const Scene&).
namespace render_tables {
// GL multisampling takes 1, 2 or 4 samples per pixel; 3 is no sample pattern.
inline void check_optics(const CameraOptics& c) {
  if (c.msaa_samples == 3) throw core::ConfigError("msaa_samples", "3 is not a sample count (allowed 1, 2, 4)");
}
inline const auto& optics() {
  using C = CameraOptics;
  using core::number;
  using core::Range;
  static const auto t = core::table<C>(
      &check_optics, number("width", &C::width, "px", Range::closed(16, 8192), "image width"),
      number("height", &C::height, "px", Range::closed(16, 8192), "image height"),
      number("hfov_deg", &C::hfov_deg, "deg", Range::closed(1.0, 179.0), "horizontal field of view; used when fx is 0"),
      number("fx", &C::fx, "px", Range::non_negative(), "focal length; 0 = from hfov_deg (square pixels)"),
      number("fy", &C::fy, "px", Range::non_negative(), "focal length; 0 = fx"),
      number("cx", &C::cx, "px", {}, "principal point; < 0 = image centre (w-1)/2"),
      number("cy", &C::cy, "px", {}, "principal point; < 0 = image centre (h-1)/2"),
      number("dist", &C::dist, "", Range::closed(-10.0, 10.0), "Brown distortion k1 k2 p1 p2 k3 (OpenCV)"),
      number("rate_hz", &C::rate_hz, "Hz", Range::closed(0.1, 1000.0),
             "frame rate; lfsim sim writes its trajectory at this rate"),
      number("exposure_s", &C::exposure_s, "s", Range::closed(1e-6, 1.0), "nominal exposure time (motion blur, CMOS model)"),
      number("msaa_samples", &C::msaa_samples, "", Range::closed(1, 4),
             "GL multisamples per pixel: 1, 2 or 4 (4 costs about 5x)"),
      number("supersample", &C::supersample, "", Range::closed(1, 4),
             "render at this multiple of the resolution and box-filter down"),
      core::added(core::name("pattern_filter", &C::pattern_filter, {"box", "none"},
                             "procedural patterns box-filtered over each pixel (box) or point-sampled (none)")));
  return t;
}
// A back-end this build lacks is bad input, like an unknown one.
inline void check_settings(const RenderSettings& c) {
  if (c.backend == "auto") return;
  std::string built;
  for (const std::string& b : built_render_backends()) {
    if (b == c.backend) return;
    built.append(built.empty() ? "" : ", ").append(b);
  }
  throw core::ConfigError("backend", std::string("'").append(c.backend).append("' is not built into this lfsim (built: ")
                                         .append(built.empty() ? "none" : built).append(")"));
}
inline const auto& settings() {
  using C = RenderSettings;
  static const auto t = core::table<C>(
      &check_settings,
      core::added(core::name("backend", &C::backend, {"auto", "egl", "osmesa"},
                             "OpenGL back-end; auto = EGL when it initialises, else OSMesa")));
  return t;
}
inline const auto& light() {
  using C = Light;
  using core::number;
  using core::Range;
  static const auto t = core::table<C>(
      core::name("type", &C::type, {"ambient", "directional", "point"}, "kind of light"),
      number("direction", &C::direction, "", {}, "directional: direction of travel in W"),
      number("position", &C::position, "m", {}, "point: position in W"),
      number("intensity", &C::intensity, "", Range::non_negative(), "relative radiance scale"),
      number("colour_temperature_k", &C::colour_temperature_k, "K", Range::closed(1000.0, 40000.0), "light colour"));
  return t;
}
inline const auto& lighting_event() {
  using C = LightingEvent;
  using core::number;
  using core::Range;
  static const auto t = core::table<C>(
      number("t", &C::t, "s", Range::non_negative(), "start of the change"),
      number("scale", &C::scale, "", Range::non_negative(), "multiplier on every light's intensity"),
      number("colour_temperature_k", &C::colour_temperature_k, "K", Range::closed(0.0, 40000.0), "0 = unchanged"),
      number("ramp_s", &C::ramp_s, "s", Range::non_negative(), "linear ramp from the previous state"));
  return t;
}
inline const auto& lighting() {
  using C = LightingConfig;
  static const auto t = core::table<C>(core::list("lights", &C::lights, light(), "the lights (default: ambient + directional)"),
                                       core::list("schedule", &C::schedule, lighting_event(), "changes over time"));
  return t;
}
inline const auto& distractor() {
  using C = Distractor;
  using core::number;
  using core::Range;
  static const auto t = core::table<C>(
      core::name("shape", &C::shape, {"box", "sphere", "plate"}, ""),
      number("position", &C::position, "m", {}, "centre in W"),
      number("size", &C::size, "m", Range::positive(), "extents"),
      number("colour", &C::colour, "linear RGB", Range::closed(0.0, 1.0), "albedo"));
  return t;
}
}  // namespace render_tables

}  // namespace lfsim::sim
