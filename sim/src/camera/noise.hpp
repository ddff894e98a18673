// Counter-based random numbers and fast Gaussian / Poisson samplers for the CMOS model.
//
// RNG scheme: the value for (seed, frame, stream, index) is the SplitMix64 output
// function (Steele, Lea, Flood 2014; the mixer of java.util.SplittableRandom) applied to
//   key(seed, frame, stream) + (index + 1) * 0x9E3779B97F4A7C15,
// where key = mix(mix(seed ^ stream constant) + frame) (both through the same mixer).
// That is the index-th output of a SplitMix64 stream started at `key`, which passes
// BigCrush; any pixel of any frame is computable on its own, so a frame's noise depends
// only on (seed, frame), never on the frames captured before it.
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

// Streams keep the draws of different stages independent.
enum class Stream : std::uint64_t { kSensorNoise = 0x6E6F697365ull };

inline std::uint64_t stream_key(std::uint64_t seed, std::uint64_t frame, Stream s) {
  return mix64(mix64(seed ^ static_cast<std::uint64_t>(s)) + frame);
}

inline std::uint64_t counter_hash(std::uint64_t key, std::uint64_t index) {
  return mix64(key + (index + 1) * kGolden);
}

// Inverse of the standard normal CDF; Acklam's rational approximation refined by one
// Halley step on erfc, |error| < 1e-14 over (0, 1).
double inverse_normal_cdf(double p);

// Standard normal from 32 random bits, by a piecewise-linear inverse CDF:
// the top kBits bits pick one of 2^kBits equal-probability bins, the next 20 bits place
// the draw linearly between the bin's quantiles. The two outermost bins (probability
// 2^-11 together) use the exact inverse CDF, so the tails are right out to 6.2 sigma.
// Approximation error: inside a bin the density is taken as flat; the resulting
// distribution has variance 1 - 2.4e-7 and |CDF error| < 1e-7 (tests/camera/noise_test.cpp
// computes both from the table exactly).
class GaussianTable {
 public:
  static constexpr int kBits = 12;
  static constexpr int kBins = 1 << kBits;

  static const GaussianTable& instance();

  // `bits32`: 32 uniform random bits.
  float operator()(std::uint32_t bits32) const {
    const std::uint32_t bin = bits32 >> (32 - kBits);
    const float frac = static_cast<float>(bits32 & ((1u << (32 - kBits)) - 1u)) * kFracScale;
    if (bin - 1u < static_cast<std::uint32_t>(kBins - 2)) {
      return q_[bin] + (q_[bin + 1] - q_[bin]) * frac;
    }
    return tail(bin, bits32);
  }

  // Quantile at bin edge i / kBins, i in [1, kBins - 1] (for tests).
  float quantile(int i) const { return q_[static_cast<std::size_t>(i)]; }

 private:
  GaussianTable();
  float tail(std::uint32_t bin, std::uint32_t bits32) const;

  static constexpr float kFracScale = 1.0f / static_cast<float>(1u << (32 - kBits));
  std::array<float, kBins + 1> q_{};
};

// Poisson(lambda) sampler. Exact inversion of the CDF for lambda < kExactBelow (using
// 32 uniform bits: resolution 2.3e-10 in probability); above it, the normal
// approximation lambda + sqrt(lambda) z, which has the exact mean and variance and drops
// the skewness 1/sqrt(lambda) (<= 0.25); its Kolmogorov distance to Poisson(lambda)
// with continuity is about 0.1 / sqrt(lambda) (<= 0.025 at the switch).
// The caller draws z; see CmosCamera's sensor pass, which folds read noise into the same z.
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
