// splitmix64 (Steele, Lea, Flood 2014): a counter-based mixer, so that any draw of any
// sample is a pure function of its key and never depends on the draws before it.
#pragma once

#include <cstdint>

namespace lfsim::sim::dataset {

inline std::uint64_t mix(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

}  // namespace lfsim::sim::dataset
