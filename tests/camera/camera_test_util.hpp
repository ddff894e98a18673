// Shared inputs and helpers of the camera tests: procedural radiance images (no
// renderer needed) and a configuration with every stage off.
#pragma once

#include "lfsim/sim/camera/cmos.hpp"
#include "lfsim/test/hash.hpp"

#include <opencv2/core.hpp>

#include <cmath>
#include <cstdint>

namespace lfsim::sim::test {

// The reference input of the golden hashes: a horizontal gradient in R, a vertical one
// in G, a diagonal one in B, plus a gray patch, a red and a green patch, a white one
// above full scale (clipping) and a black one (deep shadow, exact Poisson path).
inline cv::Mat reference_radiance(int w = 160, int h = 120) {
  cv::Mat img(h, w, CV_32FC3);
  for (int y = 0; y < h; ++y) {
    auto* row = img.ptr<cv::Vec3f>(y);
    for (int x = 0; x < w; ++x) {
      const float u = static_cast<float>(x) / static_cast<float>(w - 1);
      const float v = static_cast<float>(y) / static_cast<float>(h - 1);
      cv::Vec3f c{0.05f + 0.7f * u, 0.05f + 0.6f * v, 0.4f * (1.0f - 0.5f * (u + v))};
      const int px = x * 5 / w, py = y * 4 / h;
      if (py == 1 && px == 1) c = {0.3f, 0.3f, 0.3f};
      if (py == 1 && px == 2) c = {0.6f, 0.04f, 0.04f};
      if (py == 1 && px == 3) c = {0.04f, 0.5f, 0.04f};
      if (py == 2 && px == 1) c = {1.5f, 1.5f, 1.5f};
      if (py == 2 && px == 3) c = {0.0f, 0.0f, 0.0f};
      row[x] = c;
    }
  }
  return img;
}

inline cv::Mat flat(int w, int h, float r, float g, float b) {
  return cv::Mat(h, w, CV_32FC3, cv::Scalar(r, g, b));
}

// Every stage off, tone curve included: the output is clamp(radiance) * 255, rounded.
inline CmosConfig all_off() {
  CmosConfig c = cmos_preset("ideal");
  c.tone.enabled = false;
  return c;
}

using lfsim::test::fnv1a;

// Mean of the channels (B, G, R order of the output) over a rectangle.
inline cv::Scalar mean_bgr(const cv::Mat& out, cv::Rect r) { return cv::mean(out(r)); }

inline double srgb_encode(double v) {
  v = std::clamp(v, 0.0, 1.0);
  return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

}  // namespace lfsim::sim::test
