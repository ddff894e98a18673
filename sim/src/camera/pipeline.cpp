#include "camera/pipeline.hpp"

#include "camera/noise.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

// The per-row loops are written to auto-vectorise; on x86-64 GCC also builds an AVX2
// copy of each and picks one at load time. Results are bit-identical either way: no
// FMA contraction (ISO C++ mode) and no reassociation, so each element sees the same
// IEEE operations.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(LFSIM_NO_VECTOR_CLONES)
#define LFSIM_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define LFSIM_VECTOR_CLONES
#endif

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

// One weighted source sample of the blur: a row pointer, a column offset and a weight.
struct Term {
  const float* row;
  int col;
  float weight;
};

// acc[i] (+)= sum over the 4 terms of weight * row[i + 3 col] over one row of 3-channel
// floats (`=` on the first call for a row, so the row needs no clearing), with the
// source column clamped to the image (replicated border). Four terms per call cut the
// traffic on acc.
LFSIM_VECTOR_CLONES void accumulate_terms(float* __restrict acc, bool first, const Term* t, int width) {
  // Columns x with every x + col inside [0, width) need no clamping.
  int lo = 0, hi = width;
  for (int k = 0; k < 4; ++k) {
    lo = std::max(lo, -t[k].col);
    hi = std::min(hi, width - t[k].col);
  }
  lo = std::clamp(lo, 0, width);
  hi = std::clamp(hi, lo, width);
  auto clamped = [&](int x) {
    for (int c = 0; c < 3; ++c) {
      float v = 0.0f;
      for (int k = 0; k < 4; ++k) v += t[k].weight * t[k].row[3 * std::clamp(x + t[k].col, 0, width - 1) + c];
      acc[3 * x + c] = first ? v : acc[3 * x + c] + v;
    }
  };
  for (int x = 0; x < lo; ++x) clamped(x);
  const float* __restrict p0 = t[0].row + 3 * t[0].col;
  const float* __restrict p1 = t[1].row + 3 * t[1].col;
  const float* __restrict p2 = t[2].row + 3 * t[2].col;
  const float* __restrict p3 = t[3].row + 3 * t[3].col;
  const float w0 = t[0].weight, w1 = t[1].weight, w2 = t[2].weight, w3 = t[3].weight;
  if (first) {
    for (int i = 3 * lo; i < 3 * hi; ++i) acc[i] = ((0.0f + w0 * p0[i]) + w1 * p1[i]) + (w2 * p2[i] + w3 * p3[i]);
  } else {
    for (int i = 3 * lo; i < 3 * hi; ++i) acc[i] += ((0.0f + w0 * p0[i]) + w1 * p1[i]) + (w2 * p2[i] + w3 * p3[i]);
  }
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
  // Each tap is two weighted source samples (the minor-axis interpolation): as terms,
  // a row offset, a column offset and a weight.
  struct Offset {
    int row, col;
    float weight;
  };
  std::vector<Offset> offsets;
  for (const Tap& t : taps)
    for (int j = 0; j < 2; ++j) {
      const float wt = j == 0 ? t.w0 : t.w1;
      if (wt == 0.0f) continue;
      if (major_x) offsets.push_back({t.minor0 + j, t.major, wt});
      else offsets.push_back({t.major, t.minor0 + j, wt});
    }
  while (offsets.size() % 4) offsets.push_back({0, 0, 0.0f});
  cv::Mat out(h, w, CV_32FC3);
  std::vector<Term> terms(offsets.size());
  for (int y = 0; y < h; ++y) {
    for (std::size_t i = 0; i < offsets.size(); ++i)
      terms[i] = {src.ptr<float>(std::clamp(y + offsets[i].row, 0, h - 1)), offsets[i].col, offsets[i].weight};
    float* acc = out.ptr<float>(y);
    for (std::size_t i = 0; i < terms.size(); i += 4) accumulate_terms(acc, i == 0, &terms[i], w);
  }
  return out;
}

namespace {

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

// Branch-free clamp to [0, 1] (std::clamp's references keep GCC from vectorising).
inline float unit(float v) {
  v = v < 0.0f ? 0.0f : v;
  return v > 1.0f ? 1.0f : v;
}

struct SensorRow {
  const SensorParams& p;
  const float* edges;  // Gaussian table
  StreamKey key, poisson_key;
  float levels, inv_levels;
};

// Exposed signal s[i] = V(i) * (coef_i . rgb_i) for n samples; the coefficient rows
// cr/cg/cb hold the colour response of each sample's filter, pre-scaled by exposure.
LFSIM_VECTOR_CLONES void row_signal(float* s, const float* rgb, const float* vig, const float* cr,
                                    const float* cg, const float* cb, int n) {
  for (int i = 0; i < n; ++i) s[i] = vig[i] * (cr[i] * rgb[3 * i] + cg[i] * rgb[3 * i + 1] + cb[i] * rgb[3 * i + 2]);
}

// Without a colour filter array: three samples per pixel, s[3i + c] = V(i) (M_c . rgb_i).
LFSIM_VECTOR_CLONES void row_signal3(float* __restrict s, const float* __restrict rgb, const float* __restrict vig,
                                     const std::array<float, 9>& m, int w) {
  for (int i = 0; i < w; ++i) {
    const float r = rgb[3 * i], g = rgb[3 * i + 1], b = rgb[3 * i + 2];
    s[3 * i + 0] = vig[i] * (m[0] * r + m[1] * g + m[2] * b);
    s[3 * i + 1] = vig[i] * (m[3] * r + m[4] * g + m[5] * b);
    s[3 * i + 2] = vig[i] * (m[6] * r + m[7] * g + m[8] * b);
  }
}

// Shot + read noise, saturation, gain and ADC on n samples of signal s (fraction of
// full well), in place; `first` is the index of s[0] in the frame (the RNG counter).
LFSIM_VECTOR_CLONES void row_sensor(float* s, float* sig, float* z, std::uint32_t* h, int n, std::uint32_t first,
                                    const SensorRow& r) {
  const SensorParams& p = r.p;
  for (int i = 0; i < n; ++i) s[i] = s[i] < 0.0f ? 0.0f : s[i];
  if (p.noise) {
    const float fw = p.full_well_e, inv_fw = 1.0f / p.full_well_e, rv = p.read_noise_e * p.read_noise_e;
    const float small = static_cast<float>(kPoissonExactBelow);
    for (int i = 0; i < n; ++i) h[i] = counter_hash(r.key, first + static_cast<std::uint32_t>(i));
    for (int i = 0; i < n; ++i) z[i] = gaussian(r.edges, h[i]);
    // Large means: Poisson ~ N(lambda, lambda); with the independent read noise, one
    // Gaussian of variance lambda + sigma_r^2 has the same distribution as the two.
    int n_small = 0;
    for (int i = 0; i < n; ++i) {
      const float lambda = s[i] * fw;
      sig[i] = lambda;
      n_small += lambda < small ? 1 : 0;
      s[i] = (lambda + std::sqrt(lambda + rv) * z[i]) * inv_fw;
    }
    // Small means (deep shadow): exact Poisson by inversion plus the read noise.
    if (n_small > 0) {
      for (int i = 0; i < n; ++i) {
        if (sig[i] >= small) continue;
        const std::uint32_t u = counter_hash(r.poisson_key, first + static_cast<std::uint32_t>(i));
        const float electrons = static_cast<float>(poisson_inversion(sig[i], u));
        s[i] = (electrons + p.read_noise_e * z[i]) * inv_fw;
      }
    }
  }
  if (p.saturate)
    for (int i = 0; i < n; ++i) s[i] = s[i] > 1.0f ? 1.0f : s[i];
  const float g = p.gain;
  for (int i = 0; i < n; ++i) s[i] *= g;
  if (p.adc) {
    const float lv = r.levels, inv = r.inv_levels;
    for (int i = 0; i < n; ++i) {
      // v >= 0 after the clamp, so truncating v + 0.5 rounds to nearest.
      const float v = unit(s[i]) * lv + 0.5f;
      s[i] = static_cast<float>(static_cast<int>(v)) * inv;
    }
  }
}

// Sum of every other element starting at p[0], with independent partial sums (one
// accumulator would serialise on the add latency).
double strided_sum(const float* p, int n) {
  double a[4] = {0, 0, 0, 0};
  int i = 0;
  for (; i + 6 < n; i += 8) {
    a[0] += p[i];
    a[1] += p[i + 2];
    a[2] += p[i + 4];
    a[3] += p[i + 6];
  }
  for (; i < n; i += 2) a[0] += p[i];
  return (a[0] + a[1]) + (a[2] + a[3]);
}

}  // namespace

cv::Mat sensor_pass(const cv::Mat& rgb, const cv::Mat& vignette, const SensorParams& p, RawStats& stats) {
  const int w = rgb.cols, h = rgb.rows;
  const float levels = static_cast<float>((1 << p.adc_bits) - 1);
  const SensorRow row_params{p, GaussianTable::instance().edges(), p.noise_key, p.poisson_key, levels, 1.0f / levels};
  stats = {};
  // Each sample's filter colour along a row: RGGB on even/odd rows, or R,G,B per pixel
  // without a colour filter array (then a row has 3w samples).
  const int n = p.bayer ? w : 3 * w;
  std::array<float, 9> m = p.response;
  for (float& v : m) v *= p.exposure;
  std::vector<float> coef[2][3];
  for (int parity = 0; parity < 2; ++parity)
    for (int k = 0; k < 3; ++k) {
      coef[parity][k].resize(static_cast<std::size_t>(w));
      for (int i = 0; i < w; ++i) {
        const int colour = parity == 0 ? (i & 1) : 1 + (i & 1);
        coef[parity][k][static_cast<std::size_t>(i)] = m[static_cast<std::size_t>(3 * colour + k)];
      }
    }
  std::vector<float> zbuf(static_cast<std::size_t>(n)), sigbuf(static_cast<std::size_t>(n));
  std::vector<std::uint32_t> hbuf(static_cast<std::size_t>(n));

  cv::Mat raw = p.bayer ? cv::Mat(h + 2, w + 2, CV_32FC1) : cv::Mat(h, w, CV_32FC3);
  for (int y = 0; y < h; ++y) {
    const float* in = rgb.ptr<float>(y);
    const float* vig = vignette.ptr<float>(y);
    float* out = p.bayer ? raw.ptr<float>(y + 1) + 1 : raw.ptr<float>(y);
    const auto& c = coef[y & 1];
    if (p.bayer) {
      row_signal(out, in, vig, c[0].data(), c[1].data(), c[2].data(), w);
    } else {
      row_signal3(out, in, vig, m, w);
    }
    const std::uint32_t first = static_cast<std::uint32_t>(y) * static_cast<std::uint32_t>(n);
    row_sensor(out, sigbuf.data(), zbuf.data(), hbuf.data(), n, first, row_params);
    if (p.bayer) {
      const int c0 = (y & 1) ? 1 : 0, c1 = (y & 1) ? 2 : 1;
      stats.sum[static_cast<std::size_t>(c0)] += strided_sum(out, w);
      stats.sum[static_cast<std::size_t>(c1)] += strided_sum(out + 1, w - 1);
      stats.count[static_cast<std::size_t>(c0)] += (w + 1) / 2;
      stats.count[static_cast<std::size_t>(c1)] += w / 2;
    } else {
      double sum[3] = {0, 0, 0};
      for (int x = 0; x < w; ++x)
        for (int k = 0; k < 3; ++k) sum[k] += out[3 * x + k];
      for (int k = 0; k < 3; ++k) {
        stats.sum[static_cast<std::size_t>(k)] += sum[k];
        stats.count[static_cast<std::size_t>(k)] += w;
      }
    }
  }
  if (p.bayer) mirror_border(raw);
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

// Bilinear demosaic of one RGGB row into planes r, g, b: at each site the missing
// colours are the mean of the nearest samples of that colour (4-neighbours for G at R/B
// sites, diagonals for B at R and R at B, the two along the row or column at G sites).
// `c` points at the row's first sample in the padded mosaic of row stride W.
LFSIM_VECTOR_CLONES void demosaic_row(const float* __restrict c, std::ptrdiff_t W, bool odd_row, int w,
                                      float* __restrict r, float* __restrict g, float* __restrict b) {
  const float* up = c - W;
  const float* dn = c + W;
  // Even rows R G R G: R sites at even x; odd rows G B G B: B sites at odd x.
  float* __restrict same = odd_row ? b : r;   // the row's own non-green colour
  float* __restrict other = odd_row ? r : b;  // the colour of the rows above and below
  const int first_rb = odd_row ? 1 : 0;
  for (int x = first_rb; x < w; x += 2) {
    same[x] = c[x];
    g[x] = 0.25f * (up[x] + dn[x] + c[x - 1] + c[x + 1]);
    other[x] = 0.25f * (up[x - 1] + up[x + 1] + dn[x - 1] + dn[x + 1]);
  }
  for (int x = 1 - first_rb; x < w; x += 2) {
    g[x] = c[x];
    same[x] = 0.5f * (c[x - 1] + c[x + 1]);
    other[x] = 0.5f * (up[x] + dn[x]);
  }
}

// rgb' = A rgb, then tone-table indices round(clamp(v, 0, 1) * kToneSize), written in
// B, G, R order. `stride` is the distance between consecutive pixels in r/g/b.
template <int stride>
LFSIM_VECTOR_CLONES void colour_row(const float* __restrict r, const float* __restrict g, const float* __restrict b,
                                    int w, const std::array<float, 9>& a, std::uint16_t* __restrict idx) {
  const float n = static_cast<float>(kToneSize);
  const float a0 = a[0], a1 = a[1], a2 = a[2], a3 = a[3], a4 = a[4], a5 = a[5], a6 = a[6], a7 = a[7], a8 = a[8];
  for (int x = 0; x < w; ++x) {
    const float rv = r[stride * x], gv = g[stride * x], bv = b[stride * x];
    const float ro = a0 * rv + a1 * gv + a2 * bv;
    const float go = a3 * rv + a4 * gv + a5 * bv;
    const float bo = a6 * rv + a7 * gv + a8 * bv;
    idx[3 * x + 0] = static_cast<std::uint16_t>(static_cast<int>(unit(bo) * n + 0.5f));
    idx[3 * x + 1] = static_cast<std::uint16_t>(static_cast<int>(unit(go) * n + 0.5f));
    idx[3 * x + 2] = static_cast<std::uint16_t>(static_cast<int>(unit(ro) * n + 0.5f));
  }
}

void tone_row(const std::uint16_t* __restrict idx, int n, const std::uint8_t* lut, std::uint8_t* out) {
  for (int i = 0; i < n; ++i) out[i] = lut[idx[i]];
}

}  // namespace

cv::Mat isp_pass(const cv::Mat& raw, bool bayer, int width, int height, const std::array<float, 9>& colour,
                 const std::vector<std::uint8_t>& tone) {
  cv::Mat out(height, width, CV_8UC3);
  std::vector<float> planes(3 * static_cast<std::size_t>(width));
  float* r = planes.data();
  float* g = r + width;
  float* b = g + width;
  std::vector<std::uint16_t> idx(3 * static_cast<std::size_t>(width));
  for (int y = 0; y < height; ++y) {
    if (bayer) {
      demosaic_row(raw.ptr<float>(y + 1) + 1, raw.cols, (y & 1) != 0, width, r, g, b);
      colour_row<1>(r, g, b, width, colour, idx.data());
    } else {
      const float* in = raw.ptr<float>(y);
      colour_row<3>(in, in + 1, in + 2, width, colour, idx.data());
    }
    tone_row(idx.data(), 3 * width, tone.data(), out.ptr<std::uint8_t>(y));
  }
  return out;
}

}  // namespace lfsim::sim::camera_detail
