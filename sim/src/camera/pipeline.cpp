#include "camera/pipeline.hpp"

#include "camera/noise.hpp"
#include "camera/row_pool.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <stdexcept>

// The per-row loops are written to auto-vectorise; on x86-64 GCC also builds AVX-512
// (x86-64-v4) and AVX2 copies of each and picks one at load time. Results are
// bit-identical whichever runs: no FMA contraction (-ffp-contract=off on this file, see
// sim/CMakeLists.txt) and no reassociation, so each element sees the same IEEE operations.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(LFSIM_NO_VECTOR_CLONES)
#define LFSIM_VECTOR_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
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

// acc[i] (+)= ((w0 p0[i] + w1 p1[i]) + (w2 p2[i] + w3 p3[i])) for i in [0, n): four
// weighted source rows per call (`=` on a row's first call, so acc needs no clearing);
// four terms per pass over acc cut its load/store traffic.
LFSIM_VECTOR_CLONES void accumulate4(float* __restrict acc, bool first, const float* __restrict p0,
                                     const float* __restrict p1, const float* __restrict p2,
                                     const float* __restrict p3, float w0, float w1, float w2, float w3, int n) {
  if (first) {
    for (int i = 0; i < n; ++i) acc[i] = ((0.0f + w0 * p0[i]) + w1 * p1[i]) + (w2 * p2[i] + w3 * p3[i]);
  } else {
    for (int i = 0; i < n; ++i) acc[i] += ((0.0f + w0 * p0[i]) + w1 * p1[i]) + (w2 * p2[i] + w3 * p3[i]);
  }
}

// One weighted source sample of the blur, relative to the output pixel.
struct BlurOffset {
  int row, col;
  float weight;
};

// The blur path as weighted (row, col) offsets; empty when the path is shorter than 1 px.
// Taps at integer steps k along the major axis; tap k covers [k - 1/2, k + 1/2] of the
// box [-len/2, len/2], so its weight is the overlap over len; each tap is two samples,
// the linear interpolation across the minor axis.
std::vector<BlurOffset> blur_offsets(double du_px, double dv_px) {
  std::vector<BlurOffset> offsets;
  const double len = std::max(std::abs(du_px), std::abs(dv_px));
  if (len < 1.0) return offsets;
  const bool major_x = std::abs(du_px) >= std::abs(dv_px);
  const double minor_per_step = major_x ? dv_px / du_px : du_px / dv_px;
  const int K = static_cast<int>(std::floor(len / 2 + 0.5));
  for (int k = -K; k <= K; ++k) {
    const double w = (std::min(k + 0.5, len / 2) - std::max(k - 0.5, -len / 2)) / len;
    if (w <= 0) continue;
    const double m = k * minor_per_step;
    const double m0 = std::floor(m);
    const double f = m - m0;
    const float wt[2] = {static_cast<float>(w * (1 - f)), static_cast<float>(w * f)};
    for (int j = 0; j < 2; ++j) {
      if (wt[j] == 0.0f) continue;
      const int minor = static_cast<int>(m0) + j;
      offsets.push_back(major_x ? BlurOffset{minor, k, wt[j]} : BlurOffset{k, minor, wt[j]});
    }
  }
  return offsets;
}

// One blur term of a 3-channel row: a source row, a column offset and a weight.
struct Term {
  const float* row;
  int col;
  float weight;
};

// acc (+)= the 4 terms over one row of 3-channel floats, the source column clamped to
// the image (replicated border).
void accumulate_terms(float* acc, bool first, const Term* t, int width) {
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
  const int i0 = 3 * lo;
  accumulate4(acc + i0, first, t[0].row + 3 * t[0].col + i0, t[1].row + 3 * t[1].col + i0,
              t[2].row + 3 * t[2].col + i0, t[3].row + 3 * t[3].col + i0, t[0].weight, t[1].weight, t[2].weight,
              t[3].weight, 3 * (hi - lo));
  for (int x = hi; x < width; ++x) clamped(x);
}

}  // namespace

cv::Mat motion_blur(const cv::Mat& src, double du_px, double dv_px, int threads) {
  std::vector<BlurOffset> offsets = blur_offsets(du_px, dv_px);
  if (offsets.empty()) return src;
  while (offsets.size() % 4) offsets.push_back({0, 0, 0.0f});
  const int w = src.cols, h = src.rows;
  cv::Mat out(h, w, CV_32FC3);
  for_row_bands(threads, h, [&](int y0, int y1) {
    std::vector<Term> terms(offsets.size());
    for (int y = y0; y < y1; ++y) {
      for (std::size_t i = 0; i < offsets.size(); ++i)
        terms[i] = {src.ptr<float>(std::clamp(y + offsets[i].row, 0, h - 1)), offsets[i].col, offsets[i].weight};
      float* acc = out.ptr<float>(y);
      for (std::size_t i = 0; i < terms.size(); i += 4) accumulate_terms(acc, i == 0, &terms[i], w);
    }
  });
  return out;
}

namespace {

// Motion blur fused with the colour response, on the mosaic. Both are linear, so the
// blur of each site's own filter response, sum_t w_t (M_c . rgb)(x + d_t), equals the
// response M_c . blur(rgb) of the blurred image (the float sums differ only in rounding,
// a few 1e-7 relative); and each site needs one channel, not three, so the blur does a
// third of the work of blurring R, G and B. Rows of the three responses P_c are computed
// once per source row (a ring of the rows the path spans), padded by replicated columns
// so that no term needs clamping, and split into even and odd columns: along an output
// row the sites alternate between two filter colours, and split planes turn each term
// into one contiguous load per site parity.
class MosaicBlur {
 public:
  MosaicBlur(const cv::Mat& rgb, const std::array<float, 9>& m, std::vector<BlurOffset> offsets)
      : rgb_(rgb), m_(m), offsets_(std::move(offsets)), w_(rgb.cols), h_(rgb.rows) {
    int max_col = 0, min_row = 0, max_row = 0;
    for (const BlurOffset& o : offsets_) {
      max_col = std::max(max_col, std::abs(o.col));
      min_row = std::min(min_row, o.row);
      max_row = std::max(max_row, o.row);
    }
    pad_ = max_col + (max_col & 1);  // even, so a padded column keeps the parity of its site
    half_ = (w_ + 1) / 2 + pad_;     // covers column (w-1)/2 + pad of either parity
    slots_ = max_row - min_row + 1;  // distinct source rows one output row can touch
    planes_.assign(static_cast<std::size_t>(slots_) * 6 * static_cast<std::size_t>(half_), 0.0f);
    slot_row_.assign(static_cast<std::size_t>(slots_), -1);
    full_.resize(6 * static_cast<std::size_t>(half_));
    acc_even_.resize(static_cast<std::size_t>(half_));
    acc_odd_.resize(static_cast<std::size_t>(half_));
    while (offsets_.size() % 4) offsets_.push_back({0, 0, 0.0f});
    terms_even_.resize(offsets_.size());
    terms_odd_.resize(offsets_.size());
  }

  // s[x] = sum_t w_t P_c(x)(y + row_t, x + col_t) for the row's sites, c(x) the RGGB
  // colour of site (x, y); rows and columns outside the image replicate the border.
  void row(int y, float* s) {
    // Even rows R G R G, odd rows G B G B: the colours of even and odd sites.
    const int c_even = (y & 1) ? 1 : 0, c_odd = (y & 1) ? 2 : 1;
    for (std::size_t i = 0; i < offsets_.size(); ++i) {
      const BlurOffset& o = offsets_[i];
      const int r = std::clamp(y + o.row, 0, h_ - 1);
      // Site x = 2j + q reads padded column X = 2j + q + pad + col: plane parity X & 1,
      // index X >> 1 (pad + col >= 0 since pad >= |col|).
      const int shift = pad_ + o.col;
      terms_even_[i] = plane(r, c_even, shift & 1) + (shift >> 1);
      terms_odd_[i] = plane(r, c_odd, (shift + 1) & 1) + ((shift + 1) >> 1);
    }
    const int n_even = (w_ + 1) / 2, n_odd = w_ / 2;
    for (std::size_t i = 0; i < offsets_.size(); i += 4) {
      const float w0 = offsets_[i].weight, w1 = offsets_[i + 1].weight, w2 = offsets_[i + 2].weight,
                  w3 = offsets_[i + 3].weight;
      accumulate4(acc_even_.data(), i == 0, terms_even_[i], terms_even_[i + 1], terms_even_[i + 2],
                  terms_even_[i + 3], w0, w1, w2, w3, n_even);
      accumulate4(acc_odd_.data(), i == 0, terms_odd_[i], terms_odd_[i + 1], terms_odd_[i + 2], terms_odd_[i + 3],
                  w0, w1, w2, w3, n_odd);
    }
    interleave(s, acc_even_.data(), acc_odd_.data(), w_);
  }

 private:
  // Split plane (colour c, column parity q) of source row r, computed on first use.
  const float* plane(int r, int c, int q) {
    const int slot = r % slots_;
    float* base = planes_.data() + static_cast<std::size_t>(slot) * 6 * static_cast<std::size_t>(half_);
    if (slot_row_[static_cast<std::size_t>(slot)] != r) {
      compute(r, base);
      slot_row_[static_cast<std::size_t>(slot)] = r;
    }
    return base + static_cast<std::size_t>(2 * c + q) * static_cast<std::size_t>(half_);
  }

  void compute(int r, float* base) {
    const int n = 2 * half_;
    float* full[3];
    for (int c = 0; c < 3; ++c) full[c] = full_.data() + static_cast<std::size_t>(c) * static_cast<std::size_t>(n);
    response_rows(full[0] + pad_, full[1] + pad_, full[2] + pad_, rgb_.ptr<float>(r), m_, w_);
    for (int c = 0; c < 3; ++c) {
      float* f = full[c];
      std::fill(f, f + pad_, f[pad_]);
      std::fill(f + pad_ + w_, f + n, f[pad_ + w_ - 1]);
      split_row(base + static_cast<std::size_t>(2 * c) * static_cast<std::size_t>(half_),
                base + static_cast<std::size_t>(2 * c + 1) * static_cast<std::size_t>(half_), f, half_);
    }
  }

  // The three filter responses M_c . rgb of one row, read once.
  static LFSIM_VECTOR_CLONES void response_rows(float* __restrict pr, float* __restrict pg, float* __restrict pb,
                                                const float* __restrict rgb, const std::array<float, 9>& m, int w) {
    const float m0 = m[0], m1 = m[1], m2 = m[2], m3 = m[3], m4 = m[4], m5 = m[5], m6 = m[6], m7 = m[7], m8 = m[8];
    for (int i = 0; i < w; ++i) {
      const float r = rgb[3 * i], g = rgb[3 * i + 1], b = rgb[3 * i + 2];
      pr[i] = m0 * r + m1 * g + m2 * b;
      pg[i] = m3 * r + m4 * g + m5 * b;
      pb[i] = m6 * r + m7 * g + m8 * b;
    }
  }
  static LFSIM_VECTOR_CLONES void split_row(float* __restrict even, float* __restrict odd, const float* __restrict in,
                                            int n) {
    for (int j = 0; j < n; ++j) {
      even[j] = in[2 * j];
      odd[j] = in[2 * j + 1];
    }
  }
  static LFSIM_VECTOR_CLONES void interleave(float* __restrict s, const float* __restrict even,
                                             const float* __restrict odd, int w) {
    for (int j = 0; j < w / 2; ++j) {
      s[2 * j] = even[j];
      s[2 * j + 1] = odd[j];
    }
    if (w & 1) s[w - 1] = even[w / 2];
  }

  const cv::Mat& rgb_;
  std::array<float, 9> m_;
  std::vector<BlurOffset> offsets_;
  int w_, h_;
  int pad_ = 0, half_ = 0, slots_ = 1;
  std::vector<float> planes_;  // slots x (R even, R odd, G even, G odd, B even, B odd) x half
  std::vector<int> slot_row_;  // the source row each slot holds, -1 for none
  std::vector<float> full_;    // the padded R, G, B response rows before the split
  std::vector<float> acc_even_, acc_odd_;
  std::vector<const float*> terms_even_, terms_odd_;
};

}  // namespace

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

// s[i] = V(i) * s[i]: vignetting after the blur (the lens darkens the blurred image).
LFSIM_VECTOR_CLONES void scale_row(float* __restrict s, const float* __restrict vig, int n) {
  for (int i = 0; i < n; ++i) s[i] = vig[i] * s[i];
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
        if (sig[i] == 0.0f) {  // Poisson(0) is 0: no draw (black background, blocked light)
          s[i] = (0.0f + p.read_noise_e * z[i]) * inv_fw;
          continue;
        }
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

cv::Mat sensor_pass(const cv::Mat& radiance, const cv::Mat& vignette, const SensorParams& p, RawStats& stats,
                    int threads) {
  const int w = radiance.cols, h = radiance.rows;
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
  // Motion blur: on the mosaic, fused with the colour response (MosaicBlur); without a
  // colour filter every channel is sampled, so the RGB image itself is blurred.
  std::vector<BlurOffset> blur = blur_offsets(p.blur_du_px, p.blur_dv_px);
  const cv::Mat rgb =
      !p.bayer && !blur.empty() ? motion_blur(radiance, p.blur_du_px, p.blur_dv_px, threads) : radiance;
  cv::Mat raw = p.bayer ? cv::Mat(h + 2, w + 2, CV_32FC1) : cv::Mat(h, w, CV_32FC3);
  // Per-row sums, added up in row order below: the same double additions in the same
  // order as one loop over the rows, whatever the bands.
  std::vector<std::array<double, 3>> row_sums(static_cast<std::size_t>(h));
  for_row_bands(threads, h, [&](int y0, int y1) {
    std::optional<MosaicBlur> mosaic_blur;  // each band its own ring of source rows
    if (p.bayer && !blur.empty()) mosaic_blur.emplace(rgb, m, blur);
    std::vector<float> zbuf(static_cast<std::size_t>(n)), sigbuf(static_cast<std::size_t>(n));
    std::vector<std::uint32_t> hbuf(static_cast<std::size_t>(n));
    for (int y = y0; y < y1; ++y) {
      const float* in = rgb.ptr<float>(y);
      const float* vig = vignette.ptr<float>(y);
      float* out = p.bayer ? raw.ptr<float>(y + 1) + 1 : raw.ptr<float>(y);
      const auto& c = coef[y & 1];
      if (mosaic_blur) {
        mosaic_blur->row(y, out);
        scale_row(out, vig, w);
      } else if (p.bayer) {
        row_signal(out, in, vig, c[0].data(), c[1].data(), c[2].data(), w);
      } else {
        row_signal3(out, in, vig, m, w);
      }
      const std::uint32_t first = static_cast<std::uint32_t>(y) * static_cast<std::uint32_t>(n);
      row_sensor(out, sigbuf.data(), zbuf.data(), hbuf.data(), n, first, row_params);
      std::array<double, 3>& sum = row_sums[static_cast<std::size_t>(y)];
      if (p.bayer) {
        // sum[0]: the row's even sites, sum[1]: its odd sites.
        sum[0] = strided_sum(out, w);
        sum[1] = strided_sum(out + 1, w - 1);
      } else {
        double s3[3] = {0, 0, 0};
        for (int x = 0; x < w; ++x)
          for (int k = 0; k < 3; ++k) s3[k] += out[3 * x + k];
        sum = {s3[0], s3[1], s3[2]};
      }
    }
  });
  for (int y = 0; y < h; ++y) {
    const std::array<double, 3>& sum = row_sums[static_cast<std::size_t>(y)];
    if (p.bayer) {
      const int c0 = (y & 1) ? 1 : 0, c1 = (y & 1) ? 2 : 1;
      stats.sum[static_cast<std::size_t>(c0)] += sum[0];
      stats.sum[static_cast<std::size_t>(c1)] += sum[1];
      stats.count[static_cast<std::size_t>(c0)] += (w + 1) / 2;
      stats.count[static_cast<std::size_t>(c1)] += w / 2;
    } else {
      for (std::size_t k = 0; k < 3; ++k) {
        stats.sum[k] += sum[k];
        stats.count[k] += w;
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
  // One loop over site pairs (x, x + 1), so that each plane gets contiguous stores (two
  // loops of stride 2 would leave every other element of each store to the other loop).
  // Even rows pair (R, G) sites, odd rows (G, B): the pair starts at the row's
  // non-green site in even rows and at its green site in odd rows.
  const auto rb_site = [&](int x) {
    same[x] = c[x];
    g[x] = 0.25f * (up[x] + dn[x] + c[x - 1] + c[x + 1]);
    other[x] = 0.25f * (up[x - 1] + up[x + 1] + dn[x - 1] + dn[x + 1]);
  };
  const auto g_site = [&](int x) {
    g[x] = c[x];
    same[x] = 0.5f * (c[x - 1] + c[x + 1]);
    other[x] = 0.5f * (up[x] + dn[x]);
  };
  if (!odd_row) {
    for (int x = 0; x + 1 < w; x += 2) {
      rb_site(x);
      g_site(x + 1);
    }
    if (w & 1) rb_site(w - 1);
  } else {
    for (int x = 0; x + 1 < w; x += 2) {
      g_site(x);
      rb_site(x + 1);
    }
    if (w & 1) g_site(w - 1);
  }
}

// rgb' = A rgb, then tone-table indices round(clamp(v, 0, 1) * kToneSize), one plane per
// channel (planar stores keep the loop free of interleaving shuffles; the scalar table
// lookup interleaves for free). `stride` is the distance between consecutive pixels in r/g/b.
template <int stride>
LFSIM_VECTOR_CLONES void colour_row(const float* __restrict r, const float* __restrict g, const float* __restrict b,
                                    int w, const std::array<float, 9>& a, std::uint16_t* __restrict ir,
                                    std::uint16_t* __restrict ig, std::uint16_t* __restrict ib) {
  const float n = static_cast<float>(kToneSize);
  const float a0 = a[0], a1 = a[1], a2 = a[2], a3 = a[3], a4 = a[4], a5 = a[5], a6 = a[6], a7 = a[7], a8 = a[8];
  for (int x = 0; x < w; ++x) {
    const float rv = r[stride * x], gv = g[stride * x], bv = b[stride * x];
    const float ro = a0 * rv + a1 * gv + a2 * bv;
    const float go = a3 * rv + a4 * gv + a5 * bv;
    const float bo = a6 * rv + a7 * gv + a8 * bv;
    ir[x] = static_cast<std::uint16_t>(static_cast<int>(unit(ro) * n + 0.5f));
    ig[x] = static_cast<std::uint16_t>(static_cast<int>(unit(go) * n + 0.5f));
    ib[x] = static_cast<std::uint16_t>(static_cast<int>(unit(bo) * n + 0.5f));
  }
}

// 8-bit B, G, R from the planar indices. Byte lookups do not vectorise (no byte gather);
// the loop is one load of each index, one table load and one store per channel.
void tone_row(const std::uint16_t* __restrict ir, const std::uint16_t* __restrict ig,
              const std::uint16_t* __restrict ib, int w, const std::uint8_t* __restrict lut,
              std::uint8_t* __restrict out) {
  for (int x = 0; x < w; ++x) {
    out[3 * x + 0] = lut[ib[x]];
    out[3 * x + 1] = lut[ig[x]];
    out[3 * x + 2] = lut[ir[x]];
  }
}

}  // namespace

cv::Mat isp_pass(const cv::Mat& raw, bool bayer, int width, int height, const std::array<float, 9>& colour,
                 const std::vector<std::uint8_t>& tone, int threads) {
  cv::Mat out(height, width, CV_8UC3);
  for_row_bands(threads, height, [&](int y0, int y1) {
    std::vector<float> planes(3 * static_cast<std::size_t>(width));
    float* r = planes.data();
    float* g = r + width;
    float* b = g + width;
    std::vector<std::uint16_t> idx(3 * static_cast<std::size_t>(width));
    std::uint16_t* ir = idx.data();
    std::uint16_t* ig = ir + width;
    std::uint16_t* ib = ig + width;
    for (int y = y0; y < y1; ++y) {
      if (bayer) {
        demosaic_row(raw.ptr<float>(y + 1) + 1, raw.cols, (y & 1) != 0, width, r, g, b);
        colour_row<1>(r, g, b, width, colour, ir, ig, ib);
      } else {
        const float* in = raw.ptr<float>(y);
        colour_row<3>(in, in + 1, in + 2, width, colour, ir, ig, ib);
      }
      tone_row(ir, ig, ib, width, tone.data(), out.ptr<std::uint8_t>(y));
    }
  });
  return out;
}

}  // namespace lfsim::sim::camera_detail
