// Shared helpers for the renderer tests.
#pragma once

#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/sim/scene.hpp"
#include "lfsim/test/hash.hpp"

#include <opencv2/core.hpp>

#include <cmath>
#include <cstdint>

namespace lfsim::sim::test {

// A small scene: follower at the origin heading +x, leader `range_m` ahead (body
// centre to body centre), no distractors, camera w x h with a 60 degree field of view.
inline Scene small_scene(int w = 160, int h = 120, double range_m = 1.0) {
  Scene s;
  s.camera.width = w;
  s.camera.height = h;
  s.follower.start = {0.0, 0.0, 0.0};
  s.leader.start = {range_m, 0.0, 0.0};
  s.world.obstacles.clear();
  s.distractors.clear();
  return s;
}

inline RenderState start_state(const Scene& s, double t = 0.0) {
  return {t, s.leader.start, s.follower.start};
}

// Linear RGB float -> 8-bit sRGB, channel order kept (R,G,B); clipped at 1.
inline cv::Mat srgb8(const cv::Mat& radiance) {
  cv::Mat out(radiance.size(), CV_8UC3);
  for (int v = 0; v < radiance.rows; ++v) {
    for (int u = 0; u < radiance.cols; ++u) {
      const cv::Vec3f c = radiance.at<cv::Vec3f>(v, u);
      cv::Vec3b o;
      for (int k = 0; k < 3; ++k) {
        const double x = std::clamp(static_cast<double>(c[k]), 0.0, 1.0);
        const double e = x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
        o[k] = static_cast<unsigned char>(std::lround(255.0 * e));
      }
      out.at<cv::Vec3b>(v, u) = o;
    }
  }
  return out;
}

// FNV-1a over a matrix's bytes, with the offset basis the golden image hash was stored with.
inline std::uint64_t fnv1a(const cv::Mat& m) { return lfsim::test::fnv1a(m, lfsim::test::kFnvOffsetBasisShort); }

}  // namespace lfsim::sim::test
