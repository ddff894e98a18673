// splitmix64 (Steele, Lea, Flood 2014): a counter-based mixer, so that a draw keyed by a
// counter is a pure function of its key and never depends on the draws before it, and the
// same on every platform (unlike std::uniform_real_distribution).
#pragma once

#include <cstdint>

namespace lfsim {

// The splitmix64 output for counter `x`.
inline std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// Uniform in [0, 1) from the top 53 bits of a 64-bit draw.
inline double unit_interval(std::uint64_t bits) { return static_cast<double>(bits >> 11) * 0x1.0p-53; }

// A splitmix64 stream: next() advances the counter by the golden-ratio increment and mixes
// it, the generator of the original paper.
class SplitMix64 {
 public:
  explicit SplitMix64(std::uint64_t state) : state_(state) {}
  std::uint64_t next() {
    const std::uint64_t x = state_;
    state_ += 0x9e3779b97f4a7c15ULL;
    return splitmix64(x);
  }
  double uniform() { return unit_interval(next()); }  // in [0, 1)

 private:
  std::uint64_t state_;
};

}  // namespace lfsim
