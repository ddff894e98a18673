// Noise of the CMOS model, tested by its statistics.
//
// Every statistical check compares a sample statistic with its expectation within
// kSigmas = 4.5 standard errors. For a random seed one such check fails by chance with
// probability 6.8e-6 (two-sided normal tail at 4.5); this file makes 25 of them, so a
// false failure happens for about 1 seed in 5900. The seeds are fixed, so the suite is
// deterministic: a failure is a regression, not bad luck.
#include "camera/noise.hpp"
#include "camera/pipeline.hpp"
#include "camera_test_util.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace lfsim::sim {
namespace {

using namespace camera_detail;

constexpr double kSigmas = 4.5;

double normal_cdf(double z) { return 0.5 * std::erfc(-z / std::numbers::sqrt2); }

TEST(GaussianTable, InverseCdfIsAccurate) {
  for (double p : {1e-9, 1e-4, 0.02, 0.3, 0.5, 0.77, 0.999, 1 - 1e-7}) {
    SCOPED_TRACE(p);
    EXPECT_NEAR(normal_cdf(inverse_normal_cdf(p)), p, 1e-13 + 1e-10 * p);
  }
}

// The sampler's distribution is known exactly from its table: a flat density on each of
// kBins equal-probability bins. Integrating it gives its moments without sampling.
TEST(GaussianTable, ExactMomentsAndCdfError) {
  const float* q = GaussianTable::instance().edges();
  const int n = GaussianTable::kBins;
  double mean = 0, m2 = 0, max_body_err = 0;
  for (int i = 0; i < n; ++i) {
    const double a = q[i], b = q[i + 1];
    mean += 0.5 * (a + b) / n;
    m2 += (a * a + a * b + b * b) / 3.0 / n;
    if (i > 0 && i < n - 1) {
      // CDF of the sampler at the bin's midpoint vs the true one.
      const double mid = 0.5 * (a + b);
      max_body_err = std::max(max_body_err, std::abs((i + 0.5) / n - normal_cdf(mid)));
    }
  }
  EXPECT_NEAR(mean, 0.0, 1e-6);
  EXPECT_NEAR(m2, 1.0, 1e-6);  // float edges: rounding of 4096 quantiles
  EXPECT_LT(max_body_err, 2e-5);
  // The truncation point of the moment-matched outer bins (documented as 3.96 sigma).
  EXPECT_NEAR(q[0], -3.965, 2e-3);
  EXPECT_FLOAT_EQ(q[n], -q[0]);
}

TEST(CounterRng, SampleMomentsAndIndependence) {
  const float* edges = GaussianTable::instance().edges();
  const StreamKey key = stream_key(123, 4, Stream::kSensorNoise);
  const StreamKey next_frame = stream_key(123, 5, Stream::kSensorNoise);
  constexpr int kN = 1 << 20;
  double s = 0, s2 = 0, s4 = 0, lag1 = 0, frames = 0;
  float prev = gaussian(edges, counter_hash(key, 0));
  for (int i = 1; i <= kN; ++i) {
    const float z = gaussian(edges, counter_hash(key, static_cast<std::uint32_t>(i)));
    const float zf = gaussian(edges, counter_hash(next_frame, static_cast<std::uint32_t>(i)));
    s += z;
    s2 += double(z) * z;
    s4 += double(z) * z * z * z;
    lag1 += double(z) * prev;
    frames += double(z) * zf;
    prev = z;
  }
  const double n = kN;
  EXPECT_NEAR(s / n, 0.0, kSigmas / std::sqrt(n));
  EXPECT_NEAR(s2 / n, 1.0, kSigmas * std::sqrt(2.0 / n));
  EXPECT_NEAR(s4 / n, 3.0, kSigmas * std::sqrt(96.0 / n));  // Var(z^4) = 105 - 9
  // Neighbouring samples and the same sample of the next frame are uncorrelated.
  EXPECT_NEAR(lag1 / n, 0.0, kSigmas / std::sqrt(n));
  EXPECT_NEAR(frames / n, 0.0, kSigmas / std::sqrt(n));
}

// Flat field through the sensor pass alone: noise on, ADC off, so the raw samples are
// (electrons + read noise) / full well and their moments are known in closed form:
//   mean = lambda / FW, variance = (lambda + sigma_r^2) / FW^2,
//   Var(sample variance) ~ sigma^4 (2 + kappa) / n, kappa = lambda / (lambda + sigma_r^2)^2
// (the excess kurtosis of Poisson + Gaussian).
struct FlatCase {
  double lambda;  // e-, mean electrons
  double read_e;  // e- rms
};

class FlatFieldNoise : public ::testing::TestWithParam<FlatCase> {};

TEST_P(FlatFieldNoise, MeanAndVarianceWithinStandardErrors) {
  const FlatCase fc = GetParam();
  SensorParams p;
  p.response = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  p.bayer = false;
  p.noise = true;
  p.full_well_e = 6000.0f;
  p.read_noise_e = static_cast<float>(fc.read_e);
  p.saturate = true;
  p.adc = false;
  p.noise_key = stream_key(9, 1, Stream::kSensorNoise);
  p.poisson_key = stream_key(9, 1, Stream::kPoissonUniform);
  const float level = static_cast<float>(fc.lambda / p.full_well_e);
  const int w = 512, h = 512;
  const cv::Mat in = test::flat(w, h, level, level, level);
  const cv::Mat vig(h, w, CV_32FC1, cv::Scalar(1.0));
  RawStats stats;
  const cv::Mat raw = sensor_pass(in, vig, p, stats);
  double s = 0, s2 = 0;
  const double n = 3.0 * w * h;
  for (int y = 0; y < h; ++y) {
    const float* r = raw.ptr<float>(y);
    for (int i = 0; i < 3 * w; ++i) {
      const double e = double(r[i]) * p.full_well_e;  // back to electrons
      s += e;
      s2 += e * e;
    }
  }
  const double mean = s / n, var = s2 / n - mean * mean;
  const double var_true = fc.lambda + fc.read_e * fc.read_e;
  const double kappa = fc.lambda / (var_true * var_true);
  EXPECT_NEAR(mean, fc.lambda, kSigmas * std::sqrt(var_true / n));
  EXPECT_NEAR(var, var_true, kSigmas * var_true * std::sqrt((2.0 + kappa) / n));
}

INSTANTIATE_TEST_SUITE_P(Levels, FlatFieldNoise,
                         ::testing::Values(FlatCase{2.5, 0.0},      // exact Poisson, no read noise
                                           FlatCase{9.0, 3.0},      // exact Poisson + read noise
                                           FlatCase{16.0, 4.0},     // first mean on the Gaussian path
                                           FlatCase{400.0, 4.0},    //
                                           FlatCase{3000.0, 10.0},  // mid-scale
                                           FlatCase{0.0, 5.0}));    // black: read noise only

// The exact small-mean path is Poisson, not only in its first two moments.
TEST(FlatFieldNoise, SmallMeanIsPoisson) {
  SensorParams p;
  p.response = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  p.bayer = false;
  p.full_well_e = 1000.0f;
  p.read_noise_e = 0.0f;
  p.saturate = false;
  p.adc = false;
  p.noise_key = stream_key(3, 0, Stream::kSensorNoise);
  p.poisson_key = stream_key(3, 0, Stream::kPoissonUniform);
  const double lambda = 3.0;
  const int w = 256, h = 256;
  const float level = static_cast<float>(lambda / 1000.0);
  RawStats stats;
  const cv::Mat raw = sensor_pass(test::flat(w, h, level, level, level), cv::Mat(h, w, CV_32FC1, cv::Scalar(1.0)),
                                  p, stats);
  std::array<double, 8> counts{};
  for (int y = 0; y < h; ++y)
    for (int i = 0; i < 3 * w; ++i) {
      const double k = std::round(raw.ptr<float>(y)[i] * 1000.0);
      ASSERT_NEAR(raw.ptr<float>(y)[i] * 1000.0, k, 1e-3) << "electron counts are integers";
      if (k < 8) counts[static_cast<std::size_t>(k)] += 1;
    }
  const double n = 3.0 * w * h;
  double pk = std::exp(-lambda);
  for (int k = 0; k < 8; ++k) {
    SCOPED_TRACE(k);
    EXPECT_NEAR(counts[static_cast<std::size_t>(k)] / n, pk, kSigmas * std::sqrt(pk * (1 - pk) / n));
    pk *= lambda / (k + 1);
  }
}

}  // namespace
}  // namespace lfsim::sim
