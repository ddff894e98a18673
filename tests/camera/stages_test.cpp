// The stages of the CMOS model one by one, the presets, determinism and golden hashes.
#include "camera/pipeline.hpp"
#include "lfsim/core/angles.hpp"
#include "camera_test_util.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <set>

namespace lfsim::sim {
namespace {

using camera_detail::motion_blur;
using camera_detail::vignetting_map;

constexpr double kLevelTol = 1.0;  // 8-bit levels: the tone table rounds its index

// Largest absolute difference between two 8-bit images.
double max_diff(const cv::Mat& a, const cv::Mat& b) { return cv::norm(a, b, cv::NORM_INF); }

TEST(Ideal, IsTheSrgbEncodedClippedRadiance) {
  const cv::Mat in = test::reference_radiance();
  CmosCamera cam(cmos_preset("ideal"), 1);
  const cv::Mat out = cam.capture(in, 0.0, 0);
  ASSERT_EQ(out.type(), CV_8UC3);
  int worse = 0;
  for (int y = 0; y < in.rows; ++y)
    for (int x = 0; x < in.cols; ++x) {
      const cv::Vec3f r = in.at<cv::Vec3f>(y, x);
      const cv::Vec3b o = out.at<cv::Vec3b>(y, x);
      for (int c = 0; c < 3; ++c) {
        const double expect = 255.0 * test::srgb_encode(r[c]);
        if (std::abs(o[2 - c] - expect) > 0.5 + kLevelTol) ++worse;  // output is B,G,R
      }
    }
  EXPECT_EQ(worse, 0);
}

// A stage switched on with neutral parameters changes nothing.
TEST(Stages, NeutralStageIsIdentity) {
  const cv::Mat in = test::reference_radiance();
  const cv::Mat ideal = CmosCamera(cmos_preset("ideal"), 1).capture(in, 0.0, 0);
  struct Case {
    const char* name;
    void (*set)(CmosConfig&);
    double tol;
  };
  const Case cases[] = {
      {"exposure", [](CmosConfig& c) { c.exposure.enabled = true; }, 0.0},
      {"vignetting poly 0", [](CmosConfig& c) { c.vignetting = {true, "poly", 0.0, {0, 0, 0}}; }, 0.0},
      {"motion blur, no motion", [](CmosConfig& c) { c.motion_blur.enabled = true; }, 0.0},
      {"colour response identity",
       [](CmosConfig& c) { c.colour_response = {true, {1, 0, 0, 0, 1, 0, 0, 0, 1}}; }, 0.0},
      {"saturation", [](CmosConfig& c) { c.saturation.enabled = true; }, 0.0},
      {"white balance 1,1,1",
       [](CmosConfig& c) { c.white_balance = {true, "fixed", {1, 1, 1}, 4.0}; }, 0.0},
      {"ccm identity", [](CmosConfig& c) { c.ccm = {true, {1, 0, 0, 0, 1, 0, 0, 0, 1}}; }, 0.0},
      {"adc 16 bit", [](CmosConfig& c) { c.adc = {true, 16}; }, 1.0},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.name);
    CmosConfig c = cmos_preset("ideal");
    k.set(c);
    const cv::Mat out = CmosCamera(c, 1).capture(in, 0.0, 0);
    EXPECT_LE(max_diff(out, ideal), k.tol);
  }
}

TEST(Stages, DisabledStagesIgnoreTheirInputs) {
  const cv::Mat in = test::reference_radiance();
  CmosConfig c = cmos_preset("normal");
  c.motion_blur.enabled = false;
  const cv::Mat still = CmosCamera(c, 5).capture(in, 0.0, 0);
  const cv::Mat moving = CmosCamera(c, 5).capture(in, 0.0, 0, {12.0, -3.0});
  EXPECT_EQ(max_diff(still, moving), 0.0) << "motion blur off ignores ImageMotion";
  c.noise.enabled = false;
  EXPECT_EQ(max_diff(CmosCamera(c, 5).capture(in, 0.0, 0), CmosCamera(c, 6).capture(in, 0.0, 0)), 0.0)
      << "noise off: the seed does not matter";
}

TEST(Vignetting, Cos4AndPolyMatchTheirFormulasAtTheCorners) {
  const int w = 640, h = 480;
  const double cx = 319.5, cy = 239.5, r2 = cx * cx + cy * cy;
  const double f = 640 / (2 * std::tan(kPi / 6));
  const cv::Mat cos4 = vignetting_map({true, "cos4", 0.0, {}}, w, h);
  const double expect = 1.0 / std::pow(1 + r2 / (f * f), 2);
  for (auto [x, y] : {std::pair{0, 0}, {w - 1, 0}, {0, h - 1}, {w - 1, h - 1}}) {
    EXPECT_NEAR(cos4.at<float>(y, x), expect, 1e-6);
  }
  EXPECT_NEAR(expect, 0.4334, 1e-3);  // cos^4 of the 35.8 deg half-diagonal angle
  const cv::Mat poly = vignetting_map({true, "poly", 0.0, {-0.3, 0.05, 0.0}}, w, h);
  EXPECT_NEAR(poly.at<float>(0, 0), 1 - 0.3 + 0.05, 1e-6);  // rn = 1 at the corner
  EXPECT_NEAR(poly.at<float>(h - 1, w / 2), 1 - 0.3 * (cy * cy / r2) + 0.05 * std::pow(cy * cy / r2, 2), 1e-5);

  // Through the whole pipeline (linear output): corner / centre of a flat field.
  CmosConfig c = test::all_off();
  c.vignetting = {true, "cos4", 0.0, {}};
  const cv::Mat out = CmosCamera(c, 1).capture(test::flat(w, h, 0.8f, 0.8f, 0.8f), 0.0, 0);
  const double centre = out.at<cv::Vec3b>(240, 320)[1], corner = out.at<cv::Vec3b>(0, 0)[1];
  EXPECT_NEAR(centre, 204, 1);
  EXPECT_NEAR(corner / centre, expect, 1.0 / 204);
}

TEST(Saturation, ClipsAtFullWellBeforeGain) {
  camera_detail::SensorParams p;
  p.response = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  p.bayer = false;
  p.noise = false;
  p.adc = false;
  p.gain = 0.5f;
  const cv::Mat in = test::flat(8, 8, 1.6f, 0.4f, 1.0f);
  const cv::Mat vig(8, 8, CV_32FC1, cv::Scalar(1.0));
  camera_detail::RawStats stats;
  p.saturate = true;
  cv::Vec3f v = camera_detail::sensor_pass(in, vig, p, stats).at<cv::Vec3f>(3, 3);
  EXPECT_FLOAT_EQ(v[0], 0.5f);  // min(1.6, 1) * 0.5
  EXPECT_FLOAT_EQ(v[1], 0.2f);
  EXPECT_FLOAT_EQ(v[2], 0.5f);
  p.saturate = false;
  v = camera_detail::sensor_pass(in, vig, p, stats).at<cv::Vec3f>(3, 3);
  EXPECT_FLOAT_EQ(v[0], 0.8f);

  // A gray field far above full scale (even R and B in the vignetted corners), noise
  // on, comes out pure white.
  CmosConfig c = cmos_preset("normal");
  c.auto_exposure.enabled = false;
  const cv::Mat out = CmosCamera(c, 2).capture(test::flat(64, 48, 6.0f, 6.0f, 6.0f), 0.0, 0);
  EXPECT_EQ(cv::countNonZero(out.reshape(1) != 255), 0);
}

TEST(Adc, QuantisesToTwoToTheBitsLevels) {
  for (int bits : {4, 6, 10}) {
    SCOPED_TRACE(bits);
    camera_detail::SensorParams p;
    p.response = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    p.bayer = false;
    p.noise = false;
    p.adc = true;
    p.adc_bits = bits;
    const int w = 2048;
    cv::Mat ramp(1, w, CV_32FC3);
    for (int x = 0; x < w; ++x) ramp.at<cv::Vec3f>(0, x) = cv::Vec3f::all(1.2f * static_cast<float>(x) / static_cast<float>(w - 1) - 0.1f);
    camera_detail::RawStats stats;
    const cv::Mat raw = camera_detail::sensor_pass(cv::repeat(ramp, 2, 1), cv::Mat(2, w, CV_32FC1, cv::Scalar(1.0)),
                                                   p, stats);
    const double levels = (1 << bits) - 1;
    std::set<long> seen;
    for (int i = 0; i < 3 * w; ++i) {
      const double v = raw.ptr<float>(0)[i] * levels;
      ASSERT_NEAR(v, std::round(v), 1e-3);
      const double in = ramp.ptr<float>(0)[i];
      ASSERT_NEAR(v, std::round(std::clamp(in, 0.0, 1.0) * levels), 1e-3 + 1e-6 * levels) << in;
      seen.insert(std::lround(v));
    }
    EXPECT_EQ(seen.size(), static_cast<std::size_t>(1 << bits));
  }
}

TEST(Demosaic, FlatColourComesBackUnchanged) {
  CmosConfig c = test::all_off();
  c.bayer.enabled = true;
  c.adc.enabled = true;
  const cv::Mat out = CmosCamera(c, 1).capture(test::flat(37, 29, 0.2f, 0.5f, 0.7f), 0.0, 0);  // odd sizes
  const cv::Vec3b expect(179, 128, 51);  // B, G, R = round(255 * (0.7, 0.5, 0.2))
  for (int y = 0; y < out.rows; ++y)
    for (int x = 0; x < out.cols; ++x)
      for (int k = 0; k < 3; ++k) ASSERT_LE(std::abs(out.at<cv::Vec3b>(y, x)[k] - expect[k]), 1) << x << "," << y;
}

TEST(Demosaic, ReconstructsALinearRampExactlyInside) {
  // Bilinear interpolation is exact on a linear function wherever no border is involved.
  CmosConfig c = test::all_off();
  c.bayer.enabled = true;
  const int w = 64, h = 16;
  cv::Mat ramp(h, w, CV_32FC3);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const float fx = static_cast<float>(x);
      ramp.at<cv::Vec3f>(y, x) = {0.1f + 0.01f * fx, 0.2f + 0.005f * fx, 0.9f - 0.01f * fx};
    }
  const cv::Mat out = CmosCamera(c, 1).capture(ramp, 0.0, 0);
  for (int y = 1; y < h - 1; ++y)
    for (int x = 1; x < w - 1; ++x) {
      const cv::Vec3f r = ramp.at<cv::Vec3f>(y, x);
      const cv::Vec3b o = out.at<cv::Vec3b>(y, x);
      for (int k = 0; k < 3; ++k) ASSERT_NEAR(o[2 - k], 255.0 * r[k], 0.5 + 1e-3) << x << "," << y << " ch " << k;
    }
}

TEST(WhiteBalance, GrayWorldRemovesASensorCast) {
  CmosConfig c = test::all_off();
  c.bayer.enabled = true;
  c.colour_response = {true, {0.6, 0, 0, 0, 1.0, 0, 0, 0, 0.5}};
  const cv::Mat in = test::flat(64, 48, 0.4f, 0.4f, 0.4f);
  const cv::Scalar cast = cv::mean(CmosCamera(c, 1).capture(in, 0.0, 0));  // B, G, R
  EXPECT_NEAR(cast[2] / cast[1], 0.6, 0.01);
  EXPECT_NEAR(cast[0] / cast[1], 0.5, 0.01);
  c.white_balance = {true, "gray-world", {1, 1, 1}, 4.0};
  CmosCamera cam(c, 1);
  const cv::Scalar fixed = cv::mean(cam.capture(in, 0.0, 0));
  EXPECT_NEAR(fixed[2], fixed[1], kLevelTol);
  EXPECT_NEAR(fixed[0], fixed[1], kLevelTol);
  const auto gains = cam.last_parameters()["white_balance"]["gains"];
  EXPECT_NEAR(gains[0].get<double>(), 1 / 0.6, 1e-3);
  EXPECT_NEAR(gains[2].get<double>(), 1 / 0.5, 1e-3);
}

TEST(WhiteBalance, FixedWrongGainsGiveTheirChannelRatios) {
  CmosConfig c = test::all_off();
  c.bayer.enabled = true;
  c.white_balance = {true, "fixed", {0.8, 1.0, 1.25}, 4.0};
  const cv::Scalar m = cv::mean(CmosCamera(c, 1).capture(test::flat(64, 48, 0.5f, 0.5f, 0.5f), 0.0, 0));
  EXPECT_NEAR(m[2] / m[1], 0.8, 1.0 / 127);   // one level of G = 127.5
  EXPECT_NEAR(m[0] / m[1], 1.25, 1.0 / 127);
}

// The sensor pass blurs on the mosaic, fused with the colour response; it must agree with
// blurring the RGB image first and then sampling (the same linear maps, summed in another
// order), at every site, on odd and even sizes and in every direction.
TEST(MotionBlur, OnTheMosaicMatchesBlurringTheImageFirst) {
  constexpr double kRoundingTol = 1e-5;  // full scale: float sums of <= 30 terms reordered
  camera_detail::SensorParams p;
  p.response = {0.50f, 0.08f, 0.02f, 0.10f, 0.80f, 0.10f, 0.02f, 0.10f, 0.40f};
  p.exposure = 1.3f;
  p.noise = false;
  p.saturate = false;
  p.adc = false;
  const std::pair<double, double> motions[] = {{4.0, 1.0}, {-3.5, 6.2}, {7.0, -7.0}, {1.2, 0.0}, {0.0, -2.0}, {13.0, 2.0}};
  for (const cv::Size size : {cv::Size(160, 120), cv::Size(37, 23)}) {
    const cv::Mat in = test::reference_radiance(size.width, size.height);
    const cv::Mat vig = vignetting_map(VignettingStage{}, size.width, size.height);
    for (const auto& [du, dv] : motions) {
      SCOPED_TRACE(testing::Message() << size << " motion " << du << ", " << dv);
      p.blur_du_px = du;
      p.blur_dv_px = dv;
      camera_detail::RawStats fused_stats, ref_stats;
      const cv::Mat fused = camera_detail::sensor_pass(in, vig, p, fused_stats);
      camera_detail::SensorParams still = p;
      still.blur_du_px = still.blur_dv_px = 0;
      const cv::Mat ref = camera_detail::sensor_pass(motion_blur(in, du, dv), vig, still, ref_stats);
      ASSERT_EQ(fused.size(), ref.size());
      EXPECT_LT(cv::norm(fused, ref, cv::NORM_INF), kRoundingTol);
      EXPECT_GT(cv::norm(fused, camera_detail::sensor_pass(in, vig, still, ref_stats), cv::NORM_INF), 0.01)
          << "the blur changes the mosaic";
    }
  }
}

TEST(MotionBlur, SpreadsAnImpulseEvenlyAlongThePath) {
  cv::Mat in(21, 101, CV_32FC3, cv::Scalar::all(0));
  in.col(50).setTo(cv::Scalar::all(1.0));
  const cv::Mat h = motion_blur(in, 5.0, 0.0);
  for (int x = 44; x <= 56; ++x) {
    const float expect = (x >= 48 && x <= 52) ? 0.2f : 0.0f;
    EXPECT_NEAR(h.at<cv::Vec3f>(10, x)[1], expect, 1e-6) << x;
  }
  // Vertical: a row impulse.
  cv::Mat in2(41, 31, CV_32FC3, cv::Scalar::all(0));
  in2.row(20).setTo(cv::Scalar::all(1.0));
  const cv::Mat v = motion_blur(in2, 0.0, -4.0);  // even length: half weights at the ends
  EXPECT_NEAR(v.at<cv::Vec3f>(18, 15)[0], 0.125, 1e-6);
  EXPECT_NEAR(v.at<cv::Vec3f>(20, 15)[0], 0.25, 1e-6);
  EXPECT_NEAR(v.at<cv::Vec3f>(22, 15)[0], 0.125, 1e-6);
  // Diagonal: energy is preserved away from the borders, and a flat field stays flat.
  cv::Mat dot(41, 41, CV_32FC3, cv::Scalar::all(0));
  dot.at<cv::Vec3f>(20, 20) = {1, 1, 1};
  EXPECT_NEAR(cv::sum(motion_blur(dot, 6.0, 2.5))[0], 1.0, 1e-5);
  const cv::Mat flat = motion_blur(test::flat(20, 20, 0.3f, 0.3f, 0.3f), 7.0, 7.0);
  EXPECT_NEAR(cv::norm(flat - cv::Scalar::all(0.3), cv::NORM_INF), 0.0, 1e-6);
  // Shorter than a pixel: no blur.
  EXPECT_EQ(motion_blur(in, 0.6, 0.2).data, in.data);
}

TEST(MotionBlur, ScalesWithTheActualExposureTime) {
  CmosConfig c = test::all_off();
  c.exposure = {true, 0.5, 1.0, 2.0};  // half the time, twice the light: same level
  c.motion_blur.enabled = true;
  CmosCamera cam(c, 1);
  cam.capture(test::flat(32, 32, 0.2f, 0.2f, 0.2f), 0.0, 0, {8.0, -2.0});
  EXPECT_DOUBLE_EQ(cam.last_parameters()["motion_blur"]["du_px"].get<double>(), 4.0);
  EXPECT_DOUBLE_EQ(cam.last_parameters()["motion_blur"]["dv_px"].get<double>(), -1.0);
}

// A step in illumination: the frame of the step is metered at about 4x the target
// (over-exposed), later frames converge with the first-order lag.
TEST(AutoExposure, StepChangeMisexposesAFewFramesThenConverges) {
  CmosConfig c = cmos_preset("normal");
  const double target = c.auto_exposure.target, tau = c.auto_exposure.time_constant_s, dt = 1.0 / 30;
  CmosCamera cam(c, 3);
  const cv::Mat dim = test::flat(80, 60, 0.1f, 0.1f, 0.1f), bright = test::flat(80, 60, 0.4f, 0.4f, 0.4f);
  std::vector<double> meter;
  for (int k = 0; k < 80; ++k) {
    cam.capture(k < 20 ? dim : (k < 50 ? bright : dim), k * dt, static_cast<std::uint64_t>(k));
    meter.push_back(cam.last_parameters()["auto_exposure"]["metered_mean"].get<double>());
  }
  EXPECT_NEAR(meter[19] / target, 1.0, 0.03) << "settled before the step";
  EXPECT_NEAR(meter[20] / target, 4.0, 0.15) << "the step's frame keeps the old exposure";
  // Each frame removes a fraction 1 - exp(-dt / tau) of the log error.
  const double decay = std::exp(-dt / tau);
  for (int k = 21; k < 25; ++k) {
    SCOPED_TRACE(k);
    EXPECT_NEAR(std::log(meter[k] / target), decay * std::log(meter[k - 1] / target), 0.02);
  }
  int over = 0;
  for (int k = 20; k < 50; ++k) over += meter[k] > 1.25 * target;
  EXPECT_GE(over, 3);
  EXPECT_LE(over, 12);
  EXPECT_NEAR(meter[49] / target, 1.0, 0.03) << "converged";
  // Back to dim light: under-exposed, then recovered (the gain goes up).
  EXPECT_NEAR(meter[50] / target, 0.25, 0.02);
  EXPECT_NEAR(meter[79] / target, 1.0, 0.03);
}

TEST(Jpeg, ChangesBytesWithinTolerance) {
  const cv::Mat in = test::reference_radiance();
  CmosConfig c = cmos_preset("normal");
  const cv::Mat plain = CmosCamera(c, 4).capture(in, 0.0, 0);
  c.jpeg = {true, 85};
  const cv::Mat jpeg = CmosCamera(c, 4).capture(in, 0.0, 0);
  ASSERT_EQ(jpeg.size(), plain.size());
  ASSERT_EQ(jpeg.type(), CV_8UC3);
  EXPECT_GT(max_diff(plain, jpeg), 0.0);
  const double psnr = cv::PSNR(plain, jpeg);
  EXPECT_GT(psnr, 30.0);  // quality 85 on a noisy frame: typically 33-36 dB
  c.jpeg.quality = 20;
  EXPECT_LT(cv::PSNR(plain, CmosCamera(c, 4).capture(in, 0.0, 0)), psnr) << "lower quality, more error";
}

TEST(Determinism, SameSeedAndFrameGiveSameBytesWhateverCameBefore) {
  const cv::Mat in = test::reference_radiance();
  CmosConfig c = cmos_preset("normal");
  c.auto_exposure.enabled = false;  // the only history-dependent stage
  CmosCamera a(c, 11), b(c, 11), other_seed(c, 12);
  for (int k = 0; k < 5; ++k) a.capture(in, k / 30.0, static_cast<std::uint64_t>(k));
  const cv::Mat a5 = a.capture(in, 5 / 30.0, 5);
  const cv::Mat b5 = b.capture(in, 5 / 30.0, 5);
  EXPECT_EQ(test::fnv1a(a5), test::fnv1a(b5));
  EXPECT_NE(test::fnv1a(a5), test::fnv1a(b.capture(in, 6 / 30.0, 6))) << "another frame, other noise";
  EXPECT_NE(test::fnv1a(a5), test::fnv1a(other_seed.capture(in, 5 / 30.0, 5))) << "another seed, other noise";
}

// Golden hashes of the reference input, one per preset (seed 7, frame 3, a small motion).
// A change here means the model's output changed: update the value only on purpose.
TEST(Golden, HashPerPreset) {
  const std::pair<const char*, std::uint64_t> golden[] = {
      {"ideal", 0x85c8e38bc4f023bdull},      {"normal", 0xa3694ac2ba24b2f5ull},
      {"green-cast", 0xf9a568a85978b46cull}, {"weak-light", 0xc52287c386ee4ffbull},
      {"bright-light", 0xc9eaa93539d17b3eull}};
  const cv::Mat in = test::reference_radiance();
  for (const auto& [name, hash] : golden) {
    SCOPED_TRACE(name);
    CmosCamera cam(cmos_preset(name), 7);
    const cv::Mat out = cam.capture(in, 0.1, 3, {2.0, 0.5});
    EXPECT_EQ(test::fnv1a(out), hash) << std::hex << "0x" << test::fnv1a(out) << "ull";
  }
}

// The paper's four conditions, on a gray patch.
TEST(Presets, ProduceTheirIntendedEffect) {
  const cv::Mat gray = test::flat(160, 120, 0.3f, 0.3f, 0.3f);
  const cv::Rect centre(40, 30, 80, 60);
  auto capture = [&](const char* preset) { return CmosCamera(cmos_preset(preset), 9).capture(gray, 0.0, 0); };
  const cv::Mat normal = capture("normal");
  const cv::Scalar n = test::mean_bgr(normal, centre);
  EXPECT_NEAR(n[1] / n[2], 1.0, 0.02) << "normal: gray stays gray";
  EXPECT_NEAR(n[1] / n[0], 1.0, 0.02);

  const cv::Scalar g = test::mean_bgr(capture("green-cast"), centre);
  EXPECT_GT(g[1] / g[2], 1.12) << "green-cast: G/R up (1.45 linear, about 1.18 in sRGB)";
  EXPECT_GT(g[1] / g[0], 1.12);

  cv::Scalar mean_n, sd_n, mean_w, sd_w;
  cv::meanStdDev(normal(centre).reshape(1), mean_n, sd_n);
  cv::meanStdDev(capture("weak-light")(centre).reshape(1), mean_w, sd_w);
  EXPECT_LT(mean_w[0], 0.8 * mean_n[0]) << "weak-light: darker";
  EXPECT_GT(sd_w[0] / mean_w[0], 1.5 * sd_n[0] / mean_n[0]) << "weak-light: noisier";

  const cv::Mat ref = test::reference_radiance();
  auto clipped = [&](const char* preset) {
    const cv::Mat out = CmosCamera(cmos_preset(preset), 9).capture(ref, 0.0, 0);
    return cv::countNonZero(out.reshape(1) == 255) / static_cast<double>(out.total() * 3);
  };
  const double bright = clipped("bright-light"), normal_clipped = clipped("normal");
  EXPECT_GT(bright, 0.15) << "bright-light: highlights clip";
  EXPECT_LT(normal_clipped, bright / 3) << normal_clipped;
}

TEST(Schedule, GreenCastRampsInPartWay) {
  CmosConfig c = cmos_preset("normal");
  c.auto_exposure.enabled = false;
  CmosEvent e;
  e.t = 12.0;
  e.ramp_s = 2.0;
  e.set_white_balance_gains = true;
  e.white_balance_gains = {1.15, 1.0, 1.35};
  c.schedule.push_back(e);
  CmosCamera cam(c, 1);
  const cv::Mat gray = test::flat(64, 48, 0.3f, 0.3f, 0.3f);
  auto g_over_r = [&](double t) {
    const cv::Scalar m = cv::mean(cam.capture(gray, t, static_cast<std::uint64_t>(t * 30)));
    return m[1] / m[2];
  };
  const double before = g_over_r(11.0), mid = g_over_r(13.0), after = g_over_r(14.5);
  EXPECT_NEAR(before, 1.0, 0.02);
  EXPECT_GT(mid, before + 0.03);
  EXPECT_GT(after, mid + 0.03);
  EXPECT_NEAR(cam.last_parameters()["white_balance"]["gains"][0].get<double>(), 1.15, 1e-9);
}

TEST(Config, DefaultsAreTheNormalPresetAndValidate) {
  EXPECT_EQ(to_json(CmosConfig{}), to_json(cmos_preset("normal")));
  for (const auto& name : cmos_preset_names()) {
    SCOPED_TRACE(name);
    EXPECT_NO_THROW(validate(cmos_preset(name)));
    EXPECT_EQ(cmos_preset(name).preset, name);
  }
  // The default CCM undoes the default sensor's cross-talk once white-balanced.
  const CmosConfig c;
  cv::Matx33d m(c.colour_response.matrix.data()), ccm(c.ccm.matrix.data());
  for (int r = 0; r < 3; ++r) {
    const double sum = m(r, 0) + m(r, 1) + m(r, 2);
    for (int k = 0; k < 3; ++k) m(r, k) /= sum;
    EXPECT_NEAR(c.white_balance.gains[static_cast<std::size_t>(r)], 1.0 / sum, 1e-4);
  }
  const cv::Matx33d prod = ccm * m;
  EXPECT_LT(cv::norm(prod - cv::Matx33d::eye(), cv::NORM_INF), 1e-5);
}

TEST(Config, BadValuesAreRejected) {
  CmosConfig c;
  c.adc.bits = 3;
  try {
    CmosCamera cam(c, 1);
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("cmos.adc.bits"), std::string::npos) << e.what();
  }
  try {
    cmos_preset("sepia");
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'sepia'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("green-cast"), std::string::npos) << e.what();
  }
  CmosCamera cam(CmosConfig{}, 1);
  EXPECT_THROW(cam.capture(cv::Mat(10, 10, CV_8UC3), 0.0, 0), std::invalid_argument);
}

TEST(Labels, LastParametersHoldTheEffectiveValues) {
  CmosCamera cam(cmos_preset("green-cast"), 21);
  EXPECT_TRUE(cam.last_parameters().is_null());
  cam.capture(test::reference_radiance(), 0.5, 15, {3.0, 0.0});
  const nlohmann::json j = cam.last_parameters();
  EXPECT_EQ(j["preset"], "green-cast");
  EXPECT_EQ(j["frame"], 15);
  EXPECT_EQ(j["seed"], 21);
  EXPECT_EQ(j["white_balance"]["mode"], "fixed");
  EXPECT_DOUBLE_EQ(j["white_balance"]["gains"][2].get<double>(), 1.35);
  EXPECT_GT(j["exposure"]["time_scale"].get<double>(), 0.0);
  EXPECT_TRUE(j["motion_blur"].contains("du_px"));
  EXPECT_TRUE(j["noise"]["enabled"].get<bool>());
}

}  // namespace
}  // namespace lfsim::sim
