#include "lfsim/vision/colour.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace lfsim::vision {

PaperClassifier::PaperClassifier(double factor) {
  if (!std::isfinite(factor) || factor <= 0.0 || factor > 100.0)
    throw std::invalid_argument("colour factor must be in (0, 100], got " + std::to_string(factor));
  num_ = std::llround(factor * 1e6);
}

PixelClass classify_paper(std::uint8_t r, std::uint8_t g, std::uint8_t b, double factor) {
  const std::uint8_t bgr[3] = {b, g, r};
  return PaperClassifier(factor)(bgr);
}

WhiteBalance estimate_white_balance(const cv::Mat& bgr8, const WhiteBalanceConfig& cfg) {
  WhiteBalance wb;
  if (bgr8.empty() || bgr8.type() != CV_8UC3) return wb;
  const int step = std::max(1, cfg.sample_step_px);
  double sum[3] = {0, 0, 0};
  long n = 0;
  for (int y = step / 2; y < bgr8.rows; y += step) {
    const std::uint8_t* row = bgr8.ptr<std::uint8_t>(y);
    for (int x = step / 2; x < bgr8.cols; x += step) {
      const std::uint8_t* p = row + 3 * x;
      if (p[0] > cfg.saturated || p[1] > cfg.saturated || p[2] > cfg.saturated) continue;
      sum[0] += p[0];
      sum[1] += p[1];
      sum[2] += p[2];
      ++n;
    }
  }
  if (n == 0) return wb;
  const double mean = (sum[0] + sum[1] + sum[2]) / (3.0 * static_cast<double>(n));
  if (mean < 1.0) return wb;  // a black frame has no colour to balance
  const double lo = 1.0 / cfg.max_gain, hi = cfg.max_gain;
  for (int c = 0; c < 3; ++c) {
    const double mc = sum[c] / static_cast<double>(n);
    wb.gain_bgr[static_cast<std::size_t>(c)] = mc > 0 ? std::clamp(mean / mc, lo, hi) : hi;
  }
  return wb;
}

void check_chroma_config(const ChromaConfig& cfg, const std::string& key) {
  auto in = [&](double value, double lo, double hi, const char* field) {
    if (!(value >= lo && value <= hi))
      throw std::invalid_argument(key + "." + field + " must be in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                                  "], got " + std::to_string(value));
  };
  in(cfg.margin, 0.0, 8.0, "margin");
  in(cfg.floor_levels, 0.0, 255.0, "floor_levels");
  in(cfg.green_blue_weight, 0.0, 16.0, "green_blue_weight");
  in(cfg.red_blue_weight, 0.0, 16.0, "red_blue_weight");
}

ChromaClassifier::ChromaClassifier(const WhiteBalance& wb, const ChromaConfig& cfg) {
  check_chroma_config(cfg, "chroma");
  for (const double g : wb.gain_bgr)
    if (!(std::abs(g) <= kMaxChromaGain))
      throw std::invalid_argument("white balance gain must be finite and within +-" + std::to_string(kMaxChromaGain) +
                                  ", got " + std::to_string(g));
  for (std::size_t c = 0; c < 3; ++c)
    for (int x = 0; x < 256; ++x)
      lut_[c][static_cast<std::size_t>(x)] =
          static_cast<int>(std::lround(x * wb.gain_bgr[c] * 64.0));
  margin_q8_ = static_cast<int>(std::lround(cfg.margin * 256.0));
  blue_q8_ = static_cast<int>(std::lround(cfg.green_blue_weight * 256.0));
  red_blue_q8_ = static_cast<int>(std::lround(cfg.red_blue_weight * 256.0));
  floor3_q_ = static_cast<int>(std::lround(3.0 * cfg.floor_levels * 64.0));
  eps_q_ = 24 * 64;  // 24 levels: keeps the chroma of near-black pixels near 0
  // The early exits' thresholds: the full tests with b' = 0, which is where they are weakest
  // when every table is non-negative and the margin is too (b' then only raises the other
  // side's maximum and the sum). With each table non-decreasing (a gain >= 0, so from
  // lut[0] = 0 on every value is >= 0), the values of the weaker channel that pass, for a
  // fixed dominant one, are a run from 0 (the left side falls by 3 per unit, the right one
  // does not fall), and the run grows with the dominant channel (a unit of it adds 3 on the
  // left and at most ceil(margin) <= 3 on the right): count on from the last.
  const bool ordered = std::is_sorted(lut_[0].begin(), lut_[0].end()) &&
                       std::is_sorted(lut_[1].begin(), lut_[1].end()) &&
                       std::is_sorted(lut_[2].begin(), lut_[2].end()) && margin_q8_ >= 0 && margin_q8_ <= 3 * 256;
  auto dominates = [this](int hi, int lo) { return 3 * (hi - lo) > ((margin_q8_ * (hi + lo)) >> 8) + floor3_q_; };
  std::uint16_t g = 0, r = 0;
  for (std::size_t x = 0; x < 256; ++x) {
    while (g < 256 && (!ordered || dominates(lut_[2][x], lut_[1][g]))) ++g;
    while (r < 256 && (!ordered || dominates(lut_[1][x], lut_[2][r]))) ++r;
    red_g_below_[x] = g;
    green_r_below_[x] = r;
  }
}

}  // namespace lfsim::vision
