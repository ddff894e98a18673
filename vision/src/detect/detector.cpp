#include "detect_internal.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace lfsim::vision {

namespace detail {

void validate(const cv::Mat& bgr8, const DetectorConfig& cfg) {
  if (bgr8.empty()) throw std::invalid_argument("detect: empty image");
  if (bgr8.type() != CV_8UC3)
    throw std::invalid_argument("detect: image must be 8-bit 3-channel BGR (CV_8UC3), got type " +
                                std::to_string(bgr8.type()));
  auto positive = [](int value, const char* key) {
    if (value < 1)
      throw std::invalid_argument(std::string("detector config: ") + key + " must be >= 1, got " +
                                  std::to_string(value));
  };
  positive(cfg.coarse_interval_px, "coarse_interval_px");
  positive(cfg.coarse_offset_px, "coarse_offset_px");
  positive(cfg.fine_interval_px, "fine_interval_px");
  positive(cfg.fine_offset_px, "fine_offset_px");
  positive(cfg.roi_size_px, "roi_size_px");
  positive(cfg.refined_interval_px, "refined_interval_px");
  positive(cfg.max_candidates, "max_candidates");
  positive(cfg.saddle_max_iter, "saddle_max_iter");
  positive(cfg.saddle_window_min_px, "saddle_window_min_px");
  if (cfg.saddle_window_max_px < cfg.saddle_window_min_px)
    throw std::invalid_argument("detector config: saddle_window_max_px must be >= saddle_window_min_px (" +
                                std::to_string(cfg.saddle_window_min_px) + "), got " +
                                std::to_string(cfg.saddle_window_max_px));
  if (cfg.saddle_window_retries < 0)
    throw std::invalid_argument("detector config: saddle_window_retries must be >= 0, got " +
                                std::to_string(cfg.saddle_window_retries));
  if (!(cfg.ring_radius_min_px > 0) || !(cfg.ring_radius_max_px >= cfg.ring_radius_min_px))
    throw std::invalid_argument("detector config: ring_radius_min_px must be > 0 and ring_radius_max_px >= it, got " +
                                std::to_string(cfg.ring_radius_min_px) + " and " +
                                std::to_string(cfg.ring_radius_max_px));
  if (cfg.refined_offsets_px.empty())
    throw std::invalid_argument("detector config: refined_offsets_px must not be empty");
  for (int k : cfg.refined_offsets_px) positive(k, "refined_offsets_px[]");
  if (!(cfg.ring_min_signal_sigmas >= 0) || !std::isfinite(cfg.ring_min_signal_sigmas))
    throw std::invalid_argument("detector config: ring_min_signal_sigmas must be a finite value >= 0, got " +
                                std::to_string(cfg.ring_min_signal_sigmas));
  if (!(cfg.ring_weak_ink_floor > 0 && cfg.ring_weak_ink_floor <= 1))
    throw std::invalid_argument("detector config: ring_weak_ink_floor must be in (0, 1], got " +
                                std::to_string(cfg.ring_weak_ink_floor));
  if (!(cfg.ring_strong_ink_factor >= 1) || !std::isfinite(cfg.ring_strong_ink_factor))
    throw std::invalid_argument("detector config: ring_strong_ink_factor must be a finite value >= 1, got " +
                                std::to_string(cfg.ring_strong_ink_factor));
  check_chroma_config(cfg.chroma, "detector config: chroma");
  check_chroma_config(cfg.retry_chroma, "detector config: retry_chroma");
  positive(cfg.white_balance.sample_step_px, "white_balance.sample_step_px");
  if (!(cfg.white_balance.max_gain >= 1.0 && cfg.white_balance.max_gain <= kMaxChromaGain))
    throw std::invalid_argument("detector config: white_balance.max_gain must be in [1, " +
                                std::to_string(kMaxChromaGain) + "], got " + std::to_string(cfg.white_balance.max_gain));
  if (cfg.refined_probe_angles_deg.empty())
    throw std::invalid_argument("detector config: refined_probe_angles_deg must not be empty");
}

}  // namespace detail

Detection detect_identifier(const cv::Mat& bgr8, const DetectorConfig& cfg) {
  detail::validate(bgr8, cfg);
  return cfg.mode == DetectMode::paper ? detail::detect_paper(bgr8, cfg)
                                       : detail::detect_refined(bgr8, cfg);
}

bool p_mark(const cv::Mat& bgr8, int i, int j, int k, double factor) {
  if (bgr8.type() != CV_8UC3) throw std::invalid_argument("p_mark: image must be CV_8UC3");
  if (k < 1 || i < 0 || j - k < 0 || i + k >= bgr8.cols || j >= bgr8.rows) return false;
  return detail::p_mark_unchecked(bgr8, PaperClassifier(factor), i, j, k);
}

namespace {

class ConfiguredDetector final : public IdentifierDetector {
 public:
  ConfiguredDetector(std::string name, DetectorConfig cfg)
      : name_(std::move(name)), cfg_(std::move(cfg)) {}
  Detection detect(const cv::Mat& bgr8) override { return detect_identifier(bgr8, cfg_); }
  std::string name() const override { return name_; }

 private:
  std::string name_;
  DetectorConfig cfg_;
};

class BaselineDetector final : public IdentifierDetector {
 public:
  Detection detect(const cv::Mat& bgr8) override {
    detail::validate(bgr8, DetectorConfig{});
    return detect_opencv_baseline(bgr8);
  }
  std::string name() const override { return "opencv_baseline"; }
};

}  // namespace

std::unique_ptr<IdentifierDetector> make_detector(const std::string& name,
                                                  const DetectorConfig& cfg) {
  if (name == "paper" || name == "refined") {
    DetectorConfig c = cfg;
    c.mode = name == "paper" ? DetectMode::paper : DetectMode::refined;
    return std::make_unique<ConfiguredDetector>(name, std::move(c));
  }
  if (name == "opencv_baseline") return std::make_unique<BaselineDetector>();
  if (name == "apriltag" || name == "aruco") return detail::make_tag_detector(tag_kind(name), cfg.tag);
  std::string allowed;
  for (const std::string& n : detector_names()) allowed += (allowed.empty() ? "" : ", ") + n;
  throw std::invalid_argument("unknown detector '" + name + "' (allowed: " + allowed + ")");
}

const std::vector<std::string>& detector_names() {
  static const std::vector<std::string> names{"paper", "refined", "opencv_baseline", "apriltag", "aruco"};
  return names;
}

}  // namespace lfsim::vision
