#include "camera/pipeline.hpp"

#include "camera/noise.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace lfsim::sim::camera_detail {

cv::Mat vignetting_map(const VignettingStage& v, int width, int height) {
  cv::Mat map(height, width, CV_32FC1, cv::Scalar(1.0));
  if (!v.enabled) return map;
  // Distances from the optical centre, taken as the image centre ((w-1)/2, (h-1)/2).
  const double cx = 0.5 * (width - 1), cy = 0.5 * (height - 1);
  const double f = v.focal_px > 0 ? v.focal_px : width / (2.0 * std::tan(std::numbers::pi / 6));
  const double inv_f2 = 1.0 / (f * f);
  const double inv_hd2 = 1.0 / (cx * cx + cy * cy);
  const bool cos4 = v.model == "cos4";
  for (int y = 0; y < height; ++y) {
    float* row = map.ptr<float>(y);
    const double dy2 = (y - cy) * (y - cy);
    for (int x = 0; x < width; ++x) {
      const double r2 = (x - cx) * (x - cx) + dy2;
      double val = 0.0;
      if (cos4) {
        // cos(theta) = f / sqrt(f^2 + r^2), so cos^4 = 1 / (1 + r^2/f^2)^2.
        const double q = 1.0 + r2 * inv_f2;
        val = 1.0 / (q * q);
      } else {
        const double rn2 = r2 * inv_hd2;
        val = std::clamp(1.0 + rn2 * (v.poly[0] + rn2 * (v.poly[1] + rn2 * v.poly[2])), 0.0, 1.0);
      }
      row[x] = static_cast<float>(val);
    }
  }
  return map;
}

namespace {

// acc[i] += wa * a[i + ca] + wb * b[i + cb] over one row of 3-channel floats, with the
// source column clamped to the image (replicated border).
void accumulate_tap(float* acc, const float* a, const float* b, int width, int ca, int cb, float wa, float wb) {
  // Columns x with both x + ca and x + cb inside [0, width) need no clamping.
  const int lo = std::clamp(std::max(-ca, -cb), 0, width);
  const int hi = std::clamp(std::min(width - ca, width - cb), lo, width);
  auto clamped = [&](int x) {
    const int xa = std::clamp(x + ca, 0, width - 1), xb = std::clamp(x + cb, 0, width - 1);
    for (int c = 0; c < 3; ++c) acc[3 * x + c] += wa * a[3 * xa + c] + wb * b[3 * xb + c];
  };
  for (int x = 0; x < lo; ++x) clamped(x);
  const float* pa = a + 3 * ca;
  const float* pb = b + 3 * cb;
  for (int i = 3 * lo; i < 3 * hi; ++i) acc[i] += wa * pa[i] + wb * pb[i];
  for (int x = hi; x < width; ++x) clamped(x);
}

}  // namespace

cv::Mat motion_blur(const cv::Mat& src, double du_px, double dv_px) {
  const double len = std::max(std::abs(du_px), std::abs(dv_px));
  if (len < 1.0) return src;
  const bool major_x = std::abs(du_px) >= std::abs(dv_px);
  const double minor_per_step = major_x ? dv_px / du_px : du_px / dv_px;
  // Taps at integer steps k along the major axis; tap k covers [k - 1/2, k + 1/2] of the
  // box [-len/2, len/2], so its weight is the overlap over len.
  const int K = static_cast<int>(std::floor(len / 2 + 0.5));
  struct Tap {
    int major;
    int minor0;
    float w0, w1;  // weights of minor offsets minor0 and minor0 + 1
  };
  std::vector<Tap> taps;
  for (int k = -K; k <= K; ++k) {
    const double w = (std::min(k + 0.5, len / 2) - std::max(k - 0.5, -len / 2)) / len;
    if (w <= 0) continue;
    const double m = k * minor_per_step;
    const double m0 = std::floor(m);
    const double f = m - m0;
    taps.push_back({k, static_cast<int>(m0), static_cast<float>(w * (1 - f)), static_cast<float>(w * f)});
  }
  const int w = src.cols, h = src.rows;
  cv::Mat out(h, w, CV_32FC3, cv::Scalar::all(0));
  for (int y = 0; y < h; ++y) {
    float* acc = out.ptr<float>(y);
    for (const Tap& t : taps) {
      if (major_x) {
        const float* a = src.ptr<float>(std::clamp(y + t.minor0, 0, h - 1));
        const float* b = src.ptr<float>(std::clamp(y + t.minor0 + 1, 0, h - 1));
        accumulate_tap(acc, a, b, w, t.major, t.major, t.w0, t.w1);
      } else {
        const float* a = src.ptr<float>(std::clamp(y + t.major, 0, h - 1));
        accumulate_tap(acc, a, a, w, t.minor0, t.minor0 + 1, t.w0, t.w1);
      }
    }
  }
  return out;
}

namespace {

// One sensor sample: `s` is the exposed signal (fraction of full well) before noise.
struct SampleOp {
  const GaussianTable& gauss;
  bool noise, saturate, adc;
  float full_well, inv_full_well, read_var, read_sd, gain, levels, inv_levels;
  std::uint64_t key;

  float operator()(float s, std::uint64_t index) const {
    s = std::max(s, 0.0f);
    if (noise) {
      const std::uint64_t h = counter_hash(key, index);
      const float z = gauss(static_cast<std::uint32_t>(h));
      const float lambda = s * full_well;
      float e = 0.0f;
      if (lambda >= static_cast<float>(kPoissonExactBelow)) {
        // Shot and read noise are independent Gaussians here: one draw with the summed
        // variance has the same distribution as two.
        e = lambda + std::sqrt(lambda + read_var) * z;
      } else {
        e = static_cast<float>(poisson_inversion(lambda, static_cast<std::uint32_t>(h >> 32))) + read_sd * z;
      }
      s = e * inv_full_well;
    }
    if (saturate) s = std::min(s, 1.0f);
    s *= gain;
    if (adc) s = std::nearbyint(std::clamp(s, 0.0f, 1.0f) * levels) * inv_levels;
    return s;
  }
};

void mirror_border(cv::Mat& padded) {
  // Reflect-101 (index -1 -> 1): period-2 colour filter sites keep their colour.
  const int H = padded.rows, W = padded.cols;
  for (int y = 1; y < H - 1; ++y) {
    float* r = padded.ptr<float>(y);
    r[0] = r[2];
    r[W - 1] = r[W - 3];
  }
  std::copy_n(padded.ptr<float>(2), W, padded.ptr<float>(0));
  std::copy_n(padded.ptr<float>(H - 3), W, padded.ptr<float>(H - 1));
}

}  // namespace

cv::Mat sensor_pass(const cv::Mat& rgb, const cv::Mat& vignette, const SensorParams& p, RawStats& stats) {
  const int w = rgb.cols, h = rgb.rows;
  const float levels = static_cast<float>((1 << p.adc_bits) - 1);
  const SampleOp op{GaussianTable::instance(),
                    p.noise,
                    p.saturate,
                    p.adc,
                    p.full_well_e,
                    1.0f / p.full_well_e,
                    p.read_noise_e * p.read_noise_e,
                    p.read_noise_e,
                    p.gain,
                    levels,
                    1.0f / levels,
                    p.noise_key};
  // Exposure folded into the response: raw_c = exposure * V * (M_c . rgb).
  std::array<float, 9> m = p.response;
  for (float& v : m) v *= p.exposure;
  stats = {};

  if (p.bayer) {
    cv::Mat raw(h + 2, w + 2, CV_32FC1);
    for (int y = 0; y < h; ++y) {
      const float* in = rgb.ptr<float>(y);
      const float* vig = vignette.ptr<float>(y);
      float* out = raw.ptr<float>(y + 1) + 1;
      // RGGB: even rows R G R G..., odd rows G B G B...
      const int c0 = (y & 1) ? 1 : 0, c1 = (y & 1) ? 2 : 1;
      const float* m0 = &m[static_cast<std::size_t>(3 * c0)];
      const float* m1 = &m[static_cast<std::size_t>(3 * c1)];
      double sum0 = 0, sum1 = 0;
      const std::uint64_t base = static_cast<std::uint64_t>(y) * static_cast<std::uint64_t>(w);
      int x = 0;
      for (; x + 1 < w; x += 2) {
        const float* a = in + 3 * x;
        const float s0 = vig[x] * (m0[0] * a[0] + m0[1] * a[1] + m0[2] * a[2]);
        const float s1 = vig[x + 1] * (m1[0] * a[3] + m1[1] * a[4] + m1[2] * a[5]);
        out[x] = op(s0, base + static_cast<std::uint64_t>(x));
        out[x + 1] = op(s1, base + static_cast<std::uint64_t>(x + 1));
        sum0 += out[x];
        sum1 += out[x + 1];
      }
      if (x < w) {
        const float* a = in + 3 * x;
        out[x] = op(vig[x] * (m0[0] * a[0] + m0[1] * a[1] + m0[2] * a[2]), base + static_cast<std::uint64_t>(x));
        sum0 += out[x];
      }
      stats.sum[static_cast<std::size_t>(c0)] += sum0;
      stats.sum[static_cast<std::size_t>(c1)] += sum1;
      stats.count[static_cast<std::size_t>(c0)] += (w + 1) / 2;
      stats.count[static_cast<std::size_t>(c1)] += w / 2;
    }
    mirror_border(raw);
    return raw;
  }

  cv::Mat raw(h, w, CV_32FC3);
  for (int y = 0; y < h; ++y) {
    const float* in = rgb.ptr<float>(y);
    const float* vig = vignette.ptr<float>(y);
    float* out = raw.ptr<float>(y);
    const std::uint64_t base = 3 * static_cast<std::uint64_t>(y) * static_cast<std::uint64_t>(w);
    for (int x = 0; x < w; ++x) {
      const float* a = in + 3 * x;
      for (int c = 0; c < 3; ++c) {
        const float* mc = &m[static_cast<std::size_t>(3 * c)];
        const float v = op(vig[x] * (mc[0] * a[0] + mc[1] * a[1] + mc[2] * a[2]),
                           base + static_cast<std::uint64_t>(3 * x + c));
        out[3 * x + c] = v;
        stats.sum[static_cast<std::size_t>(c)] += v;
      }
    }
  }
  for (auto& c : stats.count) c = static_cast<double>(w) * h;
  return raw;
}

std::vector<std::uint8_t> tone_table(const ToneStage& t) {
  std::vector<std::uint8_t> lut(kToneSize + 1);
  for (int i = 0; i <= kToneSize; ++i) {
    const double v = static_cast<double>(i) / kToneSize;
    double e = v;
    if (t.enabled) {
      if (t.curve == "srgb") {
        // IEC 61966-2-1 encoding.
        e = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
      } else {
        e = std::pow(v, 1.0 / t.gamma);
      }
    }
    lut[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(std::lround(std::clamp(e, 0.0, 1.0) * 255.0));
  }
  return lut;
}

namespace {

struct ColourOut {
  const std::array<float, 9>& a;
  const std::uint8_t* lut;

  static int index(float v) {
    return static_cast<int>(std::clamp(v, 0.0f, 1.0f) * static_cast<float>(kToneSize) + 0.5f);
  }
  // Writes B, G, R.
  void operator()(float r, float g, float b, std::uint8_t* out) const {
    out[2] = lut[index(a[0] * r + a[1] * g + a[2] * b)];
    out[1] = lut[index(a[3] * r + a[4] * g + a[5] * b)];
    out[0] = lut[index(a[6] * r + a[7] * g + a[8] * b)];
  }
};

}  // namespace

cv::Mat isp_pass(const cv::Mat& raw, bool bayer, int width, int height, const std::array<float, 9>& colour,
                 const std::vector<std::uint8_t>& tone) {
  cv::Mat out(height, width, CV_8UC3);
  const ColourOut put{colour, tone.data()};
  if (!bayer) {
    for (int y = 0; y < height; ++y) {
      const float* in = raw.ptr<float>(y);
      std::uint8_t* o = out.ptr<std::uint8_t>(y);
      for (int x = 0; x < width; ++x) put(in[3 * x], in[3 * x + 1], in[3 * x + 2], o + 3 * x);
    }
    return out;
  }
  // Bilinear demosaic of RGGB: at each site the missing colours are the mean of the
  // nearest samples of that colour (4-neighbours for G at R/B sites, diagonals for B at
  // R and R at B, the two along the row or column at G sites).
  const std::ptrdiff_t W = raw.cols;
  for (int y = 0; y < height; ++y) {
    const float* c = raw.ptr<float>(y + 1) + 1;
    std::uint8_t* o = out.ptr<std::uint8_t>(y);
    const bool odd_row = y & 1;
    for (int x = 0; x < width; ++x) {
      const float* p = c + x;
      const float cross = 0.25f * (p[-W] + p[W] + p[-1] + p[1]);
      const float diag = 0.25f * (p[-W - 1] + p[-W + 1] + p[W - 1] + p[W + 1]);
      const float horiz = 0.5f * (p[-1] + p[1]);
      const float vert = 0.5f * (p[-W] + p[W]);
      const bool odd_col = x & 1;
      if (!odd_row) {
        if (!odd_col) put(p[0], cross, diag, o + 3 * x);  // R site
        else put(horiz, p[0], vert, o + 3 * x);           // G site, R row
      } else {
        if (!odd_col) put(vert, p[0], horiz, o + 3 * x);  // G site, B row
        else put(diag, cross, p[0], o + 3 * x);           // B site
      }
    }
  }
  return out;
}

}  // namespace lfsim::sim::camera_detail
