// The modeled CMOS camera: turns a rendered linear-radiance image into the 8-bit image
// a cheap sensor would give. Pure image-in, image-out code, independent of the renderer.
// Stages and their parameters: docs/camera.md.
#pragma once

#include "lfsim/sim/camera/cmos_config.hpp"

#include <nlohmann/json_fwd.hpp>
#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace lfsim::sim {

// The camera's own motion during one exposure, in the image: the pixel displacement of
// the image centre from the start to the end of a NOMINAL exposure
// (CameraOptics::exposure_s; linear motion blur). The model scales it by the actual
// exposure time over the nominal one, so auto-exposure lengthens the blur in dim light.
struct ImageMotion {
  double du_px = 0.0;
  double dv_px = 0.0;
};

// The preset names accepted by cmos_preset().
const std::vector<std::string>& cmos_preset_names();

// The full configuration of a named preset; throws std::invalid_argument naming the
// preset and the allowed names if unknown.
CmosConfig cmos_preset(const std::string& name);

// Throws std::invalid_argument naming the first parameter out of its allowed range
// (the ranges of docs/camera.md, the same the scene parser enforces).
void validate(const CmosConfig& config);

// Every parameter of `config`, keyed as in the scene file's `cmos:` section.
nlohmann::json to_json(const CmosConfig& config);

class CmosCamera {
 public:
  // `seed` seeds the counter-based noise: frame `frame_index` of a camera with a given
  // seed always gets the same noise, whatever frames were captured before.
  CmosCamera(CmosConfig config, std::uint64_t seed);
  ~CmosCamera();
  CmosCamera(CmosCamera&&) noexcept;
  CmosCamera& operator=(CmosCamera&&) noexcept;

  // `radiance`: CV_32FC3, linear RGB (channel order R,G,B), 1.0 = the radiance that a
  // nominal exposure maps to full scale. Returns CV_8UC3 in OpenCV's B,G,R order.
  // `t` is the frame's time in seconds (auto-exposure state and scheduled changes);
  // frames must be captured in increasing time for auto-exposure to be meaningful.
  cv::Mat capture(const cv::Mat& radiance, double t, std::uint64_t frame_index,
                  const ImageMotion& motion = {});

  // Whether a capture depends on the frames captured before it (auto-exposure meters the
  // previous frame). Without it frame N can be captured alone.
  bool has_temporal_state() const;
  // The effect parameters used for the most recent capture (for the frame's labels).
  nlohmann::json last_parameters() const;

  const CmosConfig& config() const;

 private:
  struct State;  // config, seed, auto-exposure state, last parameters (cmos.cpp)
  std::unique_ptr<State> state_;
};

}  // namespace lfsim::sim
