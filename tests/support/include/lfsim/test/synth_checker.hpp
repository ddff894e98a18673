// Synthetic images of the red/green identifier for tests and benchmarks.
//
// The identifier is drawn in its own plane coordinates (x right, y down, unit = one block,
// centre at the origin; top row green | red, bottom row red | green, i.e. red where x y < 0),
// surrounded by a neutral board, and mapped into the image by a homography H (plane ->
// pixels). Each pixel is the average of S x S samples over its footprint
// [u - 0.5, u + 0.5] x [v - 0.5, v + 0.5] (anti-aliasing by supersampling). The true centre
// is H (0, 0, 1). Everything is deterministic for a given seed.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

namespace lfsim::test {

struct Rgb {
  double r = 0, g = 0, b = 0;
};

struct CheckerSpec {
  cv::Matx33d H = cv::Matx33d::eye();  // identifier plane (blocks) -> image (px)
  double border_blocks = 0.35;          // blocks; neutral board around the 2x2 checker
  Rgb red{190, 45, 40};                 // 8-bit RGB as a camera sees the printed colours
  Rgb green{40, 150, 70};
  Rgb board{205, 205, 198};
  int supersample = 5;  // samples per pixel side
};

// H = T(centre) R(rot) A diag(block, block) P, with P = [1 0 0; 0 1 0; px py 1] a projective
// tilt in block units (px = 0.1: the right block edge is ~10% farther away) and
// A = [aspect shear; 0 1] the foreshortening of an obliquely seen board. P and A keep the
// origin fixed, so the true centre is (cu, cv) whatever the tilt. Positive rot turns the
// identifier clockwise on screen (v points down).
inline cv::Matx33d checker_homography(double cu, double cv_, double block_px, double rot_deg,
                                      double tilt_x = 0, double tilt_y = 0, double aspect = 1,
                                      double shear = 0) {
  const double a = rot_deg * std::numbers::pi / 180.0, c = std::cos(a), s = std::sin(a);
  const cv::Matx33d T(1, 0, cu, 0, 1, cv_, 0, 0, 1);
  const cv::Matx33d R(c, -s, 0, s, c, 0, 0, 0, 1);
  const cv::Matx33d A(aspect, shear, 0, 0, 1, 0, 0, 0, 1);
  const cv::Matx33d S(block_px, 0, 0, 0, block_px, 0, 0, 0, 1);
  const cv::Matx33d P(1, 0, 0, 0, 1, 0, tilt_x, tilt_y, 1);
  return T * R * A * S * P;
}

inline cv::Point2d checker_centre(const cv::Matx33d& H) {
  return {H(0, 2) / H(2, 2), H(1, 2) / H(2, 2)};
}

inline cv::Vec3b to_bgr(const Rgb& c) {
  auto q = [](double x) { return cv::saturate_cast<std::uint8_t>(x); };
  return {q(c.b), q(c.g), q(c.r)};
}

inline void draw_checker(cv::Mat& img, const CheckerSpec& spec) {
  CV_Assert(img.type() == CV_8UC3);
  const cv::Matx33d Hi = spec.H.inv();
  const double e = 1.0 + spec.border_blocks;
  // Bounding box of the board's image (corners only: a homography maps the convex board
  // onto a convex quadrilateral when it stays in front of the camera).
  double umin = 1e9, umax = -1e9, vmin = 1e9, vmax = -1e9;
  for (double x : {-e, e})
    for (double y : {-e, e}) {
      const cv::Vec3d p = spec.H * cv::Vec3d(x, y, 1);
      umin = std::min(umin, p[0] / p[2]);
      umax = std::max(umax, p[0] / p[2]);
      vmin = std::min(vmin, p[1] / p[2]);
      vmax = std::max(vmax, p[1] / p[2]);
    }
  const int u0 = std::max(0, static_cast<int>(std::floor(umin)) - 1);
  const int u1 = std::min(img.cols - 1, static_cast<int>(std::ceil(umax)) + 1);
  const int v0 = std::max(0, static_cast<int>(std::floor(vmin)) - 1);
  const int v1 = std::min(img.rows - 1, static_cast<int>(std::ceil(vmax)) + 1);
  const int S = spec.supersample;
  for (int v = v0; v <= v1; ++v) {
    for (int u = u0; u <= u1; ++u) {
      cv::Vec3b& dst = img.at<cv::Vec3b>(v, u);
      double acc[3] = {0, 0, 0};
      int inside = 0;
      for (int sy = 0; sy < S; ++sy)
        for (int sx = 0; sx < S; ++sx) {
          const double uu = u - 0.5 + (sx + 0.5) / S, vv = v - 0.5 + (sy + 0.5) / S;
          const cv::Vec3d p = Hi * cv::Vec3d(uu, vv, 1);
          const double x = p[0] / p[2], y = p[1] / p[2];
          const Rgb* c = nullptr;
          if (std::abs(x) < 1 && std::abs(y) < 1)
            c = (x * y < 0) ? &spec.red : &spec.green;
          else if (std::abs(x) < e && std::abs(y) < e)
            c = &spec.board;
          if (c) {
            acc[0] += c->b;
            acc[1] += c->g;
            acc[2] += c->r;
            ++inside;
          } else {
            acc[0] += dst[0];
            acc[1] += dst[1];
            acc[2] += dst[2];
          }
        }
      if (inside == 0) continue;
      for (int ch = 0; ch < 3; ++ch) dst[ch] = cv::saturate_cast<std::uint8_t>(acc[ch] / (S * S));
    }
  }
}

// Smooth greyish-brown floor with a fine grain: low-frequency value noise plus pixel noise.
inline cv::Mat floor_texture(int width, int height, std::uint64_t seed) {
  cv::RNG rng(seed);
  cv::Mat coarse(std::max(2, height / 40), std::max(2, width / 40), CV_32FC3);
  for (int y = 0; y < coarse.rows; ++y)
    for (int x = 0; x < coarse.cols; ++x) {
      const float l = static_cast<float>(rng.uniform(95.0, 150.0));
      coarse.at<cv::Vec3f>(y, x) = {l * 0.92f, l * 0.98f, l * 1.05f};  // B, G, R: warm grey
    }
  cv::Mat big;
  cv::resize(coarse, big, cv::Size(width, height), 0, 0, cv::INTER_CUBIC);
  cv::Mat grain(height, width, CV_32FC3);
  rng.fill(grain, cv::RNG::NORMAL, 0.0, 5.0);
  big += grain;
  cv::Mat out;
  big.convertTo(out, CV_8UC3);
  return out;
}

// A filled, anti-aliased convex quadrilateral (rotated rectangle) of one colour.
inline void draw_patch(cv::Mat& img, cv::Point2d centre, cv::Size2d size, double rot_deg,
                       const Rgb& colour) {
  cv::Point2f pts[4];
  cv::RotatedRect(cv::Point2f(static_cast<float>(centre.x), static_cast<float>(centre.y)),
                  cv::Size2f(static_cast<float>(size.width), static_cast<float>(size.height)),
                  static_cast<float>(rot_deg))
      .points(pts);
  std::vector<cv::Point> p;
  for (const auto& q : pts)
    p.emplace_back(static_cast<int>(std::lround(q.x * 16)), static_cast<int>(std::lround(q.y * 16)));
  const cv::Vec3b c = to_bgr(colour);
  cv::fillConvexPoly(img, p, cv::Scalar(c[0], c[1], c[2]), cv::LINE_AA, 4);
}

// Image degradations. Gains and offsets are per channel in R, G, B.
inline cv::Mat colour_cast(const cv::Mat& img, Rgb gain, double offset = 0) {
  cv::Mat f;
  img.convertTo(f, CV_32FC3);
  cv::multiply(f, cv::Scalar(gain.b, gain.g, gain.r), f);
  f += cv::Scalar::all(offset);
  cv::Mat out;
  f.convertTo(out, CV_8UC3);
  return out;
}
inline cv::Mat add_noise(const cv::Mat& img, double sigma, std::uint64_t seed) {
  cv::Mat f, n(img.size(), CV_32FC3);
  img.convertTo(f, CV_32FC3);
  cv::RNG rng(seed);
  rng.fill(n, cv::RNG::NORMAL, 0.0, sigma);
  f += n;
  cv::Mat out;
  f.convertTo(out, CV_8UC3);
  return out;
}
inline cv::Mat blur(const cv::Mat& img, double sigma) {
  cv::Mat out;
  cv::GaussianBlur(img, out, cv::Size(0, 0), sigma);
  return out;
}
inline cv::Mat jpeg(const cv::Mat& img, int quality) {
  std::vector<std::uint8_t> buf;
  cv::imencode(".jpg", img, buf, {cv::IMWRITE_JPEG_QUALITY, quality});
  return cv::imdecode(buf, cv::IMREAD_COLOR);
}

// Plain grey background (for accuracy grids, where texture would only add noise).
inline cv::Mat grey_image(int width, int height, int level = 120) {
  return cv::Mat(height, width, CV_8UC3, cv::Scalar(level, level + 2, level + 4));
}

// The bundled sample frame tests/data/sample.png: 640 x 480, textured floor, the identifier
// at an angle under mild perspective, a red and a green distractor, light noise and blur.
struct SampleFrame {
  cv::Mat image;
  cv::Point2d centre;  // true identifier centre, px
};
inline SampleFrame make_sample_frame() {
  cv::Mat img = floor_texture(640, 480, 20261212);
  draw_patch(img, {140, 330}, {46, 38}, 15, Rgb{185, 40, 38});   // red box
  draw_patch(img, {505, 120}, {34, 52}, -20, Rgb{45, 140, 60});  // green box
  CheckerSpec spec;
  spec.H = checker_homography(352.37, 236.81, 14.0, 12.0, 0.06, -0.04);
  draw_checker(img, spec);
  SampleFrame f;
  f.image = add_noise(blur(img, 0.7), 2.0, 7);
  f.centre = checker_centre(spec.H);
  return f;
}

}  // namespace lfsim::test
