// The CMOS camera model: presets, validation, the per-frame state (auto-exposure,
// schedule) and the driver of the passes in pipeline.cpp. Equations: docs/camera.md.
#include "lfsim/sim/camera/cmos.hpp"

#include "camera/noise.hpp"
#include "camera/pipeline.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace lfsim::sim {

using camera_detail::RawStats;

const std::vector<std::string>& cmos_preset_names() {
  static const std::vector<std::string> names{"ideal", "normal", "green-cast", "weak-light", "bright-light"};
  return names;
}

CmosConfig cmos_preset(const std::string& name) {
  CmosConfig c;  // the defaults are `normal`
  c.preset = name;
  if (name == "normal") return c;
  if (name == "ideal") {
    // The rendered radiance, clipped and sRGB-encoded: every stage off but the tone curve.
    c.exposure.enabled = false;
    c.auto_exposure.enabled = false;
    c.vignetting.enabled = false;
    c.motion_blur.enabled = false;
    c.colour_response.enabled = false;
    c.bayer.enabled = false;
    c.noise.enabled = false;
    c.saturation.enabled = false;
    c.adc.enabled = false;
    c.white_balance.enabled = false;
    c.ccm.enabled = false;
    c.jpeg.enabled = false;
    return c;
  }
  if (name == "green-cast") {
    // The paper's "large green component": fixed white-balance gains that under-correct
    // the sensor's green-heavy response (1.67, 1, 1.92 would whiten it), so a gray
    // patch comes out with G/R = 1 / (0.60 * 1.15) = 1.45 and G/B = 1.42.
    c.white_balance.mode = "fixed";
    c.white_balance.gains = {1.15, 1.0, 1.35};
    return c;
  }
  if (name == "weak-light") {
    // A dim scene: auto-exposure runs out of range (2x time, 4x gain = 8x) at 1/30 of
    // the light, so the image is about 1.3 stops dark and few electrons make it noisy.
    c.exposure.illumination_scale = 1.0 / 30.0;
    c.auto_exposure.max_gain = 4.0;
    return c;
  }
  if (name == "bright-light") {
    // A bright scene with a fixed exposure: highlights clip at full well and colours
    // wash out towards white.
    c.exposure.illumination_scale = 3.0;
    c.auto_exposure.enabled = false;
    return c;
  }
  std::string allowed;
  for (const auto& n : cmos_preset_names()) allowed += (allowed.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown camera preset '" + name + "' (allowed: " + allowed + ")");
}

namespace {

template <std::size_t N>
nlohmann::json arr(const std::array<double, N>& a) {
  return nlohmann::json(std::vector<double>(a.begin(), a.end()));
}

}  // namespace

void validate(const CmosConfig& c) { core::check_section(cmos_tables::config(), c, "cmos"); }

nlohmann::json to_json(const CmosConfig& c) {
  nlohmann::json j;
  j["preset"] = c.preset;
  j["exposure"] = {{"enabled", c.exposure.enabled},
                   {"time_scale", c.exposure.time_scale},
                   {"gain", c.exposure.gain},
                   {"illumination_scale", c.exposure.illumination_scale}};
  j["auto_exposure"] = {{"enabled", c.auto_exposure.enabled},
                        {"target", c.auto_exposure.target},
                        {"time_constant_s", c.auto_exposure.time_constant_s},
                        {"min_time_scale", c.auto_exposure.min_time_scale},
                        {"max_time_scale", c.auto_exposure.max_time_scale},
                        {"max_gain", c.auto_exposure.max_gain},
                        {"settle_first_frame", c.auto_exposure.settle_first_frame}};
  j["vignetting"] = {{"enabled", c.vignetting.enabled},
                     {"model", c.vignetting.model},
                     {"focal_px", c.vignetting.focal_px},
                     {"poly", arr(c.vignetting.poly)}};
  j["motion_blur"] = {{"enabled", c.motion_blur.enabled}, {"scale", c.motion_blur.scale}};
  j["colour_response"] = {{"enabled", c.colour_response.enabled}, {"matrix", arr(c.colour_response.matrix)}};
  j["bayer"] = {{"enabled", c.bayer.enabled}};
  j["noise"] = {{"enabled", c.noise.enabled},
                {"full_well_e", c.noise.full_well_e},
                {"read_noise_e", c.noise.read_noise_e}};
  j["saturation"] = {{"enabled", c.saturation.enabled}};
  j["adc"] = {{"enabled", c.adc.enabled}, {"bits", c.adc.bits}};
  j["white_balance"] = {{"enabled", c.white_balance.enabled},
                        {"mode", c.white_balance.mode},
                        {"gains", arr(c.white_balance.gains)},
                        {"max_gain", c.white_balance.max_gain}};
  j["ccm"] = {{"enabled", c.ccm.enabled}, {"matrix", arr(c.ccm.matrix)}};
  j["tone"] = {{"enabled", c.tone.enabled}, {"curve", c.tone.curve}, {"gamma", c.tone.gamma}};
  j["jpeg"] = {{"enabled", c.jpeg.enabled}, {"quality", c.jpeg.quality}};
  // The lens and post-tone ISP stages appear only when on, so that the labels of a
  // camera without them read as before those stages existed.
  if (c.defocus.enabled)
    j["defocus"] = {{"enabled", true},
                    {"model", c.defocus.model},
                    {"radius_px", c.defocus.radius_px},
                    {"sigma_px", c.defocus.sigma_px}};
  if (c.lateral_ca.enabled)
    j["lateral_ca"] = {{"enabled", true}, {"red_scale", c.lateral_ca.red_scale}, {"blue_scale", c.lateral_ca.blue_scale}};
  if (c.sharpen.enabled)
    j["sharpen"] = {{"enabled", true}, {"amount", c.sharpen.amount}, {"sigma_px", c.sharpen.sigma_px}};
  if (c.chroma_denoise.enabled) j["chroma_denoise"] = {{"enabled", true}, {"sigma_px", c.chroma_denoise.sigma_px}};
  if (c.yuv.enabled) j["yuv"] = {{"enabled", true}, {"format", c.yuv.format}, {"upsample", c.yuv.upsample}};
  j["schedule"] = nlohmann::json::array();
  for (const CmosEvent& e : c.schedule) {
    nlohmann::json je = {{"t", e.t}, {"ramp_s", e.ramp_s}};
    if (e.set_white_balance_gains) je["white_balance_gains"] = arr(e.white_balance_gains);
    if (e.set_colour_matrix) je["colour_matrix"] = arr(e.colour_matrix);
    if (e.set_illumination_scale) je["illumination_scale"] = e.illumination_scale;
    j["schedule"].push_back(je);
  }
  return j;
}

struct CmosCamera::State {
  CmosConfig config;
  std::uint64_t seed = 0;
  std::vector<std::uint8_t> tone;
  cv::Mat vignette;  // cached for the last image size
  camera_detail::IspScratch isp_scratch;  // buffers of the post-tone ISP stages
  int threads = 0;                        // 0: camera_threads()

  // Auto-exposure loop state.
  bool has_previous = false;
  double previous_t = 0.0;
  double previous_meter = 0.0;  // mean green raw signal of the previous frame
  double log_exposure = 0.0;    // log(time_scale * gain)

  nlohmann::json last;
};

CmosCamera::CmosCamera(CmosConfig config, std::uint64_t seed) : state_(std::make_unique<State>()) {
  validate(config);
  state_->config = std::move(config);
  state_->seed = seed;
  state_->tone = camera_detail::tone_table(state_->config.tone);
  state_->log_exposure = std::log(state_->config.exposure.time_scale * state_->config.exposure.gain);
}

bool CmosCamera::has_temporal_state() const {
  const CmosConfig& c = state_->config;
  return c.exposure.enabled && c.auto_exposure.enabled;
}

CmosCamera::~CmosCamera() = default;
CmosCamera::CmosCamera(CmosCamera&&) noexcept = default;
CmosCamera& CmosCamera::operator=(CmosCamera&&) noexcept = default;

const CmosConfig& CmosCamera::config() const { return state_->config; }

void CmosCamera::set_threads(int count) {
  if (count < 0 || count > kMaxCameraThreads)
    throw std::invalid_argument("CmosCamera::set_threads: " + std::to_string(count) + ": allowed 0 (automatic) .. " +
                                std::to_string(kMaxCameraThreads));
  state_->threads = count;
}

nlohmann::json CmosCamera::last_parameters() const { return state_->last; }

namespace {

// Blend weight of a scheduled event at time t: 0 before it, ramping to 1 over ramp_s.
double event_weight(const CmosEvent& e, double t) {
  if (t < e.t) return 0.0;
  if (e.ramp_s <= 0.0) return 1.0;
  return std::min(1.0, (t - e.t) / e.ramp_s);
}

std::array<float, 9> to_float(const std::array<double, 9>& a) {
  std::array<float, 9> f{};
  for (std::size_t i = 0; i < 9; ++i) f[i] = static_cast<float>(a[i]);
  return f;
}

constexpr std::array<double, 9> kIdentity{1, 0, 0, 0, 1, 0, 0, 0, 1};

}  // namespace

cv::Mat CmosCamera::capture(const cv::Mat& input, double t, std::uint64_t frame_index,
                            const ImageMotion& motion) {
  if (input.type() != CV_32FC3 || input.rows < 2 || input.cols < 2)
    throw std::invalid_argument("CmosCamera::capture: expected a CV_32FC3 image of at least 2x2 pixels, got type " +
                                std::to_string(input.type()) + " of " + std::to_string(input.cols) + "x" +
                                std::to_string(input.rows));
  State& s = *state_;
  const CmosConfig& c = s.config;
  const int threads = s.threads > 0 ? s.threads : camera_threads().count;
  // The lens (defocus, lateral CA) forms the image the sensor integrates; `scene`
  // is `input` itself when both are off.
  const cv::Mat scene = camera_detail::optics_pass(input, c.defocus, c.lateral_ca, threads);
  const cv::Mat& radiance = scene;

  // Scheduled changes in effect at t.
  double illumination = c.exposure.illumination_scale;
  std::array<double, 9> response = c.colour_response.matrix;
  for (const CmosEvent& e : c.schedule) {
    const double w = event_weight(e, t);
    if (w <= 0) continue;
    if (e.set_illumination_scale) illumination += w * (e.illumination_scale - illumination);
    if (e.set_colour_matrix)
      for (std::size_t i = 0; i < 9; ++i) response[i] += w * (e.colour_matrix[i] - response[i]);
  }
  if (!c.colour_response.enabled) response = kIdentity;
  if (!c.exposure.enabled) illumination = 1.0;

  // Auto-exposure: a first-order lag on log exposure towards target / meter, metered
  // on the previous frame (an AE loop cannot see the frame it is exposing).
  double time_scale = c.exposure.time_scale, gain = c.exposure.gain;
  const bool ae = c.exposure.enabled && c.auto_exposure.enabled;
  if (ae) {
    const AutoExposureStage& a = c.auto_exposure;
    if (!s.has_previous) {
      if (a.settle_first_frame) {
        // Predict this frame's mean green signal at unit exposure from the radiance.
        const cv::Scalar mean = cv::mean(radiance);
        const double g_raw = response[3] * mean[0] + response[4] * mean[1] + response[5] * mean[2];
        if (s.vignette.size() != radiance.size())
          s.vignette = camera_detail::vignetting_map(c.vignetting, radiance.cols, radiance.rows);
        const double meter = illumination * g_raw * cv::mean(s.vignette)[0];
        s.log_exposure = std::log(a.target / std::max(meter, 1e-6));
      }
    } else {
      const double dt = std::max(0.0, t - s.previous_t);
      const double alpha = a.time_constant_s > 0 ? 1.0 - std::exp(-dt / a.time_constant_s) : 1.0;
      s.log_exposure += alpha * std::log(a.target / std::max(s.previous_meter, 1e-6));
    }
    const double e_min = std::log(a.min_time_scale), e_max = std::log(a.max_time_scale * a.max_gain);
    s.log_exposure = std::clamp(s.log_exposure, e_min, e_max);
    // Time first (no noise cost), then gain, as sensor AE loops do.
    const double e = std::exp(s.log_exposure);
    time_scale = std::clamp(e, a.min_time_scale, a.max_time_scale);
    gain = std::clamp(e / time_scale, 1.0, a.max_gain);
  }
  if (!c.exposure.enabled) time_scale = gain = 1.0;

  // Motion blur over the actual exposure (ImageMotion is given for the nominal one).
  double du = 0, dv = 0;
  if (c.motion_blur.enabled) {
    du = motion.du_px * c.motion_blur.scale * time_scale;
    dv = motion.dv_px * c.motion_blur.scale * time_scale;
  }
  if (s.vignette.size() != radiance.size())
    s.vignette = camera_detail::vignetting_map(c.vignetting, radiance.cols, radiance.rows);

  camera_detail::SensorParams p;
  p.response = to_float(response);
  p.exposure = static_cast<float>(illumination * time_scale);
  p.gain = static_cast<float>(gain);
  p.bayer = c.bayer.enabled;
  p.noise = c.noise.enabled;
  p.full_well_e = static_cast<float>(c.noise.full_well_e);
  p.read_noise_e = static_cast<float>(c.noise.read_noise_e);
  p.saturate = c.saturation.enabled;
  p.adc = c.adc.enabled;
  p.adc_bits = c.adc.bits;
  p.noise_key = camera_detail::stream_key(s.seed, frame_index, camera_detail::Stream::kSensorNoise);
  p.poisson_key = camera_detail::stream_key(s.seed, frame_index, camera_detail::Stream::kPoissonUniform);
  p.blur_du_px = du;
  p.blur_dv_px = dv;
  RawStats stats;
  const cv::Mat raw = camera_detail::sensor_pass(radiance, s.vignette, p, stats, threads);

  // White balance: gray-world or fixed gains, then scheduled gains blended in.
  std::array<double, 3> wb{1, 1, 1};
  if (c.white_balance.enabled) {
    if (c.white_balance.mode == "gray-world") {
      const double g = stats.mean(1);
      const double lim = c.white_balance.max_gain;
      for (int ch : {0, 2}) {
        const double m = stats.mean(ch);
        wb[static_cast<std::size_t>(ch)] = m > 0 && g > 0 ? std::clamp(g / m, 1.0 / lim, lim) : 1.0;
      }
    } else {
      wb = c.white_balance.gains;
    }
    for (const CmosEvent& e : c.schedule) {
      const double w = event_weight(e, t);
      if (w > 0 && e.set_white_balance_gains)
        for (std::size_t i = 0; i < 3; ++i) wb[i] += w * (e.white_balance_gains[i] - wb[i]);
    }
  }
  // colour = CCM * diag(wb): one 3x3 product per pixel for both stages.
  const std::array<double, 9> ccm = c.ccm.enabled ? c.ccm.matrix : kIdentity;
  std::array<double, 9> colour{};
  for (std::size_t r = 0; r < 3; ++r)
    for (std::size_t k = 0; k < 3; ++k) colour[3 * r + k] = ccm[3 * r + k] * wb[k];

  cv::Mat out =
      camera_detail::isp_pass(raw, c.bayer.enabled, radiance.cols, radiance.rows, to_float(colour), s.tone, threads);
  out = camera_detail::isp_post_pass(out, c.sharpen, c.chroma_denoise, c.yuv, s.isp_scratch, threads);

  if (c.jpeg.enabled) {
    std::vector<std::uint8_t> buf;
    cv::imencode(".jpg", out, buf, {cv::IMWRITE_JPEG_QUALITY, c.jpeg.quality});
    out = cv::imdecode(buf, cv::IMREAD_COLOR);
  }

  const double meter = stats.mean(1);
  if (ae) {
    s.has_previous = true;
    s.previous_t = t;
    s.previous_meter = meter;
  }

  nlohmann::json j = to_json(c);
  j["frame"] = frame_index;
  j["t"] = t;
  j["seed"] = s.seed;
  j["exposure"]["time_scale"] = time_scale;
  j["exposure"]["gain"] = gain;
  j["exposure"]["illumination_scale"] = illumination;
  j["auto_exposure"]["metered_mean"] = meter;
  j["colour_response"]["matrix"] = arr(response);
  j["white_balance"]["gains"] = arr(wb);
  j["motion_blur"]["du_px"] = du;
  j["motion_blur"]["dv_px"] = dv;
  s.last = std::move(j);
  return out;
}

}  // namespace lfsim::sim
