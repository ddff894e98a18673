// FNV-1a, 64 bit: the hash of the golden (determinism) tests. A regression guard, not a
// correctness check: each hashed output is also checked against an independent reference.
#pragma once

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>

namespace lfsim::test {

// The standard 64-bit offset basis, and the one the renderer's and the kinematic closed
// loop's stored hashes were recorded with (the standard value without its last digit).
// Either makes a sound hash; each golden test keeps the basis its stored value was made with.
constexpr std::uint64_t kFnvOffsetBasis = 0xcbf29ce484222325ull;  // 14695981039346656037
constexpr std::uint64_t kFnvOffsetBasisShort = 1469598103934665603ull;

struct Fnv1a {
  std::uint64_t h = kFnvOffsetBasis;
  void add(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      h ^= p[i];
      h *= 0x100000001b3ull;
    }
  }
  void add(double x) { add(&x, sizeof x); }
};

// Over a matrix's bytes (row by row, whatever its step).
inline std::uint64_t fnv1a(const cv::Mat& m, std::uint64_t basis = kFnvOffsetBasis) {
  const cv::Mat c = m.isContinuous() ? m : m.clone();
  Fnv1a f{basis};
  f.add(c.ptr<unsigned char>(), c.total() * c.elemSize());
  return f.h;
}

}  // namespace lfsim::test
