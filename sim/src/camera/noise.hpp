// Counter-based random numbers and fast Gaussian / Poisson samplers for the CMOS model.
//
// RNG scheme (counter-based: any sample of any frame is computable on its own, so a
// frame's noise depends only on (seed, frame), never on the frames captured before it):
//   keys  (k1, k2) = the two 32-bit halves of SplitMix64(SplitMix64(seed ^ stream) + frame)
//   value h(i)     = P(P(i + k1) ^ k2), i = the sample's index in the frame,
// with P = "lowbias32" (C. Wellons' integer hash, 2 multiplies, avalanche bias 0.17%).
// P is a bijection, so the samples of one frame are all distinct; the two rounds with
// independent keys make coincidences between frames as rare as between independent
// 32-bit draws (a shared key + i offset in one round would make frames shifted copies).
// 32-bit arithmetic so that the per-sample loop vectorises.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>

namespace lfsim::sim::camera_detail {

inline std::uint64_t mix64(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

constexpr std::uint64_t kGolden = 0x9E3779B97F4A7C15ull;

// Streams keep the draws of different uses independent.
enum class Stream : std::uint64_t { kSensorNoise = 0x6E6F697365ull, kPoissonUniform = 0x706F6973736Full };

struct StreamKey {
  std::uint32_t k1 = 0, k2 = 0;
};

inline StreamKey stream_key(std::uint64_t seed, std::uint64_t frame, Stream s) {
  const std::uint64_t k = mix64(mix64(seed ^ static_cast<std::uint64_t>(s)) + frame);
  return {static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(k >> 32)};
}

inline std::uint32_t lowbias32(std::uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352du;
  x ^= x >> 15;
  x *= 0x846ca68bu;
  x ^= x >> 16;
  return x;
}

inline std::uint32_t counter_hash(StreamKey key, std::uint32_t index) {
  return lowbias32(lowbias32(index + key.k1) ^ key.k2);
}

// Inverse of the standard normal CDF; Acklam's rational approximation refined by one
// Halley step on erfc, |error| < 1e-14 over (0, 1).
double inverse_normal_cdf(double p);

// Standard normal from 32 random bits, by a piecewise-linear inverse CDF: the top
// kBits bits pick one of 2^kBits equal-probability bins, the other 20 place the draw
// linearly between the bin's edge quantiles (a flat density inside each bin). The two
// outer bins, whose true range is unbounded, are flat on [-a, -3.4871] and its mirror,
// with a chosen so that the table's variance is exactly 1 (noise_test.cpp integrates
// the table): the tails are cut at a = 3.96 sigma (true mass beyond: 7.3e-5), the mean
// and variance are exact, and |CDF error| < 2e-5 everywhere. No branch, so the loop
// that calls it vectorises (gathers on AVX2).
class GaussianTable {
 public:
  static constexpr int kBits = 12;
  static constexpr int kBins = 1 << kBits;
  static constexpr int kFracBits = 32 - kBits;

  static const GaussianTable& instance();

  // Edge quantile i, i in [0, kBins]: Phi^-1(i / kBins) inside, the moment-matched
  // end points at 0 and kBins.
  const float* edges() const { return q_.data(); }

 private:
  GaussianTable();
  std::array<float, kBins + 1> q_{};
};

inline float gaussian(const float* edges, std::uint32_t bits32) {
  constexpr float kFracScale = 1.0f / static_cast<float>(1u << GaussianTable::kFracBits);
  // Signed indices and conversions: x86 gathers and int -> float conversions are signed.
  const int bin = static_cast<int>(bits32 >> GaussianTable::kFracBits);
  const float frac = static_cast<float>(static_cast<int>(bits32 & ((1u << GaussianTable::kFracBits) - 1u))) * kFracScale;
  return edges[bin] + (edges[bin + 1] - edges[bin]) * frac;
}

// Poisson(lambda) sampler. Exact inversion of the CDF for lambda < kPoissonExactBelow (using
// 32 uniform bits: resolution 2.3e-10 in probability); above it, the normal
// approximation lambda + sqrt(lambda) z, which has the exact mean and variance and drops
// the skewness 1/sqrt(lambda) (<= 0.25); its Kolmogorov distance to Poisson(lambda),
// compared at the half-integers (continuity correction), is 0.066 / sqrt(lambda):
// 0.0165 at the switch, 0.0066 at lambda = 100.
// The caller draws z; the sensor pass folds read noise into the same z.
constexpr double kPoissonExactBelow = 16.0;

inline double poisson_inversion(double lambda, std::uint32_t bits32) {
  const double u = (static_cast<double>(bits32) + 0.5) * (1.0 / 4294967296.0);
  double p = std::exp(-lambda);
  double cdf = p;
  int k = 0;
  while (u > cdf && k < 200) {
    ++k;
    p *= lambda / k;
    cdf += p;
  }
  return static_cast<double>(k);
}

}  // namespace lfsim::sim::camera_detail
