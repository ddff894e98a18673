// The modeled CMOS camera: turns a rendered linear-radiance image into the 8-bit image
// a cheap sensor would give. Pure image-in, image-out code, independent of the renderer.
// Stages and their parameters: docs/camera.md.
#pragma once

#include "lfsim/core/config_table.hpp"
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

// The full configuration of a named preset; throws std::invalid_argument naming the
// preset and the allowed names if unknown.
CmosConfig cmos_preset(const std::string& name);

// The limits of every `cmos:` key, read by the scene parser and by validate().
namespace cmos_tables {
inline const auto& defocus() {
  using S = DefocusStage;
  static const auto t = core::table<S>(
      core::flag("enabled", &S::enabled, "lens defocus before the sensor"),
      core::name("model", &S::model, cmos_limits::defocus_models, "point-spread function"),
      core::number("radius_px", &S::radius_px, "px", cmos_limits::defocus_radius_px, "disc radius (blur circle)"),
      core::number("sigma_px", &S::sigma_px, "px", cmos_limits::defocus_sigma_px,
                   "gaussian standard deviation (taps to 3 sigma, at most 8 px)"));
  return t;
}
inline const auto& lateral_ca() {
  using S = LateralCaStage;
  static const auto t = core::table<S>(
      core::flag("enabled", &S::enabled, "lateral chromatic aberration before the sensor"),
      core::number("red_scale", &S::red_scale, "", cmos_limits::lateral_ca_scale,
                   "k_R: red scaled by 1 + k_R about the centre (shift k_R r px)"),
      core::number("blue_scale", &S::blue_scale, "", cmos_limits::lateral_ca_scale,
                   "k_B: blue scaled by 1 + k_B about the centre"));
  return t;
}
inline const auto& exposure() {
  using S = ExposureStage;
  using core::number;
  using core::Range;
  static const auto t = core::table<S>(
      core::flag("enabled", &S::enabled, "switch the stage on"),
      number("time_scale", &S::time_scale, "", Range::closed(1e-3, 100.0), "exposure time / nominal (camera.exposure_s)"),
      number("gain", &S::gain, "", Range::closed(0.1, 64.0), "analog gain"),
      number("illumination_scale", &S::illumination_scale, "", Range::closed(0.0, 1000.0),
             "multiplier on the incoming radiance (a dimmer or brighter scene)"));
  return t;
}
// max_time_scale below min_time_scale would leave the loop no exposure to choose.
inline void check_auto_exposure(const AutoExposureStage& s) {
  if (s.max_time_scale < s.min_time_scale)
    throw core::ConfigError("max_time_scale", "value " + format_double(s.max_time_scale) +
                                                  " < min_time_scale = " + format_double(s.min_time_scale) +
                                                  " (allowed >= min_time_scale)");
}
inline const auto& auto_exposure() {
  using S = AutoExposureStage;
  using core::number;
  using core::Range;
  static const auto t = core::table<S>(
      &check_auto_exposure, core::flag("enabled", &S::enabled, "switch the stage on"),
      number("target", &S::target, "", Range::closed(1e-3, 1.0), "wanted mean green signal, fraction of full scale"),
      number("time_constant_s", &S::time_constant_s, "s", Range::closed(0.0, 60.0),
             "time constant of the loop's lag; 0 = instant"),
      number("min_time_scale", &S::min_time_scale, "", Range::closed(1e-3, 100.0), "shortest exposure / nominal"),
      number("max_time_scale", &S::max_time_scale, "", Range::closed(1e-3, 100.0),
             "longest exposure / nominal; at least min_time_scale"),
      number("max_gain", &S::max_gain, "", Range::closed(1.0, 64.0), "highest analog gain after the longest time"),
      core::flag("settle_first_frame", &S::settle_first_frame, "meter the first frame itself and start converged"));
  return t;
}
inline const auto& vignetting() {
  using S = VignettingStage;
  using core::Range;
  static const auto t = core::table<S>(
      core::flag("enabled", &S::enabled, "switch the stage on"),
      core::name("model", &S::model, {"cos4", "poly"}, "fall-off model"),
      core::number("focal_px", &S::focal_px, "px", Range::closed(0.0, 1e6), "cos4 focal length; 0 = from a 60 deg field of view"),
      core::number("poly", &S::poly, "", Range::closed(-10.0, 10.0), "a1 a2 a3 of the poly model"));
  return t;
}
inline const auto& motion_blur() {
  using S = MotionBlurStage;
  static const auto t = core::table<S>(
      core::flag("enabled", &S::enabled, "switch the stage on"),
      core::number("scale", &S::scale, "", core::Range::closed(0.0, 100.0), "multiplier on the image motion"));
  return t;
}
inline const auto& colour_response() {
  using S = ColourResponseStage;
  static const auto t = core::table<S>(
      core::flag("enabled", &S::enabled, "switch the stage on"),
      core::number("matrix", &S::matrix, "", core::Range::closed(-10.0, 10.0), "sensor response, row-major raw = M rgb"));
  return t;
}
inline const auto& bayer() {
  static const auto t = core::table<BayerStage>(core::flag("enabled", &BayerStage::enabled, "RGGB mosaic and bilinear demosaic"));
  return t;
}
inline const auto& noise() {
  using S = NoiseStage;
  static const auto t = core::table<S>(
      core::flag("enabled", &S::enabled, "switch the stage on"),
      core::number("full_well_e", &S::full_well_e, "e-", core::Range::closed(1.0, 1e7), "electrons at full scale"),
      core::number("read_noise_e", &S::read_noise_e, "e- rms", core::Range::closed(0.0, 1e4), "read noise"));
  return t;
}
inline const auto& saturation() {
  static const auto t = core::table<SaturationStage>(core::flag("enabled", &SaturationStage::enabled, "full-well clipping"));
  return t;
}
inline const auto& adc() {
  using S = AdcStage;
  static const auto t = core::table<S>(core::flag("enabled", &S::enabled, "switch the stage on"),
                                       core::number("bits", &S::bits, "", core::Range::closed(4, 16), "bits per sample"));
  return t;
}
inline const auto& white_balance() {
  using S = WhiteBalanceStage;
  using core::Range;
  static const auto t = core::table<S>(
      core::flag("enabled", &S::enabled, "switch the stage on"),
      core::name("mode", &S::mode, {"gray-world", "fixed"}, "gains from the frame, or as given"),
      core::number("gains", &S::gains, "", Range::closed(1e-3, 100.0), "R G B gains of fixed mode"),
      core::number("max_gain", &S::max_gain, "", Range::closed(1.0, 100.0), "bound on gray-world gains"));
  return t;
}
inline const auto& ccm() {
  using S = CcmStage;
  static const auto t = core::table<S>(
      core::flag("enabled", &S::enabled, "switch the stage on"),
      core::number("matrix", &S::matrix, "", core::Range::closed(-10.0, 10.0), "colour-correction matrix, row-major"));
  return t;
}
inline const auto& tone() {
  using S = ToneStage;
  static const auto t = core::table<S>(
      core::flag("enabled", &S::enabled, "switch the stage on"),
      core::name("curve", &S::curve, {"srgb", "gamma"}, "tone curve to 8 bits"),
      core::number("gamma", &S::gamma, "", core::Range::closed(0.1, 10.0), "exponent of the gamma curve"));
  return t;
}
inline const auto& sharpen() {
  using S = SharpenStage;
  static const auto t = core::table<S>(
      core::flag("enabled", &S::enabled, "unsharp mask after the tone curve"),
      core::number("amount", &S::amount, "", cmos_limits::sharpen_amount, "out = in + amount (in - G_sigma * in)"),
      core::number("sigma_px", &S::sigma_px, "px", cmos_limits::isp_sigma_px, "standard deviation of the Gaussian"));
  return t;
}
inline const auto& chroma_denoise() {
  using S = ChromaDenoiseStage;
  static const auto t = core::table<S>(
      core::flag("enabled", &S::enabled, "Gaussian blur of Cb and Cr after the tone curve"),
      core::number("sigma_px", &S::sigma_px, "px", cmos_limits::isp_sigma_px, "standard deviation of the chroma blur"));
  return t;
}
inline const auto& yuv() {
  using S = YuvStage;
  static const auto t = core::table<S>(
      core::flag("enabled", &S::enabled, "chroma subsampling of the output"),
      core::name("format", &S::format, cmos_limits::yuv_formats, "chroma averaged over 1x1, 2x1 or 2x2 blocks"),
      core::name("upsample", &S::upsample, cmos_limits::yuv_upsampling, "how the receiver restores full chroma"));
  return t;
}
inline const auto& jpeg() {
  using S = JpegStage;
  static const auto t = core::table<S>(core::flag("enabled", &S::enabled, "re-encode the output as JPEG"),
                                       core::number("quality", &S::quality, "", core::Range::closed(1, 100), "JPEG quality"));
  return t;
}
// An event that sets nothing is a mistake: it would silently do nothing.
inline void check_event(const CmosEvent& e) {
  if (!e.set_white_balance_gains && !e.set_colour_matrix && !e.set_illumination_scale)
    throw core::ConfigError("t", "the event changes nothing (set white_balance_gains, colour_matrix or illumination_scale)");
}
inline const auto& event() {
  using S = CmosEvent;
  using core::number;
  using core::Range;
  static const auto t = core::table<S>(
      &check_event,
      number("t", &S::t, "s", Range::non_negative(), "start of the change; required, not before the previous event's"),
      number("ramp_s", &S::ramp_s, "s", Range::non_negative(), "duration of the linear blend; 0 = a step"),
      number("white_balance_gains", &S::white_balance_gains, "", Range::closed(1e-3, 100.0),
             "switch white balance to these fixed R G B gains"),
      number("colour_matrix", &S::colour_matrix, "", Range::closed(-10.0, 10.0), "new sensor response"),
      number("illumination_scale", &S::illumination_scale, "", Range::closed(0.0, 1000.0), "new exposure.illumination_scale"));
  return t;
}
// The schedule runs forward in time: an event before its predecessor would never start.
inline void check_cmos(const CmosConfig& c) {
  for (std::size_t i = 1; i < c.schedule.size(); ++i)
    if (c.schedule[i].t < c.schedule[i - 1].t)
      throw core::ConfigError("schedule[" + std::to_string(i) + "].t",
                              "events must be in increasing time (previous t = " +
                                  format_double(c.schedule[i - 1].t) + ")");
}
inline const auto& config() {
  using C = CmosConfig;
  using core::section;
  static const auto t = core::table<C>(
      &check_cmos, core::name("preset", &C::preset, cmos_preset_names(), "applied first; any other key then overrides it"),
      // The lens and post-tone ISP stages came later: scene_hash leaves them out while off.
      core::added_section("defocus", &C::defocus, defocus(), ""),
      core::added_section("lateral_ca", &C::lateral_ca, lateral_ca(), ""),
      section("exposure", &C::exposure, exposure(), ""), section("auto_exposure", &C::auto_exposure, auto_exposure(), ""),
      section("vignetting", &C::vignetting, vignetting(), ""), section("motion_blur", &C::motion_blur, motion_blur(), ""),
      section("colour_response", &C::colour_response, colour_response(), ""), section("bayer", &C::bayer, bayer(), ""),
      section("noise", &C::noise, noise(), ""), section("saturation", &C::saturation, saturation(), ""),
      section("adc", &C::adc, adc(), ""), section("white_balance", &C::white_balance, white_balance(), ""),
      section("ccm", &C::ccm, ccm(), ""), section("tone", &C::tone, tone(), ""),
      core::added_section("sharpen", &C::sharpen, sharpen(), ""),
      core::added_section("chroma_denoise", &C::chroma_denoise, chroma_denoise(), ""),
      core::added_section("yuv", &C::yuv, yuv(), ""), section("jpeg", &C::jpeg, jpeg(), ""),
      core::list("schedule", &C::schedule, event(), "timed parameter changes"));
  return t;
}
}  // namespace cmos_tables

// Throws std::invalid_argument "cmos.key: ..." naming the first parameter out of its
// allowed range (cmos_tables, the same the scene parser enforces).
void validate(const CmosConfig& config);

// Every parameter of `config`, keyed as in the scene file's `cmos:` section.
nlohmann::json to_json(const CmosConfig& config);

// The threads the camera model splits each frame's rows over (docs/camera.md,
// "Threads"). Every count gives the same bytes; only the wall time differs.
inline constexpr int kMaxCameraThreads = 64;
struct CameraThreads {
  int count = 1;          // threads per frame, 1..kMaxCameraThreads (typ. 2 for one run, 1 for several)
  std::string chosen_by;  // "user" (LFSIM_CAMERA_THREADS) | "lfsim" (choose_camera_threads)
                          // | "" (nobody: 1)
  std::string reason;     // why lfsim chose it, e.g. "one run on 2 cores"
  nlohmann::json to_json() const;
};

// Chooses the count for `side_by_side` runs at once (1: one run; N: --jobs N), as
// choose_render_threads does for llvmpipe (which calls it): 1 when several runs share
// the cores, min(2, cores) for one run (the loop's own thread plus one worker). The
// environment variable LFSIM_CAMERA_THREADS (1..kMaxCameraThreads), when set, wins;
// throws std::invalid_argument naming it if its value is not allowed. Unlike
// LP_NUM_THREADS it may be chosen again at any time. Returns what is in force.
CameraThreads choose_camera_threads(int side_by_side);
// What is in force now (throws as above on a bad LFSIM_CAMERA_THREADS).
CameraThreads camera_threads();
// Joins the workers the camera model has started (call it between frames), so that the
// process is single-threaded again before it forks worker processes; later frames
// start them again when they need them.
void release_camera_threads();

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

  // Threads this camera splits its frames over: 0 (the default) follows
  // camera_threads(), 1..kMaxCameraThreads fixes it; throws std::invalid_argument otherwise.
  void set_threads(int count);

 private:
  struct State;  // config, seed, auto-exposure state, last parameters (cmos.cpp)
  std::unique_ptr<State> state_;
};

}  // namespace lfsim::sim
