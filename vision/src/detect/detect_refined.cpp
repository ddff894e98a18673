// Mode `refined`: the paper's P_mark search made multi-scale and colour-cast tolerant,
// followed by a sub-pixel saddle fit and a structural check of the 2x2 checker.
#include "detect_internal.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <vector>

namespace lfsim::vision {

namespace {

// Red-minus-green chroma D on an integer-pixel patch; bilinear samples in between. Luma and
// green, which only some candidates' fits and checks read, are made on first use.
class ChromaPatch {
 public:
  ChromaPatch(const cv::Mat& bgr8, const ChromaClassifier& chroma, const cv::Rect& r,
              bool smoothed)
      : bgr8_(bgr8), rect_(r), smoothed_(smoothed) {
    data_ = fill([&](const std::uint8_t* p) { return chroma.red_minus_green(p); });
  }
  // True when bilinear sampling at image point (u, v) stays inside the patch.
  bool inside(double u, double v) const {
    const double x = u - rect_.x, y = v - rect_.y;
    return x >= 0 && y >= 0 && x <= rect_.width - 1.001 && y <= rect_.height - 1.001;
  }
  float at(double u, double v) const { return sample(data_, u, v); }
  float luma_at(double u, double v) const { return sample(luma(), u, v); }
  // The samples at(us[x], vs[y]) (and luma_at, where `luma` is given) for x < us.size(),
  // y < vs.size(), row-major: the same values, bit for bit, with each column's and row's
  // split into pixel and fraction made once instead of per sample.
  void sample_grid(const std::vector<double>& us, const std::vector<double>& vs, float* chroma, float* luma,
                   float* green) const {
    const std::size_t nx = us.size(), ny = vs.size();
    const float* luma_img = luma ? luma_plane() : nullptr;
    const float* green_img = green ? green_plane() : nullptr;
    split_.resize(nx + ny);
    for (std::size_t x = 0; x < nx; ++x) split_[x] = split(us[x] - rect_.x);
    for (std::size_t y = 0; y < ny; ++y) split_[nx + y] = split(vs[y] - rect_.y);
    for (std::size_t y = 0; y < ny; ++y) {
      const Split& sy = split_[nx + y];
      const std::size_t row = static_cast<std::size_t>(sy.i) * static_cast<std::size_t>(rect_.width);
      for (std::size_t x = 0; x < nx; ++x) {
        const Split& sx = split_[x];
        const std::size_t o = row + static_cast<std::size_t>(sx.i);
        chroma[y * nx + x] = lerp2(&data_[o], sx.f, sy.f);
        if (luma) luma[y * nx + x] = lerp2(&luma_img[o], sx.f, sy.f);
        if (green) green[y * nx + x] = lerp2(&green_img[o], sx.f, sy.f);
      }
    }
  }

 private:
  // A patch coordinate split into its pixel and the fraction towards the next one.
  struct Split {
    int i;
    float f;
  };
  static Split split(double x) {
    const int i = static_cast<int>(x);
    return {i, static_cast<float>(x - i)};
  }
  // Bilinear interpolation between p[0], p[1] and the next row's two.
  float lerp2(const float* p, float fx, float fy) const {
    const float top = p[0] + fx * (p[1] - p[0]);
    const float bot = p[rect_.width] + fx * (p[rect_.width + 1] - p[rect_.width]);
    return top + fy * (bot - top);
  }
  // One channel f(pixel) over the patch, smoothed where the patch is.
  template <class F>
  std::vector<float> fill(F&& f) const {
    std::vector<float> img(static_cast<std::size_t>(rect_.width) * static_cast<std::size_t>(rect_.height));
    for (int y = 0; y < rect_.height; ++y) {
      const std::uint8_t* row = bgr8_.ptr<std::uint8_t>(rect_.y + y) + 3 * rect_.x;
      float* out = &img[static_cast<std::size_t>(y) * static_cast<std::size_t>(rect_.width)];
      for (int x = 0; x < rect_.width; ++x) out[x] = f(row + 3 * x);
    }
    if (smoothed_) smooth(img);
    return img;
  }
  // JPEG's (and most video codecs') luma, Y = 0.299 R + 0.587 G + 0.114 B, of the pixel as
  // stored: the one channel a 4:2:0 codec keeps at full resolution.
  const std::vector<float>& luma() const {
    if (luma_.empty())
      luma_ = fill([](const std::uint8_t* p) { return static_cast<float>(29 * p[0] + 150 * p[1] + 77 * p[2]) * (1.f / 256.f); });
    return luma_;
  }
  const float* luma_plane() const { return luma().data(); }
  // Green of the stored pixel.
  const float* green_plane() const {
    if (green_.empty()) green_ = fill([](const std::uint8_t* p) { return static_cast<float>(p[1]); });
    return green_.data();
  }
  float sample(const std::vector<float>& img, double u, double v) const {
    const Split sx = split(u - rect_.x), sy = split(v - rect_.y);
    return lerp2(&img[static_cast<std::size_t>(sy.i) * static_cast<std::size_t>(rect_.width) +
                      static_cast<std::size_t>(sx.i)],
                 sx.f, sy.f);
  }

  // Binomial [1 4 6 4 1] / 16 (sigma = 1 px), separable, edges clamped. An anti-aliased
  // 8-bit edge is about one pixel wide; bilinear sampling of so narrow a ramp makes the
  // saddle estimate lock towards pixel positions (up to ~0.07 px). Widening the edges
  // first reduces that bias several-fold at no cost in symmetry.
  void smooth(std::vector<float>& img) const {
    const int w = rect_.width, h = rect_.height;
    // Every element is written before it is read: a buffer kept per thread, not cleared.
    thread_local std::vector<float> tmp;
    tmp.resize(img.size());
    auto idx = [w](int x, int y) { return static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x); };
    auto tap = [](float m2, float m1, float c, float p1, float p2) {
      return (m2 + p2 + 4.f * (m1 + p1) + 6.f * c) * (1.f / 16.f);
    };
    for (int y = 0; y < h; ++y) {
      const float* r = &img[idx(0, y)];
      float* o = &tmp[idx(0, y)];
      auto clamped = [&](int x) {
        auto a = [&](int dx) { return r[std::clamp(x + dx, 0, w - 1)]; };
        o[x] = tap(a(-2), a(-1), a(0), a(1), a(2));
      };
      // Two border columns on each side clamped; the interior without a branch (the same
      // taps in the same order, so the loop can be vectorised without changing a bit).
      for (int x = 0; x < std::min(2, w); ++x) clamped(x);
      for (int x = 2; x + 2 < w; ++x) o[x] = tap(r[x - 2], r[x - 1], r[x], r[x + 1], r[x + 2]);
      for (int x = std::max(2, w - 2); x < w; ++x) clamped(x);
    }
    const std::size_t ws = static_cast<std::size_t>(w);
    for (int y = 0; y < h; ++y) {
      float* o = &img[idx(0, y)];
      if (y >= 2 && y + 2 < h) {
        const float *m2 = &tmp[idx(0, y - 2)], *m1 = m2 + ws, *c = m1 + ws, *p1 = c + ws, *p2 = p1 + ws;
        for (int x = 0; x < w; ++x) o[x] = tap(m2[x], m1[x], c[x], p1[x], p2[x]);
      } else {
        for (int x = 0; x < w; ++x) {
          auto a = [&](int dy) { return tmp[idx(x, std::clamp(y + dy, 0, h - 1))]; };
          o[x] = tap(a(-2), a(-1), a(0), a(1), a(2));
        }
      }
    }
  }

  const cv::Mat& bgr8_;
  cv::Rect rect_;
  bool smoothed_;
  std::vector<float> data_;  // red-minus-green chroma
  mutable std::vector<float> luma_;  // luma Y of the stored pixel, 8-bit levels (made on first use)
  mutable std::vector<float> green_;  // green of the stored pixel, 8-bit levels (made on first use)
  mutable std::vector<Split> split_;  // sample_grid's columns, then rows
};

// Normal equations of the gradient-orthogonality model, sum w (g . (p - q))^2, for one
// channel, with p taken relative to the current estimate.
struct SaddleSystem {
  double a11 = 0, a12 = 0, a22 = 0, b1 = 0, b2 = 0, c = 0;
  void add(double gx, double gy, double dx, double dy, double wt) {
    const double l = gx * dx + gy * dy;
    a11 += wt * gx * gx;
    a12 += wt * gx * gy;
    a22 += wt * gy * gy;
    b1 += wt * gx * l;
    b2 += wt * gy * l;
    c += wt * l * l;
  }
  double trace() const { return a11 + a22; }
  // Smaller over larger eigenvalue of the gradient tensor [a11 a12; a12 a22]: near 0 where
  // every edge in the window runs one way (stripes), near 1 for two edges crossing at right
  // angles, tan^2(beta / 2) for edges of equal weight crossing at beta.
  double eigenvalue_ratio() const {
    const double m = 0.5 * (a11 + a22), d = std::sqrt(0.25 * (a11 - a22) * (a11 - a22) + a12 * a12);
    return m + d > 0 ? (m - d) / (m + d) : 0.0;
  }
  // Both edge directions must be present: a single edge gives a rank-1 system.
  bool regular() const {
    const double det = a11 * a22 - a12 * a12;
    return det > 1e-6 * trace() * trace() && trace() > 1e-9;
  }
  // The weighted sum of squares left at this channel's own optimum, c - b^T A^-1 b: how far
  // the channel is from two straight edges crossing in the window.
  double residual() const {
    const double det = a11 * a22 - a12 * a12;
    return std::max(0.0, c - (a22 * b1 * b1 - 2 * a12 * b1 * b2 + a11 * b2 * b2) / det);
  }
};

// Gradient-orthogonality saddle refinement (see detector.hpp). The window is resampled
// around the current estimate each iteration, so that it is symmetric about it: a
// point-symmetric pattern (two straight edges crossing, which a homography keeps) then has
// its crossing as the exact fixed point.
//
// Three channels: red-minus-green chroma D, luma Y and green G. Green blocks are brighter
// than red ones in luma, so the identifier is a checker there too, and a 4:2:0 codec (JPEG)
// keeps luma at full resolution while it halves and coarsely quantises chroma. Green is the
// channel a Bayer sensor samples at half its pixels (red and blue at a quarter): after
// demosaicing, red's edges carry the mosaic's phase and its interpolation noise, which D
// inherits, while the checker is as strong in G alone (the green ink's G against the red
// ink's). Each channel's normal equations are weighted by the inverse of its own residual
// per unit of gradient energy (an estimate of the variance of its line-distance errors, as
// in Foerstner's precision), which is the inverse-covariance combination of the estimates.
// On a clean checker chroma fits almost exactly and dominates; luma, whose outer block
// edges against a bright board are stronger than the checker's own, then carries little
// weight, and joins only in proportion to how much worse chroma fits. Under JPEG, chroma's
// residual grows with its block artefacts and luma takes over. Green joins at its own
// weight wherever its gradients oppose chroma's (the checker's, not a board's edge) and it
// fits the two-edge model no worse than chroma (not in dim, motion-blurred frames); on
// the default camera it lowers the closed loop's median centre error from 0.165 to 0.119 px
// (docs/vision-detection.md, "Green in the saddle fit").
// Floor on a channel's mean squared line distance (px^2; (0.05 px rms)^2): keeps an exactly
// fitting channel from an infinite weight.
constexpr double kLineDistanceFloorPx2 = 0.0025;
// Luma and green join the fit only where their gradients oppose chroma's at least this
// strongly (normalised cross term of the two gradient fields; -1 = exactly opposed).
constexpr double kLumaOppositionMax = -0.5;
// Smallest half-window in which green joins the fit (px; measured: at 3 the photo subset's
// blocks under 8 px lost to the blocks' outer edges, at 4 they are as without green).
constexpr int kGreenMinHalfWindowPx = 4;

// Early exits of a candidate's fit, which answer what its checks after the fit would: the
// fit stops as failed once its estimate is farther than `max_shift_px` from the start (the
// candidate's check rejects a centre that far; a fit that has left does not come back:
// none of the 582 accepted fits on the 600-image photo corpus ever went beyond the
// check's distance), and after its first iteration when the chroma's edge-direction ratio
// at the start is below `min_start_edge_ratio` (one edge direction, or none, where the marks
// are: the lowest of those 582 accepted fits started at 0.169; most fits on photographs
// without the identifier start below 0.05). docs/vision-detection.md, "Most fits stop where
// they start".
struct FitExits {
  double max_shift_px = std::numeric_limits<double>::infinity();
  double min_start_edge_ratio = 0;
};

bool saddle_on_patch(const ChromaPatch& patch, double u0, double v0, int h, int max_iter,
                     double eps, double& u, double& v, double* edge_ratio = nullptr,
                     const FitExits& exits = {}) {
  const int n = 2 * h + 3;  // window plus a one-sample border for central differences
  // The window's samples (chroma s, luma t, green g), rewritten on every iteration before they are
  // read: buffers kept per thread, not cleared.
  thread_local std::vector<float> s, t, g;
  s.resize(static_cast<std::size_t>(n * n));
  t.resize(s.size());
  g.resize(s.size());
  // Gaussian weight, sigma = h / 1.5 + 0.5: falls off before the window edge.
  const double sigma = h / 1.5 + 0.5;
  std::vector<double> w(static_cast<std::size_t>(2 * h + 1));
  for (int d = -h; d <= h; ++d)
    w[static_cast<std::size_t>(d + h)] = std::exp(-0.5 * d * d / (sigma * sigma));
  u = u0;
  v = v0;
  // Luma is evaluated while it carries weight; once the gate below excludes it (on a clean
  // chroma checker, from the first iteration on) the fit continues on chroma alone.
  bool use_luma = true;
  // Green sees the red blocks' outer edges against the board at full contrast, where chroma
  // sees a red block against a neutral board at half: in the small windows of small blocks
  // (h < kGreenMinHalfWindowPx, blocks under about 9 px) those edges reach the window and
  // green stays out.
  bool use_green = h >= kGreenMinHalfWindowPx;
  std::vector<double> us(static_cast<std::size_t>(n)), vs(us.size());
  for (int it = 0; it < max_iter; ++it) {
    if (!patch.inside(u - h - 1, v - h - 1) || !patch.inside(u + h + 1, v + h + 1)) return false;
    for (int x = 0; x < n; ++x) {
      us[static_cast<std::size_t>(x)] = u + x - h - 1;
      vs[static_cast<std::size_t>(x)] = v + x - h - 1;
    }
    const std::size_t nn = static_cast<std::size_t>(n);
    if (it == 0 && exits.min_start_edge_ratio > 0) {
      // The start's exit on chroma alone (the same sums as the full iteration's below), before
      // luma and green are sampled, or made at all.
      patch.sample_grid(us, vs, s.data(), nullptr, nullptr);
      SaddleSystem start;
      for (int dy = -h; dy <= h; ++dy)
        for (int dx = -h; dx <= h; ++dx) {
          const std::size_t c = static_cast<std::size_t>((dy + h + 1) * n + dx + h + 1);
          const double wt = w[static_cast<std::size_t>(dx + h)] * w[static_cast<std::size_t>(dy + h)];
          start.add(0.5 * (s[c + 1] - s[c - 1]), 0.5 * (s[c + nn] - s[c - nn]), dx, dy, wt);
        }
      if (!start.regular() || start.eigenvalue_ratio() < exits.min_start_edge_ratio) return false;
    }
    patch.sample_grid(us, vs, s.data(), use_luma ? t.data() : nullptr, use_green ? g.data() : nullptr);
    SaddleSystem chroma, luma, green;
    double s2c = 0, s2l = 0, scl = 0;  // gradient energies and their cross term
    double s2g = 0, scg = 0;
    for (int dy = -h; dy <= h; ++dy) {
      for (int dx = -h; dx <= h; ++dx) {
        const std::size_t c = static_cast<std::size_t>((dy + h + 1) * n + dx + h + 1);
        const double wt = w[static_cast<std::size_t>(dx + h)] * w[static_cast<std::size_t>(dy + h)];
        const double cx = 0.5 * (s[c + 1] - s[c - 1]), cy = 0.5 * (s[c + nn] - s[c - nn]);
        chroma.add(cx, cy, dx, dy, wt);
        s2c += wt * (cx * cx + cy * cy);
        if (use_green) {
          const double gx = 0.5 * (g[c + 1] - g[c - 1]), gy = 0.5 * (g[c + nn] - g[c - nn]);
          green.add(gx, gy, dx, dy, wt);
          s2g += wt * (gx * gx + gy * gy);
          scg += wt * (cx * gx + cy * gy);
        }
        if (!use_luma) continue;
        const double lx = 0.5 * (t[c + 1] - t[c - 1]), ly = 0.5 * (t[c + nn] - t[c - nn]);
        luma.add(lx, ly, dx, dy, wt);
        s2l += wt * (lx * lx + ly * ly);
        scl += wt * (cx * lx + cy * ly);
      }
    }
    if (!chroma.regular()) return false;
    if (edge_ratio) *edge_ratio = chroma.eigenvalue_ratio();
    // Weight = gradient energy / residual, i.e. 1 / (mean squared line distance in px^2).
    auto weight = [](const SaddleSystem& sys) {
      return 1.0 / (sys.residual() + kLineDistanceFloorPx2 * sys.trace());
    };
    const double wc = weight(chroma);
    // Luma joins only where it is the identifier's checker (its gradients oppose chroma's:
    // green is the brighter block; a board edge or texture is not) and only in proportion
    // to how much worse chroma fits than luma: fully once chroma's mean squared line
    // distance is twice luma's, not at all while chroma fits at least as well. On a clean
    // chroma checker the fit is then chroma's alone.
    double wl = 0;
    const double rho = scl / std::sqrt(std::max(1e-30, s2c * s2l));
    if (use_luma && luma.regular() && rho < kLumaOppositionMax) {
      const double rc = chroma.residual() / chroma.trace(), rl = luma.residual() / luma.trace();
      wl = weight(luma) * std::clamp(rc / std::max(rl, 1e-12) - 1.0, 0.0, 1.0);
    }
    use_luma = wl > 0;
    // Green joins at its own weight where it is the checker (its gradients oppose chroma's);
    // once it does not, it stays out for the remaining iterations, as luma does.
    double wg = 0;
    const double rho_g = scg / std::sqrt(std::max(1e-30, s2c * s2g));
    if (use_green && green.regular() && rho_g < kLumaOppositionMax &&
        green.residual() / green.trace() <= chroma.residual() / chroma.trace())
      wg = weight(green);
    use_green = wg > 0;
    auto combined = [&](double SaddleSystem::*m) { return wc * chroma.*m + wl * luma.*m + wg * green.*m; };
    const double a11 = combined(&SaddleSystem::a11), a12 = combined(&SaddleSystem::a12),
                 a22 = combined(&SaddleSystem::a22), b1 = combined(&SaddleSystem::b1), b2 = combined(&SaddleSystem::b2);
    const double det = a11 * a22 - a12 * a12;
    if (!(det > 1e-12 * (a11 + a22) * (a11 + a22))) return false;
    const double du = (a22 * b1 - a12 * b2) / det, dv = (a11 * b2 - a12 * b1) / det;
    u += du;
    v += dv;
    const double su = u - u0, sv = v - v0;
    if (su * su + sv * sv > exits.max_shift_px * exits.max_shift_px) return false;
    if (du * du + dv * dv < eps * eps) return true;
  }
  return true;
}

struct RingResult {
  bool ok = false;
  double contrast = 0;
  std::array<double, 4> boundary_rad{};  // angles of the four sector boundaries
};

// Structural check of the 2x2 checker on a ring of radius rho around (u, v): exactly four
// alternating chroma sectors, the ring point-symmetric (opposite sectors alike: the two
// diagonals agree), each sector at least 36 degrees wide, and the red sectors on the
// top-right / bottom-left diagonal (the layout; rotations within +-45 degrees).
//
// Last, the minimum signal: each sector's mean |r' - g'| in balanced levels, sampled
// bilinearly from the image, must reach min_level() (a multiple of the image's chroma noise
// sigma, computed on first use). D is relative to brightness, so where the image is nearly
// black its noise alone reaches any contrast in D; in levels it stays at the noise's size.
// Largest departure of two opposite sector boundaries from half a turn, in ring samples
// (of 40): 3 samples = 27 deg, which blur, noise and the bilinear samples stay within.
constexpr double kMaxBoundaryAsymmetrySamples = 3.0;
// Smallest ratio of the mean |D| of two opposite (same-colour) sectors.
constexpr double kMinOppositeContrastRatio = 0.35;
// Relative ring test: smallest ratio of two opposite sectors' mean |r - g| in levels, and the
// largest difference of their mean blue share b / (r + g + b).
constexpr double kMinRelativeOppositeRatio = 0.5;
constexpr double kMaxOppositeBlueShareGap = 0.1;

// The ring's sample directions alpha_n = 2 pi n / kRingSamples: cos, sin and sin 2 alpha,
// evaluated once (every ring test on every candidate uses the same ones).
constexpr int kRingSamples = 40;
struct RingDirections {
  std::array<double, kRingSamples> cos{}, sin{}, sin2{};
};
const RingDirections& ring_directions() {
  static const RingDirections dirs = [] {
    RingDirections r;
    for (std::size_t n = 0; n < kRingSamples; ++n) {
      const double a = 2.0 * std::numbers::pi * static_cast<double>(n) / kRingSamples;
      r.cos[n] = std::cos(a);
      r.sin[n] = std::sin(a);
      r.sin2[n] = std::sin(2 * a);
    }
    return r;
  }();
  return dirs;
}

template <class MinLevel>
RingResult ring_test(const cv::Mat& bgr8, const ChromaClassifier& cls, const ChromaPatch& patch,
                     double u, double v, double rho, double min_contrast, double min_luma_ratio,
                     bool stored_sign, bool relative, MinLevel&& min_level) {
  constexpr int kN = kRingSamples;
  RingResult res;
  std::array<float, kN> d{};
  std::array<double, kN> px_u{}, px_v{};
  const RingDirections& dir = ring_directions();
  double cy = 0;  // Im of the sum of D e^{2i alpha}, the red diagonal's doubled angle
  for (std::size_t n = 0; n < kN; ++n) {
    const double x = u + rho * dir.cos[n], y = v + rho * dir.sin[n];
    if (!patch.inside(x, y)) return res;
    d[n] = patch.at(x, y);
    px_u[n] = x;
    px_v[n] = y;
  }
  const std::array<float, kN> d_stored = d;  // chroma before it is taken relative
  if (relative) {
    // Chroma about the midpoint of the two diagonals: the mean of the ring's first and third
    // quartiles, one inside each pair of sectors on a checker. Where the camera's balance has
    // pushed both inks one way (a red gone salmon, a green gone white) the difference between
    // the diagonals survives; the stored-sign test below still wants red sectors redder than
    // green as stored, and green sectors greener than red.
    std::array<float, kN> sorted = d;
    std::nth_element(sorted.begin(), sorted.begin() + kN / 4, sorted.end());
    const float q1 = sorted[kN / 4];
    std::nth_element(sorted.begin(), sorted.begin() + 3 * kN / 4, sorted.end());
    const float mid = 0.5f * (q1 + sorted[3 * kN / 4]);
    for (float& x : d) x -= mid;
  }
  for (std::size_t n = 0; n < kN; ++n) cy += d[n] * dir.sin2[n];
  // Red diagonal top-right (alpha = -45 deg) doubles to -90 deg: cy must be negative
  // (|doubled angle + 90| < 90 deg; the real part does not enter).
  if (!(cy < 0)) return res;
  const float t = static_cast<float>(0.5 * min_contrast);
  std::array<int, kN> sgn{};
  for (int n = 0; n < kN; ++n)
    sgn[static_cast<std::size_t>(n)] = d[static_cast<std::size_t>(n)] > t ? 1 : (d[static_cast<std::size_t>(n)] < -t ? -1 : 0);
  // Point symmetry: opposite samples must not disagree in sign.
  int clash = 0;
  for (int n = 0; n < kN / 2; ++n)
    if (sgn[static_cast<std::size_t>(n)] * sgn[static_cast<std::size_t>(n + kN / 2)] < 0) ++clash;
  // About the midpoint (the relative pass) the weaker ink's samples lie nearer 0, where
  // smeared edges tip more of them: one more clashing pair is allowed there.
  if (clash > kN / 20 + (relative ? 1 : 0)) return res;
  // Runs of equal non-zero sign around the circle (zeros, at edges, are skipped).
  int start = -1;
  for (int n = 0; n < kN; ++n)
    if (sgn[static_cast<std::size_t>(n)] != 0 &&
        sgn[static_cast<std::size_t>(n)] != sgn[static_cast<std::size_t>((n + kN - 1) % kN)]) {
      start = n;
      break;
    }
  if (start < 0) return res;  // no sign change at all
  std::vector<int> run_len, run_sign;
  std::vector<double> run_abs, run_abs_stored;
  std::vector<int> run_first;  // position (m, from `start`) of each run's first sample
  int run_last_m = 0;
  std::array<int, kN> run_of{};  // run index of each sample, -1 for zeros
  run_of.fill(-1);
  int cur = 0;
  for (int m = 0; m < kN; ++m) {
    const std::size_t n = static_cast<std::size_t>((start + m) % kN);
    if (sgn[n] == 0) continue;
    if (sgn[n] != cur) {
      cur = sgn[n];
      run_sign.push_back(cur);
      run_len.push_back(0);
      run_abs.push_back(0);
      run_abs_stored.push_back(0);
      run_first.push_back(m);
    }
    run_last_m = m;
    ++run_len.back();
    run_abs.back() += std::abs(d[n]);
    run_abs_stored.back() += std::abs(d_stored[n]);
    run_of[n] = static_cast<int>(run_len.size()) - 1;
  }
  if (run_len.size() != 4) return res;
  // The checker's two block edges are straight lines through the saddle (a homography keeps
  // lines straight), so on a ring centred there the four sector boundaries come in
  // antipodal pairs, whatever the perspective. Boundary r lies between run r - 1's last
  // sample and run r's first (the gap of zeros split in half); boundaries r and r + 2 must
  // be half a turn apart. A stripe's end, a disc beside a pair, a corner of two patches
  // over a coloured background have four sectors too, but boundaries that are not.
  {
    std::array<double, 4> boundary{};
    std::array<int, 4> last{};
    for (std::size_t r = 0; r < 4; ++r) last[r] = (r + 1 < 4 ? run_first[r + 1] : run_last_m + 1) - 1;
    for (std::size_t r = 0; r < 4; ++r) {
      const int prev_last = r == 0 ? last[3] - kN : last[r - 1];
      boundary[r] = 0.5 * (prev_last + run_first[r]) + 0.5;
      res.boundary_rad[r] = 2.0 * std::numbers::pi * (boundary[r] + start) / kN;
    }
    for (std::size_t r = 0; r < 2; ++r) {
      const double gap = std::abs(boundary[r + 2] - boundary[r] - kN / 2.0);
      if (gap > kMaxBoundaryAsymmetrySamples) return res;
    }
  }
  double worst = 1e9;
  for (std::size_t r = 0; r < 4; ++r) {
    if (run_len[r] < kN / 10) return res;
    worst = std::min(worst, run_abs[r] / run_len[r]);
  }
  // Both red blocks are the same ink under nearly the same light, and so are both green
  // ones: opposite sectors have similar contrast. A background that only happens to lean
  // red or green beside a painted patch does not match the patch. Compared on the chroma
  // as it is, not about the midpoint: a white or grey patch in a green block's place is
  // near 0 there, where the green block is not.
  for (std::size_t r = 0; r < 2; ++r) {
    const double a = run_abs_stored[r] / run_len[r], b = run_abs_stored[r + 2] / run_len[r + 2];
    if (std::min(a, b) < kMinOppositeContrastRatio * std::max(a, b)) {
      return res;
    }
  }
  if (worst < min_contrast) return res;
  // Both blocks of one ink are alike in brightness too: a dark frame or a shadow beside
  // three blocks leans green or red after a cast, but it is far darker than the green ink.
  if (min_luma_ratio > 0) {
    std::array<double, 4> run_luma{};
    for (std::size_t n = 0; n < kN; ++n)
      if (run_of[n] >= 0) run_luma[static_cast<std::size_t>(run_of[n])] += patch.luma_at(px_u[n], px_v[n]);
    for (std::size_t r = 0; r < 2; ++r) {
      const double a = run_luma[r] / run_len[r], b = run_luma[r + 2] / run_len[r + 2];
      if (std::min(a, b) < min_luma_ratio * std::max(a, b)) return res;
    }
  }
  std::array<double, 4> run_lv{}, run_raw{}, run_blue{};
  std::array<int, 4> run_votes{};  // relative: samples leaning the run's way as stored
  for (std::size_t n = 0; n < kN; ++n) {
    if (run_of[n] < 0) continue;
    // Bilinear r' - g' (and r - g as stored) at the ring point (inside the patch, hence
    // inside the image).
    const int x0 = static_cast<int>(px_u[n]), y0 = static_cast<int>(px_v[n]);
    const double fx = px_u[n] - x0, fy = px_v[n] - y0;
    auto bilinear = [&](auto&& f) {
      const double top = f(x0, y0) + fx * (f(x0 + 1, y0) - f(x0, y0));
      const double bot = f(x0, y0 + 1) + fx * (f(x0 + 1, y0 + 1) - f(x0, y0 + 1));
      return top + fy * (bot - top);
    };
    const std::size_t r = static_cast<std::size_t>(run_of[n]);
    run_lv[r] += std::abs(bilinear([&](int x, int y) {
      return static_cast<double>(cls.red_minus_green_levels(detail::px(bgr8, x, y)));
    }));
    if (stored_sign) {
      const double raw = bilinear([&](int x, int y) {
        const std::uint8_t* p = detail::px(bgr8, x, y);
        return static_cast<double>(p[2]) - static_cast<double>(p[1]);
      });
      run_raw[r] += raw;
      run_votes[r] += raw * run_sign[r] > 0;
    }
    if (relative) {
      const std::uint8_t* p = detail::px(bgr8, x0, y0);
      run_blue[r] += p[0] / (p[0] + p[1] + p[2] + 24.0);
    }
  }
  // The camera's own balance may leave a cast, but it does not make a printed red greener
  // than green: each sector leans the same way in the stored pixels as after grey world.
  // Grey world on a scene of one strong colour (a teal wall) can reach its clamp and turn
  // dark neutral pixels red or green; the stored pixels show they are not.
  // About the midpoint, a sector's samples next to a much stronger ink lean that ink's way
  // as stored, so there the test is by majority: most of the sector's samples, not their sum.
  if (stored_sign)
    for (std::size_t r = 0; r < 4; ++r)
      if (relative ? 2 * run_votes[r] <= run_len[r] : !(run_raw[r] * run_sign[r] > 0)) return res;
  if (relative) {
    // Opposite sectors are one ink under nearly the same light: alike in |r - g| and in
    // their share of blue (a green block's opposite is not a cyan or blue background).
    for (std::size_t r = 0; r < 2; ++r) {
      const double a = run_lv[r] / run_len[r], b = run_lv[r + 2] / run_len[r + 2];
      if (std::min(a, b) < kMinRelativeOppositeRatio * std::max(a, b)) return res;
      if (std::abs(run_blue[r] / run_len[r] - run_blue[r + 2] / run_len[r + 2]) > kMaxOppositeBlueShareGap) return res;
    }
  }
  // Every sector at the floor; or, where one ink is weak (a dark green in weak light, its
  // r' - g' small beside a strong red), its sectors at weak_ink_floor of it while the other
  // ink's pair averages strong_ink_factor times it (DetectorConfig).
  const double need = min_level();
  std::array<double, 4> level{};
  for (std::size_t r = 0; r < 4; ++r) level[r] = run_lv[r] / run_len[r];
  const double weakest = *std::min_element(level.begin(), level.end());
  if (weakest < need) {
    const double strong_pair = std::max(level[0] + level[2], level[1] + level[3]) / 2.0;
    if (weakest < min_level.weak_ink_floor() * need || strong_pair < min_level.strong_ink_factor() * need) return res;
  }
  res.ok = true;
  res.contrast = worst;
  return res;
}

// Robust standard deviation of r' - g' (balanced levels) over the image: the median
// absolute difference of pixel pairs 2 px apart along a row, on a sparse grid of `step` px
// along rows and 2 `step` across them (600 pairs at 640 x 480 with the white balance's
// 16 px), divided by 0.6745 sqrt(2). Two pixels apart rather than one, because demosaicing
// and codecs correlate neighbours. Edges and texture are few among the samples, so the
// median is the noise's.
double chroma_noise_levels(const cv::Mat& bgr8, const ChromaClassifier& cls, int step) {
  step = std::max(1, step);
  std::vector<float> d;
  d.reserve(static_cast<std::size_t>((bgr8.rows / step + 1) * (bgr8.cols / step + 1)));
  for (int y = step / 2; y < bgr8.rows; y += 2 * step) {
    const std::uint8_t* row = bgr8.ptr<std::uint8_t>(y);
    for (int x = step / 2; x + 2 < bgr8.cols; x += step)
      d.push_back(std::abs(cls.red_minus_green_levels(row + 3 * x) - cls.red_minus_green_levels(row + 3 * x + 6)));
  }
  if (d.empty()) return 0.0;
  const auto mid = d.begin() + static_cast<std::ptrdiff_t>(d.size() / 2);
  std::nth_element(d.begin(), mid, d.end());
  return 1.4826 / std::numbers::sqrt2 * *mid;
}

}  // namespace

bool refine_saddle(const cv::Mat& bgr8, const ChromaClassifier& chroma, double u0, double v0,
                   int half_window, int max_iter, double eps_px, double& u, double& v) {
  const int r = half_window + 3 + 8;  // room for the window to move by up to 8 px
  const cv::Rect rect =
      cv::Rect(static_cast<int>(std::lround(u0)) - r, static_cast<int>(std::lround(v0)) - r,
               2 * r + 1, 2 * r + 1) &
      cv::Rect(0, 0, bgr8.cols, bgr8.rows);
  if (rect.width < 4 || rect.height < 4) return false;
  const ChromaPatch patch(bgr8, chroma, rect, half_window >= 3);
  return saddle_on_patch(patch, u0, v0, half_window, max_iter, eps_px, u, v);
}

namespace detail {

namespace {

// One P_mark probe: the paper's square of side k, rotated by a probe angle (positive =
// clockwise on screen, v pointing down). "Right" (k, 0) becomes k (c, s) and "up" (0, -k)
// becomes k (s, -c); rounded to whole pixels.
struct Probe {
  int k;
  int dx1, dy1, dx2, dy2, dx3, dy3;  // green, red, green probes relative to the red anchor
  double mx, my;                     // mark point relative to the anchor
  int reach_x_lo, reach_x_hi, reach_y_lo, reach_y_hi;
  std::ptrdiff_t off1 = 0, off2 = 0, off3 = 0;  // the three points as byte offsets in the image (per scan)
};

// Every offset in `offsets_px` (ascending) with every angle in `angles_deg`.
std::vector<Probe> make_probes(const std::vector<int>& offsets_px, const std::vector<double>& angles_deg) {
  std::vector<Probe> probes;
  for (const int k : offsets_px)
    for (const double deg : angles_deg) {
      const double a = deg * std::numbers::pi / 180.0, c = std::cos(a), s = std::sin(a);
      Probe p{};
      p.k = k;
      p.dx1 = static_cast<int>(std::lround(k * c));
      p.dy1 = static_cast<int>(std::lround(k * s));
      p.dx2 = static_cast<int>(std::lround(k * (c + s)));
      p.dy2 = static_cast<int>(std::lround(k * (s - c)));
      p.dx3 = static_cast<int>(std::lround(k * s));
      p.dy3 = static_cast<int>(std::lround(-k * c));
      p.mx = 0.5 * k * (c + s);
      p.my = 0.5 * k * (s - c);
      p.reach_x_lo = std::min({0, p.dx1, p.dx2, p.dx3});
      p.reach_x_hi = std::max({0, p.dx1, p.dx2, p.dx3});
      p.reach_y_lo = std::min({0, p.dy1, p.dy2, p.dy3});
      p.reach_y_hi = std::max({0, p.dy1, p.dy2, p.dy3});
      probes.push_back(p);
    }
  return probes;
}

// Coarse marks merged into one region: the mean of its marks and the largest offset that
// passed there.
struct Candidate {
  double su = 0, sv = 0;
  int count = 0;
  int kmax = 0;
  double u() const { return su / count; }
  double v() const { return sv / count; }
};

// The multi-scale coarse search: every grid point that is red is tried with each probe, and
// each mark found joins the first candidate near enough, else opens one.
class CandidateSearch {
  // Probes whose first point the inner loop keeps packed (the defaults use 15); a scan with
  // more takes the general loop.
  static constexpr std::size_t kMaxProbes = 32;

 public:
  CandidateSearch(const cv::Mat& bgr8, const ChromaClassifier& cls, const DetectorConfig& cfg)
      : bgr8_(bgr8), cls_(cls), merge_radius_px_(cfg.merge_radius_px) {
    std::vector<int> ks = cfg.refined_offsets_px;
    std::sort(ks.begin(), ks.end());
    max_offset_px_ = ks.back();
    probes_ = make_probes(ks, cfg.refined_probe_angles_deg);
  }

  int max_offset_px() const { return max_offset_px_; }
  std::vector<Candidate>& candidates() { return cands_; }

  // One pass on a grid of `step` px with the probes up to `max_k`. A scan after an earlier
  // one on a coarser grid that it contains (the dense grid after the sparse one, both from
  // (0, 0), the earlier with every probe this one uses) does not test the anchors they share
  // again: it adds the marks the earlier scan found there with these probes, at the same
  // point of its own order, so that the marks, and so the candidates, are the same as if it
  // had. The earlier scan records them (few: about 50 per photograph) for the next.
  void scan(int step, int max_k) {
    const bool replay = recorded_step_ > 0 && step < recorded_step_ && recorded_step_ % step == 0 &&
                        max_k <= recorded_max_k_;
    const int shared_step = replay ? recorded_step_ : 0;
    std::vector<SharedMark> replayed;
    replayed.swap(recorded_);
    std::size_t next_replayed = 0;
    recorded_step_ = step;
    recorded_max_k_ = max_k;
    // The probes in use (probes_ ascend in k), their points as byte offsets from the
    // anchor's, and the band of anchors whose every probe stays inside the image.
    std::size_t used = 0;
    int x_lo = 0, x_hi = 0, y_lo = 0, y_hi = 0;
    const std::ptrdiff_t row_step = static_cast<std::ptrdiff_t>(bgr8_.step[0]);
    for (; used < probes_.size() && probes_[used].k <= max_k; ++used) {
      Probe& p = probes_[used];
      p.off1 = p.dy1 * row_step + 3 * p.dx1;
      p.off2 = p.dy2 * row_step + 3 * p.dx2;
      p.off3 = p.dy3 * row_step + 3 * p.dx3;
      x_lo = std::min(x_lo, p.reach_x_lo);
      x_hi = std::max(x_hi, p.reach_x_hi);
      y_lo = std::min(y_lo, p.reach_y_lo);
      y_hi = std::max(y_hi, p.reach_y_hi);
    }
    // The first probe point of each probe in use, packed: on a photograph nearly every red
    // anchor fails there (its green partner), so that test is the scan's inner loop.
    std::array<std::ptrdiff_t, kMaxProbes> first{};
    const std::size_t packed = std::min(used, kMaxProbes);
    for (std::size_t n = 0; n < packed; ++n) first[n] = probes_[n].off1;
    const ChromaClassifier& cls = cls_;
    const std::size_t row_bytes = static_cast<std::size_t>(bgr8_.cols) * 3;
    for (int j = 0; j < bgr8_.rows; j += step) {
      const std::uint8_t* row = bgr8_.ptr<std::uint8_t>(j);
      // The scan reads a few bytes from every cache line of a sampled row: ask for the next
      // sampled row while this one is classified.
      if (j + step < bgr8_.rows) {
        const std::uint8_t* next = bgr8_.ptr<std::uint8_t>(j + step);
        for (std::size_t b = 0; b < row_bytes; b += 64) __builtin_prefetch(next + b);
      }
      const bool rows_inside = j + y_lo >= 0 && j + y_hi < bgr8_.rows;
      // The next anchor of this row that the earlier scan tested (none where it did not
      // sample the row).
      int next_shared = replay && j % shared_step == 0 ? 0 : bgr8_.cols;
      for (int i = 0; i < bgr8_.cols; i += step) {
        if (i == next_shared) {
          next_shared += shared_step;
          for (; next_replayed < replayed.size() && replayed[next_replayed].j == j && replayed[next_replayed].i == i;
               ++next_replayed) {
            const Probe& p = probes_[replayed[next_replayed].probe];
            if (p.k <= max_k) mark(i, j, replayed[next_replayed].probe);
          }
          continue;
        }
        const std::uint8_t* a = row + 3 * i;
        if (!cls.is_red(a)) continue;
        const bool inside = rows_inside && i + x_lo >= 0 && i + x_hi < bgr8_.cols;
        if (inside && packed == used) {
          // The defaults' probe counts (15 on the sparse grid, 9 on the dense one) take a loop
          // of fixed length, unrolled; any other count the general one. Same tests, same order.
          if (used == 15) probe_anchor<15>(a, first, i, j);
          else if (used == 9) probe_anchor<9>(a, first, i, j);
          else probe_anchor_n(a, first, used, i, j);
          continue;
        }
        for (std::size_t n = 0; n < used; ++n) {
          const Probe& p = probes_[n];
          if (!inside && (i + p.reach_x_lo < 0 || i + p.reach_x_hi >= bgr8_.cols || j + p.reach_y_lo < 0 ||
                          j + p.reach_y_hi >= bgr8_.rows))
            continue;
          // The probe's three other points, from the red anchor, are green, red, green.
          if (cls.is_green(a + p.off1) && cls.is_red(a + p.off2) && cls.is_green(a + p.off3)) mark(i, j, n);
        }
      }
    }
  }

 private:
  // The probes of one red anchor whose probes all stay inside the image. First the early
  // exit of each probe's first point (its green partner), without a branch: on a photograph
  // it fails for nearly every probe. Then, in probe order, the full tests where it held.
  template <std::size_t N>
  void probe_anchor(const std::uint8_t* a, const std::array<std::ptrdiff_t, kMaxProbes>& first, int i, int j) {
    static_assert(N <= kMaxProbes);
    std::uint32_t maybe = 0;
#pragma GCC unroll 32
    for (std::size_t n = 0; n < N; ++n) maybe |= static_cast<std::uint32_t>(cls_.may_be_green(a + first[n])) << n;
    for (; maybe; maybe &= maybe - 1) probe_full(a, first, static_cast<std::size_t>(__builtin_ctz(maybe)), i, j);
  }
  void probe_anchor_n(const std::uint8_t* a, const std::array<std::ptrdiff_t, kMaxProbes>& first, std::size_t used,
                      int i, int j) {
    for (std::size_t n = 0; n < used; ++n)
      if (cls_.may_be_green(a + first[n])) probe_full(a, first, n, i, j);
  }
  void probe_full(const std::uint8_t* a, const std::array<std::ptrdiff_t, kMaxProbes>& first, std::size_t n, int i,
                  int j) {
    const Probe& p = probes_[n];
    if (cls_.is_green(a + first[n]) && cls_.is_red(a + p.off2) && cls_.is_green(a + p.off3)) mark(i, j, n);
  }

  // A mark of probe n at anchor (i, j), recorded for the next scan.
  void mark(int i, int j, std::size_t n) {
    const Probe& p = probes_[n];
    add_mark(i + p.mx, j + p.my, p.k);
    recorded_.push_back({i, j, n});
  }

  void add_mark(double mu, double mv, int k) {
    Candidate* into = nullptr;
    for (Candidate& c : cands_) {
      const double r = std::max(merge_radius_px_, 0.5 * std::max(k, c.kmax));
      const double du = c.u() - mu, dv = c.v() - mv;
      if (du * du + dv * dv <= r * r) {
        into = &c;
        break;
      }
    }
    if (!into) into = &cands_.emplace_back();
    into->su += mu;
    into->sv += mv;
    ++into->count;
    into->kmax = std::max(into->kmax, k);
  }

  const cv::Mat& bgr8_;
  const ChromaClassifier& cls_;
  double merge_radius_px_;
  int max_offset_px_ = 0;
  std::vector<Probe> probes_;
  std::vector<Candidate> cands_;
  // The marks of the last scan, in its order, and its grid step and largest offset.
  struct SharedMark {
    int i, j;
    std::size_t probe;
  };
  std::vector<SharedMark> recorded_;
  int recorded_step_ = 0, recorded_max_k_ = 0;
};

// The ring test's minimum signal in balanced levels: ring_min_signal_sigmas times the
// image's chroma noise. The noise estimate costs a pass over a sparse grid, so it is made
// on first use and only for images that get as far as a ring test.
class RingSignalFloor {
 public:
  RingSignalFloor(const cv::Mat& bgr8, const ChromaClassifier& cls, const DetectorConfig& cfg)
      : bgr8_(bgr8),
        cls_(cls),
        sigmas_(cfg.ring_min_signal_sigmas),
        weak_(cfg.ring_weak_ink_floor),
        strong_(cfg.ring_strong_ink_factor),
        step_px_(cfg.white_balance.sample_step_px) {}
  double operator()() {
    if (level_ < 0) level_ = sigmas_ * chroma_noise_levels(bgr8_, cls_, step_px_);
    return level_;
  }
  double weak_ink_floor() const { return weak_; }
  double strong_ink_factor() const { return strong_; }

 private:
  const cv::Mat& bgr8_;
  const ChromaClassifier& cls_;
  double sigmas_, weak_, strong_;
  int step_px_;
  double level_ = -1;
};

// No minimum signal (the second rings, which only place the sector boundaries).
struct NoSignalFloor {
  double operator()() const { return 0.0; }
  double weak_ink_floor() const { return 1.0; }
  double strong_ink_factor() const { return 1.0; }
};

// A candidate's centre refined to the checker's saddle and verified by the ring test.
struct VerifiedCentre {
  double u = 0, v = 0;
  RingResult ring;
};

// Refines candidate `c` and verifies it; ring.ok is false when either step fails. Window and
// ring are sized from the candidate's largest passing offset (DetectorConfig).
// The second, smaller ring: this fraction of the first one's radius, used where that is at
// least kInnerRingMinPx (smaller rings sample the blur of the centre); its boundaries must
// lie within kMaxInnerBoundaryShiftRad (20 deg) of the outer ring's.
constexpr double kInnerRingFraction = 0.6;
// The relative pass's alternative to the inner ring: this multiple of the first ring's radius.
constexpr double kOuterRingFraction = 1.5;
constexpr double kInnerRingMinPx = 3.0;
constexpr double kMaxInnerBoundaryShiftRad = 20.0 * std::numbers::pi / 180.0;
// The fit's early exits (FitExits): beyond the candidate's largest shift plus this margin,
// and where the start's edge-direction ratio is below this fraction of the check's minimum.
constexpr double kFitExitShiftMarginPx = 1.0;
constexpr double kFitExitStartRatioFraction = 1.0 / 3.0;

VerifiedCentre refine_and_verify(const cv::Mat& bgr8, const ChromaClassifier& cls, const DetectorConfig& cfg,
                                 const Candidate& c, RingSignalFloor& min_level, bool relative) {
  // Samples around the window for the central differences and the bilinear reads.
  constexpr int kWindowBorderPx = 4;
  VerifiedCentre out;
  const int h0 = std::clamp(static_cast<int>(std::lround(cfg.saddle_window_per_offset * c.kmax)),
                            cfg.saddle_window_min_px, cfg.saddle_window_max_px);
  const double rho = std::clamp(cfg.ring_radius_per_offset * c.kmax, cfg.ring_radius_min_px, cfg.ring_radius_max_px);
  const double max_shift = cfg.max_saddle_shift_px + cfg.saddle_shift_per_offset * c.kmax;
  // The relative pass may check a second ring outside the first (below), and needs the room.
  const double rho_outer = kOuterRingFraction * rho;
  const int r = h0 + kWindowBorderPx + static_cast<int>(std::ceil(std::max(max_shift, relative ? rho_outer : rho)));
  const cv::Rect rect = cv::Rect(static_cast<int>(std::lround(c.u())) - r, static_cast<int>(std::lround(c.v())) - r,
                                 2 * r + 1, 2 * r + 1) &
                        cv::Rect(0, 0, bgr8.cols, bgr8.rows);
  if (rect.width < 2 * h0 + 6 || rect.height < 2 * h0 + 6) return out;
  // The smallest blocks (k = 4) are not smoothed: there the pull of the blocks' outer
  // edges, brought closer by the smoothing, outweighs the pixel-locking bias it removes. At
  // k = 6 (blocks of about 5-8 px) the unsmoothed fit on 4:2:0 / denoised chroma is the
  // worse of the two: on the 320 x 240 photo subset its median error there was 0.36 px
  // against 0.14 px smoothed (docs/vision-detection.md).
  const ChromaPatch patch(bgr8, cls, rect, c.kmax >= cfg.smooth_min_offset_px);
  const FitExits exits{.max_shift_px = max_shift + kFitExitShiftMarginPx,
                       .min_start_edge_ratio = kFitExitStartRatioFraction * cfg.min_edge_direction_ratio};
  for (int h = h0; h <= h0 + cfg.saddle_window_retries && !out.ring.ok; ++h) {
    double edge_ratio = 0;
    if (!saddle_on_patch(patch, c.u(), c.v(), h, cfg.saddle_max_iter, cfg.saddle_eps_px, out.u, out.v, &edge_ratio,
                         exits))
      continue;
    // Two edge directions cross at a checker's centre; parallel stripes have one.
    if (edge_ratio < cfg.min_edge_direction_ratio) continue;
    const double du = out.u - c.u(), dv = out.v - c.v();
    if (du * du + dv * dv > max_shift * max_shift) continue;
    out.ring = ring_test(bgr8, cls, patch, out.u, out.v, rho, cfg.min_ring_contrast, cfg.min_opposite_luma_ratio,
                         cfg.ring_stored_sign || relative, relative, min_level);
    if (out.ring.ok && rho * kInnerRingFraction >= kInnerRingMinPx) {
      // The block edges pass through the centre, so a smaller ring sees the same boundary
      // angles; parallel stripes, whose edges pass beside it, show them elsewhere or not
      // at all.
      const RingResult inner = ring_test(bgr8, cls, patch, out.u, out.v, rho * kInnerRingFraction,
                                         0.5 * cfg.min_ring_contrast, 0.0, false, relative, NoSignalFloor{});
      auto same_boundaries = [&](const RingResult& other) {
        bool same = other.ok;
        for (const double a : out.ring.boundary_rad) {
          double nearest = 1e9;
          for (const double b : other.boundary_rad)
            nearest = std::min(nearest, std::abs(std::remainder(a - b, 2.0 * std::numbers::pi)));
          same = same && nearest <= kMaxInnerBoundaryShiftRad;
        }
        return same;
      };
      bool same = same_boundaries(inner);
      if (!same && relative) {
        // Chroma denoising and 4:2:0 / 4:2:2 chroma smear the red/green edges over 4-5 px, so
        // that the inner ring sees mostly edge. A ring outside the first one, still inside the
        // blocks where they are that large, tells a stripe from a checker as well.
        same = same_boundaries(ring_test(bgr8, cls, patch, out.u, out.v, rho_outer, cfg.min_ring_contrast,
                                         0.0, false, relative, NoSignalFloor{}));
      }
      if (!same) {
        out.ring.ok = false;
      }
    }
  }
  return out;
}

// Refines and verifies the candidates with most marks (up to max_candidates); the winner
// has the most marks, then the highest ring contrast.
Detection best_verified(const cv::Mat& bgr8, const ChromaClassifier& cls, const DetectorConfig& cfg,
                        std::vector<Candidate>& cands, RingSignalFloor& min_level, bool relative) {
  Detection best;
  best.candidates = static_cast<int>(cands.size());
  std::stable_sort(cands.begin(), cands.end(), [](const Candidate& a, const Candidate& b) { return a.count > b.count; });
  if (static_cast<int>(cands.size()) > cfg.max_candidates) cands.resize(static_cast<std::size_t>(cfg.max_candidates));

  for (const Candidate& c : cands) {
    const VerifiedCentre centre = refine_and_verify(bgr8, cls, cfg, c, min_level, relative);
    if (!centre.ring.ok) continue;
    if (best.found && (c.count < best.marks || (c.count == best.marks && centre.ring.contrast <= best.score)))
      continue;
    best.found = true;
    best.u = centre.u;
    best.v = centre.v;
    best.marks = c.count;
    best.score = centre.ring.contrast;
    best.block_px = c.kmax;
    const int half = cfg.roi_half_per_offset * c.kmax;
    best.roi = cv::Rect(static_cast<int>(centre.u) - half, static_cast<int>(centre.v) - half, 2 * half + 1,
                        2 * half + 1) &
               cv::Rect(0, 0, bgr8.cols, bgr8.rows);
  }
  return best;
}

// One detection pass with the colour test `chroma` on pixels balanced by `wb`; `relative`:
// the ring test's chroma about its diagonals' midpoint; `dense`: the dense grid may follow.
Detection detect_balanced(const cv::Mat& bgr8, const DetectorConfig& cfg, const WhiteBalance& wb,
                          const ChromaConfig& chroma, bool relative, bool dense) {
  const ChromaClassifier cls(wb, chroma);
  RingSignalFloor min_level(bgr8, cls, cfg);
  CandidateSearch search(bgr8, cls, cfg);

  // Coarse-to-fine over grids: the sparse grid finds identifiers with blocks of about 6 px
  // and more at a fraction of the cost; only when it yields no verified checker is the
  // dense grid searched, with the small probes that far identifiers need.
  search.scan(cfg.refined_interval_px, search.max_offset_px());
  Detection best = best_verified(bgr8, cls, cfg, search.candidates(), min_level, relative);
  if (best.found || cfg.refined_dense_interval_px <= 0 || !dense) return best;
  const int sparse_candidates = best.candidates;
  search.candidates().clear();
  search.scan(cfg.refined_dense_interval_px, cfg.refined_dense_max_offset_px);
  best = best_verified(bgr8, cls, cfg, search.candidates(), min_level, relative);
  best.candidates += sparse_candidates;
  return best;
}

// The retry's dense grid runs only where grey world moved some channel by more than this
// (1), and there the first pass's dense grid does not: a milder correction cannot have
// turned the printed colours into others (measured on photo composites: the misses the
// retry fixes had gains of 0.6-0.7 and 2.0-2.5), and a frame without the identifier then
// pays for one dense search, not two.
constexpr double kRetryGainDeparture = 0.25;

}  // namespace

Detection detect_refined(const cv::Mat& bgr8, const DetectorConfig& cfg) {
  // Grey world first: it removes a camera's cast where the scene is grey on average. A
  // photograph often is not (foliage, sky, a red wall): there the estimate can reach its
  // clamp and turn a printed, bluish green blue or a red grey, so that no pixel of the
  // identifier passes the colour test. The camera's own balance, which a camera sets for the
  // scene, is then the better guess, and the search is repeated on the unbalanced pixels.
  // The structural check is the same in both passes, so the second adds no looser test.
  //
  // Where grey world moved a gain by more than kRetryGainDeparture, the retry searches both
  // grids, and the first pass only the sparse one: its dense grid found nothing there that
  // the retry's did not (the corpora of seeds 11 and 12 and the photo eval of seed 1 found
  // the same identifiers with it and without it), and it was a sixth of the time of a
  // photograph without the identifier (docs/vision-detection.md, "Most fits stop where they
  // start").
  const WhiteBalance grey_world = estimate_white_balance(bgr8, cfg.white_balance);
  const bool mild = std::all_of(grey_world.gain_bgr.begin(), grey_world.gain_bgr.end(),
                                [](double g) { return std::abs(g - 1.0) <= kRetryGainDeparture; });
  Detection best = detect_balanced(bgr8, cfg, grey_world, cfg.chroma, false, mild || !cfg.refined_unbalanced_retry);
  if (best.found || !cfg.refined_unbalanced_retry) return best;
  const int first_candidates = best.candidates;
  best = detect_balanced(bgr8, cfg, WhiteBalance{}, cfg.retry_chroma, true, !mild || cfg.refined_retry_dense_always);
  best.candidates += first_candidates;
  return best;
}

}  // namespace detail
}  // namespace lfsim::vision
