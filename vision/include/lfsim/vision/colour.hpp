// Pixel colour classification for the red/green identifier.
//
// Formulas are written in R, G, B; OpenCV images store pixels as B, G, R.
//
// Two classifiers:
//  - classify_paper: Section II of the paper, exactly. With the luma-like threshold
//      G_T = (612 R + 1202 G + 233 B) / 2^11,
//    a pixel is red   if R > f G_T  and G <= f G_T and B < f G_T,
//    and green        if G > f G_T  and R <  f G_T and B < f G_T   (f = 1.15 in the paper).
//    Note the `<=` on the green side of the red test. G_T is taken as the exact rational
//    value (no integer truncation); the comparisons are done in integers as
//    2^11 R > f S with S = 612 R + 1202 G + 233 B, so that no rounding decides a pixel.
//  - ChromaClassifier (mode `refined`): the same kind of test on white-balanced values,
//    with a dominance margin relative to the pixel's brightness and an absolute noise
//    floor. White balance comes from a grey-world estimate over a sparse sample of the
//    image, so a global colour cast (the paper's "large weighted green component") is
//    removed before classification instead of being absorbed by a fixed factor.
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <string>
#include <cstdint>

namespace lfsim::vision {

enum class PixelClass : std::uint8_t { none = 0, red = 1, green = 2 };

// Paper's classification (Section II). `factor` is the paper's 1.15.
PixelClass classify_paper(std::uint8_t r, std::uint8_t g, std::uint8_t b, double factor = 1.15);

// Integer form of classify_paper for a fixed factor. The factor is taken to six decimal
// places (num / 10^6), so that 1.15 is exactly 23/20 and the `<=` edge of the paper's
// red test is decided exactly: f G_T < x  <=>  num S < 10^6 2^11 x.
class PaperClassifier {
 public:
  explicit PaperClassifier(double factor = 1.15);
  // Pixel given as OpenCV's B, G, R bytes.
  PixelClass operator()(const std::uint8_t* bgr) const {
    const std::int64_t r = bgr[2], g = bgr[1], b = bgr[0];
    const std::int64_t fs = num_ * (612 * r + 1202 * g + 233 * b);
    constexpr std::int64_t k = std::int64_t{1000000} << 11;
    if (b * k >= fs) return PixelClass::none;
    if (r * k > fs && g * k <= fs) return PixelClass::red;
    if (g * k > fs && r * k < fs) return PixelClass::green;
    return PixelClass::none;
  }
  double factor() const { return static_cast<double>(num_) * 1e-6; }

 private:
  std::int64_t num_ = 1150000;
};

// Per-channel gains that make the sampled image grey on average (grey-world white
// balance), clamped so that a scene dominated by one colour cannot flip the identifier.
struct WhiteBalanceConfig {
  int sample_step_px = 16;     // px; sparse grid for the grey-world means (typ. 16: 1200 samples)
  double max_gain = 2.5;       // 1; clamp of each channel gain relative to the mean (typ. 2.5)
  std::uint8_t saturated = 250;  // 8-bit level; samples with any channel above are skipped
};
struct WhiteBalance {
  std::array<double, 3> gain_bgr{1.0, 1.0, 1.0};  // multiply B, G, R by these
};
WhiteBalance estimate_white_balance(const cv::Mat& bgr8, const WhiteBalanceConfig& cfg = {});

// Refined classifier on white-balanced values r', g', b' (8-bit scale):
//   red   if r' - max(g', v b') > margin * (r' + g' + b') / 3 + floor
//   green if g' - max(r', w b') > margin * (r' + g' + b') / 3 + floor
// Scale-invariant (the margin is relative) except for `floor`, which rejects dark noise.
// Green is weighed against only a share w of blue: a printed green (cyan and yellow inks
// on paper) reflects nearly as much blue as green, b/g = 0.8-0.9 in photographs, where an
// emitted or rendered green has almost none. The paper's own test (green above 1.15 times
// luma, in which blue weighs 0.11) lets such greens pass too; sky and water, blue above
// green, stay out.
struct ChromaConfig {
  double margin = 0.22;      // 1; dominance relative to the mean level (typ. 0.2-0.3)
  double floor_levels = 6;   // 8-bit levels; absolute dominance floor against sensor noise (typ. 6)
  double green_blue_weight = 0.7;  // 1; w above, the share of b' a green must exceed (typ. 0.7;
                                   // 1 = blue counts as much as red)
  double red_blue_weight = 1.0;  // 1; v above, the share of b' a red must exceed (typ. 1; 0 =
                                 // red and green told apart by r' - g' alone, as the refined
                                 // detector's retry on the camera's pixels does: a camera's
                                 // balance at its limit turns a printed red magenta or salmon)
};
// Throws std::invalid_argument naming `key` (e.g. "chroma") and the field when one is out of
// its range: margin in [0, 8], floor_levels in [0, 255], both blue weights in [0, 16], all
// finite (the classifier's 32-bit fixed point holds every product in these ranges).
void check_chroma_config(const ChromaConfig& cfg, const std::string& key);
// The largest white balance gain, in magnitude, a ChromaClassifier takes (its fixed-point
// tables).
inline constexpr double kMaxChromaGain = 16.0;

class ChromaClassifier {
 public:
  // Throws std::invalid_argument for a config out of range (check_chroma_config) or a gain
  // not finite or beyond +-kMaxChromaGain.
  ChromaClassifier(const WhiteBalance& wb = {}, const ChromaConfig& cfg = {});
  // Pixel given as OpenCV's B, G, R bytes. Fixed point: balanced values * 2^6, margin * 2^8.
  PixelClass operator()(const std::uint8_t* bgr) const {
    const int b = lut_[0][bgr[0]], g = lut_[1][bgr[1]], r = lut_[2][bgr[2]];
    const int thr3 = ((margin_q8_ * (r + g + b)) >> 8) + floor3_q_;
    const int vb = (red_blue_q8_ * b) >> 8;
    const int mgb = g > vb ? g : vb;
    if (3 * (r - mgb) > thr3) return PixelClass::red;
    const int wb = (blue_q8_ * b) >> 8;
    const int mrb = r > wb ? r : wb;
    if (3 * (g - mrb) > thr3) return PixelClass::green;
    return PixelClass::none;
  }
  // Same as operator()(bgr) == PixelClass::red, with an early exit: red needs
  // 3 (r' - g') > margin (r' + g') + 3 floor (the full test with b' = 0, its weakest form:
  // b' only raises max(g', v b') and the sum), which rejects most neutral and warm pixels
  // with one table look-up (the balanced values grow with the stored ones, so for each
  // stored r the g that pass are those below a threshold).
  bool is_red(const std::uint8_t* bgr) const {
    if (bgr[1] >= red_g_below_[bgr[2]]) return false;  // 3 (r' - g') <= margin (r' + g') + 3 floor
    const int g = lut_[1][bgr[1]], r = lut_[2][bgr[2]];
    if (3 * (r - g) <= floor3_q_) return false;  // (where the gains left a table unordered)
    const int b = lut_[0][bgr[0]];
    const int vb = (red_blue_q8_ * b) >> 8;
    const int mgb = g > vb ? g : vb;
    return 3 * (r - mgb) > ((margin_q8_ * (r + g + b)) >> 8) + floor3_q_;
  }
  // A necessary condition of is_green(bgr), its early exit alone:
  // 3 (g' - r') > margin (r' + g') + 3 floor (the full test with b' = 0), one table look-up.
  // False on most pixels of a photograph, so a caller testing many pixels can run the full
  // test only where it holds.
  bool may_be_green(const std::uint8_t* bgr) const { return bgr[2] < green_r_below_[bgr[1]]; }
  // Same as operator()(bgr) == PixelClass::green, with the same kind of early exit.
  bool is_green(const std::uint8_t* bgr) const {
    if (!may_be_green(bgr)) return false;  // 3 (g' - r') <= margin (r' + g') + 3 floor
    const int g = lut_[1][bgr[1]], r = lut_[2][bgr[2]];
    if (3 * (g - r) <= floor3_q_) return false;
    const int b = lut_[0][bgr[0]];
    const int wb = (blue_q8_ * b) >> 8;
    const int mrb = r > wb ? r : wb;
    return 3 * (g - mrb) > ((margin_q8_ * (r + g + b)) >> 8) + floor3_q_;
  }
  // r' - g' in balanced 8-bit levels: the chroma difference before it is made relative.
  float red_minus_green_levels(const std::uint8_t* bgr) const {
    return static_cast<float>(lut_[2][bgr[2]] - lut_[1][bgr[1]]) * (1.f / 64.f);
  }
  // Signed chroma in [-1, 1]: (r' - g') / (r' + g' + b' + eps). Positive on red.
  float red_minus_green(const std::uint8_t* bgr) const {
    const int b = lut_[0][bgr[0]], g = lut_[1][bgr[1]], r = lut_[2][bgr[2]];
    return static_cast<float>(r - g) / static_cast<float>(r + g + b + eps_q_);
  }

 private:
  std::array<std::array<int, 256>, 3> lut_{};  // balanced channel value * 2^6, per B, G, R
  // 3 (r' - g') > margin (r' + g') + 3 floor (fixed point as in operator()) exactly where
  // stored g < red_g_below_[stored r]; likewise 3 (g' - r') > margin (r' + g') + 3 floor
  // where stored r < green_r_below_[stored g]. 0 .. 256; all 256 (no early exit) where a
  // gain makes its table decrease somewhere or the margin is outside [0, 3].
  std::array<std::uint16_t, 256> red_g_below_{}, green_r_below_{};
  int margin_q8_ = 0;
  int blue_q8_ = 256;  // green_blue_weight * 2^8
  int red_blue_q8_ = 256;  // red_blue_weight * 2^8
  int floor3_q_ = 0;  // 3 * floor * 2^6
  int eps_q_ = 1;
};

}  // namespace lfsim::vision
