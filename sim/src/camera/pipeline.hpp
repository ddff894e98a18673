// The passes of the CMOS pipeline (cmos.cpp drives them). Kept apart so that tests and
// benchmarks can reach single stages; nothing here is public API.
#pragma once

#include "camera/noise.hpp"
#include "lfsim/sim/camera/cmos_config.hpp"

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <vector>

namespace lfsim::sim::camera_detail {

// Relative illumination V(x, y) of the vignetting stage, CV_32FC1 (all ones if disabled).
cv::Mat vignetting_map(const VignettingStage& v, int width, int height);

// Linear motion blur of a CV_32FC3 image: the mean of the image over a straight path of
// displacement (du, dv) px centred on each pixel, sampled at 1-px steps along the major
// axis (fractional end weights) with linear interpolation across the minor one; borders
// replicate. Returns `src` itself when the path is shorter than 1 px.
// `threads` (here and below): the rows are split over that many threads (row_pool.hpp);
// the result is the same bytes for any count.
cv::Mat motion_blur(const cv::Mat& src, double du_px, double dv_px, int threads = 1);

// Per-frame inputs of the sensor pass.
struct SensorParams {
  std::array<float, 9> response{};  // sensor colour response (identity if disabled)
  float exposure = 1.0f;            // illumination_scale * time_scale
  float gain = 1.0f;                // analog gain
  bool bayer = true;
  bool noise = true;
  float full_well_e = 6000.0f;
  float read_noise_e = 4.0f;
  bool saturate = true;
  bool adc = true;
  int adc_bits = 10;
  StreamKey noise_key;    // stream_key(seed, frame, kSensorNoise): the Gaussian draws
  StreamKey poisson_key;  // stream_key(seed, frame, kPoissonUniform): exact small-mean Poisson
  double blur_du_px = 0;  // image motion during this exposure (px; motion_blur's du, dv);
  double blur_dv_px = 0;  // a path shorter than 1 px is not blurred
};

// Sums of the raw samples per colour channel (after gain and ADC), for gray-world white
// balance and auto-exposure metering.
struct RawStats {
  std::array<double, 3> sum{};
  std::array<double, 3> count{};
  double mean(int c) const { return count[static_cast<std::size_t>(c)] > 0 ? sum[static_cast<std::size_t>(c)] / count[static_cast<std::size_t>(c)] : 0.0; }
};

// Motion blur, exposure, vignetting, colour response, mosaic, noise, saturation, gain and
// ADC in one pass. `radiance`: CV_32FC3 linear R,G,B (not yet blurred). `vignette`:
// CV_32FC1 of the same size.
// Output, in units of full scale: Bayer on, a CV_32FC1 mosaic padded by one pixel on
// every side (border mirrored, BORDER_REFLECT_101, which keeps each site's colour);
// Bayer off, a CV_32FC3 R,G,B image.
cv::Mat sensor_pass(const cv::Mat& radiance, const cv::Mat& vignette, const SensorParams& p, RawStats& stats,
                    int threads = 1);

// Tone curve as a table over [0, 1]: index round(v * kToneSize) -> 8-bit code.
constexpr int kToneSize = 16384;
std::vector<std::uint8_t> tone_table(const ToneStage& t);

// Bilinear demosaic (if `raw` is the padded mosaic), then rgb' = colour * rgb (white
// balance folded into the colour-correction matrix), then the tone table; writes
// CV_8UC3 B,G,R of size width x height.
cv::Mat isp_pass(const cv::Mat& raw, bool bayer, int width, int height, const std::array<float, 9>& colour,
                 const std::vector<std::uint8_t>& tone, int threads = 1);

// --- Optical stages on the radiance (before the sensor pass) and ISP stages on the
// tone-mapped output (after isp_pass, before JPEG); optics_isp.cpp. Equations:
// docs/camera.md. Each is the identity when its stage is disabled.

// Normalised taps g_i = exp(-i^2 / (2 sigma^2)) / sum, i in [-R, R], R = ceil(3 sigma).
std::vector<float> gaussian_taps(double sigma_px);

// The disc PSF of radius r: tap (i, j) = area of the disc over the pixel square
// [i - 1/2, i + 1/2] x [j - 1/2, j + 1/2], normalised to sum 1; CV_32FC1 of
// (2R + 1)^2, R = ceil(r + 1/2) - 1 (the last pixel the disc reaches).
cv::Mat disc_kernel(double radius_px);

// Lens stages on CV_32FC3 linear R,G,B: defocus (the PSF, borders replicated), then
// lateral chromatic aberration (R and B rescaled about the centre, bilinear, borders
// replicated). Returns `radiance` itself when both are off.
cv::Mat optics_pass(const cv::Mat& radiance, const DefocusStage& defocus, const LateralCaStage& ca, int threads = 1);

// Channel c of a CV_32FC3 image scaled radially by 1 + k about ((w-1)/2, (h-1)/2):
// out_c(x) = in_c(centre + (x - centre) / (1 + k)), bilinear, borders replicated.
// Writes output rows [y0, y1) only (reading any row of `in`).
void radial_scale_channel(const cv::Mat& in, cv::Mat& out, int c, double k, int y0, int y1);
inline void radial_scale_channel(const cv::Mat& in, cv::Mat& out, int c, double k) {
  radial_scale_channel(in, out, c, k, 0, in.rows);
}

// BT.601 full-range YCbCr of 8-bit-scaled R,G,B (0..255), and back:
//   Y = 0.299 R + 0.587 G + 0.114 B, Cb = 128 + (B - Y) / 1.772, Cr = 128 + (R - Y) / 1.402.
struct Ycc {
  cv::Mat y, cb, cr;  // CV_32FC1
};
void to_ycc(const cv::Mat& bgr32, Ycc& out);  // CV_32FC3 B,G,R, 0..255
// Back to CV_32FC3 B,G,R, each value clamped to [0, 255].
void from_ycc(const Ycc& ycc, cv::Mat& bgr32);
// The same on rows [y0, y1) of buffers already of the right size and type.
void to_ycc_rows(const cv::Mat& bgr32, Ycc& out, int y0, int y1);
void from_ycc_rows(const Ycc& ycc, cv::Mat& bgr32, int y0, int y1);

// Chroma plane averaged over bw x bh blocks (a partial block at an odd edge averages the
// pixels it has), then upsampled back to w x h: nearest replicates each block; bilinear
// interpolates between block centres ((bw i + (bw-1)/2, bh j + (bh-1)/2)), replicated
// beyond the outer centres.
// `blocks` and `out` are the caller's buffers (reused when already of the right size);
// `out` must not be `plane`.
void subsample_chroma(const cv::Mat& plane, int bw, int bh, bool bilinear, cv::Mat& blocks, cv::Mat& out,
                      int threads = 1);
inline cv::Mat subsample_chroma(const cv::Mat& plane, int bw, int bh, bool bilinear) {
  cv::Mat blocks, out;
  subsample_chroma(plane, bw, bh, bilinear, blocks, out);
  return out;
}

// Buffers of isp_post_pass kept from frame to frame (a fresh full-frame float image per
// stage and frame costs more in page faults than the filtering itself).
struct IspScratch {
  cv::Mat img, blurred;   // CV_32FC3
  Ycc ycc;
  cv::Mat plane, blocks;  // CV_32FC1: a filtered chroma plane, the chroma blocks
};

// The ISP stages after the tone curve on CV_8UC3 B,G,R, in this order: sharpen, chroma
// denoise, YUV subsampling. Computed in float on 0..255, each stage clamped to
// [0, 255], rounded to 8 bits once at the end. Returns `bgr` itself when all are off.
cv::Mat isp_post_pass(const cv::Mat& bgr, const SharpenStage& sharpen, const ChromaDenoiseStage& chroma,
                      const YuvStage& yuv, IspScratch& scratch, int threads = 1);
inline cv::Mat isp_post_pass(const cv::Mat& bgr, const SharpenStage& sharpen, const ChromaDenoiseStage& chroma,
                             const YuvStage& yuv) {
  IspScratch scratch;
  return isp_post_pass(bgr, sharpen, chroma, yuv, scratch);
}

}  // namespace lfsim::sim::camera_detail
