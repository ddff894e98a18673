#include "lfsim/sim/dataset/synthetic.hpp"
#include "lfsim/core/splitmix.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace lfsim::sim::dataset {
namespace {

std::uint8_t clamp_u8(int v) { return static_cast<std::uint8_t>(std::clamp(v, 0, 255)); }

}  // namespace

SyntheticSampleSource::SyntheticSampleSource(SyntheticSourceConfig config, std::uint64_t seed)
    : config_(config), seed_(seed) {
  if (config_.width < 64 || config_.height < 64)
    throw std::invalid_argument("synthetic source: image must be at least 64x64, got " +
                                std::to_string(config_.width) + "x" + std::to_string(config_.height));
  if (config_.noise_amplitude < 0 || config_.noise_amplitude > 127)
    throw std::invalid_argument("synthetic source: noise_amplitude out of range (allowed 0..127)");
}

Sample SyntheticSampleSource::make(std::uint64_t index) {
  const int w = config_.width, h = config_.height;
  const std::uint64_t key = splitmix64(seed_ ^ splitmix64(index + 0x5eedULL));
  Sample s;
  s.index = index;
  s.image.create(h, w, CV_8UC3);

  const int a = config_.noise_amplitude;
  const auto span = static_cast<std::uint64_t>(2 * a + 1);
  for (int y = 0; y < h; ++y) {
    std::uint8_t* row = s.image.ptr<std::uint8_t>(y);
    std::uint64_t counter = key ^ (static_cast<std::uint64_t>(y) << 32);
    std::uint64_t bits = 0;
    int left = 0;
    for (int x = 0; x < w; ++x) {
      const int base[3] = {40 + 160 * x / w, 40 + 160 * y / h, 120};
      for (int c = 0; c < 3; ++c) {
        if (left == 0) {
          bits = splitmix64(counter++);
          left = 8;
        }
        const int n = a == 0 ? 0 : static_cast<int>((bits & 0xff) % span) - a;
        bits >>= 8;
        --left;
        row[3 * x + c] = clamp_u8(base[c] + n);
      }
    }
  }

  // The identifier: a 2x2 checker (top row green | red, bottom row red | green, as the
  // camera sees it) of block size b px, centred at (cu, cv) in OpenCV pixel coordinates.
  const bool visible = config_.negative_every == 0 ||
                       index % config_.negative_every != config_.negative_every - 1;
  // Block size from 1/40 to 1/12 of the short side (12..40 px at 640x480).
  const double side = std::min(w, h);
  const double b = side / 40.0 + (side / 12.0 - side / 40.0) * unit_interval(splitmix64(key + 1));
  double cu = b + (w - 1 - 2 * b) * unit_interval(splitmix64(key + 2));
  double cv = b + (h - 1 - 2 * b) * unit_interval(splitmix64(key + 3));
  if (!visible) cu = -4.0 * b;  // out of view to the left: a negative sample
  if (visible) {
    const cv::Vec3b green(30, 200, 30), red(30, 30, 200);
    const int x0 = std::max(0, static_cast<int>(std::ceil(cu - b)));
    const int x1 = std::min(w - 1, static_cast<int>(std::floor(cu + b)));
    const int y0 = std::max(0, static_cast<int>(std::ceil(cv - b)));
    const int y1 = std::min(h - 1, static_cast<int>(std::floor(cv + b)));
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const bool left_half = x < cu, top_half = y < cv;
        s.image.at<cv::Vec3b>(y, x) = (left_half == top_half) ? green : red;
      }
  }

  const double fx = 554.2562584220407, fy = fx, cx = (w - 1) / 2.0, cy = (h - 1) / 2.0;
  const double depth = 0.5 + 3.0 * unit_interval(splitmix64(key + 4));  // m, along the optical axis
  const double xc = (cu - cx) / fx * depth, yc = (cv - cy) / fy * depth;

  nlohmann::json grid = nlohmann::json::array();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) grid.push_back({cu + (c - 1) * b, cv + (r - 1) * b});

  nlohmann::json& l = s.labels;
  l["camera"] = {
      {"K", {{fx, 0.0, cx}, {0.0, fy, cy}, {0.0, 0.0, 1.0}}},
      {"dist", {0.0, 0.0, 0.0, 0.0, 0.0}},
      {"T_camera_world", {{1.0, 0.0, 0.0, 0.0}, {0.0, 0.0, -1.0, 0.25}, {0.0, 1.0, 0.0, 0.0}, {0.0, 0.0, 0.0, 1.0}}},
      {"width", w},
      {"height", h}};
  l["identifier"] = {{"centre_world", {xc, depth, 0.25 - yc}},
                     {"centre_px", {cu, cv}},
                     {"grid_px", grid},
                     {"visible", visible},
                     {"occluded_fraction", 0.0},
                     {"block_px", b}};
  l["relative"] = {{"x", xc}, {"y", depth}};
  l["effects"] = {{"source", "synthetic"}, {"noise_amplitude_dn", a}};
  return s;
}

}  // namespace lfsim::sim::dataset
