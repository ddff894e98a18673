// Scene configuration the renderer reads: the follower camera's optics and the lights.
// The CMOS sensor model that turns the rendered radiance into an 8-bit image is
// configured separately (lfsim/sim/camera/cmos_config.hpp).
#pragma once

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
};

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

}  // namespace lfsim::sim
