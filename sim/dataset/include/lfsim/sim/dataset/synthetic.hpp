// A procedural test-pattern sample source: a gradient with seeded sensor-like noise and a
// 2x2 red/green checker drawn at a pseudo-random place, with labels in the real label
// schema computed from the drawn geometry. It exercises the dataset output path (encoders,
// writers, checks) and its benchmarks without the renderer; it is not a scene render.
#pragma once

#include "lfsim/sim/dataset/sample.hpp"

#include <cstdint>

namespace lfsim::sim::dataset {

struct SyntheticSourceConfig {
  int width = 640;            // px
  int height = 480;           // px
  int noise_amplitude = 6;    // DN, uniform noise in [-a, a] added to every byte; typical 6
  std::uint64_t negative_every = 5;  // every n-th sample (index % n == n - 1) has no visible identifier; 0 = none
};

class SyntheticSampleSource final : public SampleSource {
 public:
  SyntheticSampleSource(SyntheticSourceConfig config, std::uint64_t seed);
  Sample make(std::uint64_t index) override;

 private:
  SyntheticSourceConfig config_;
  std::uint64_t seed_;
};

}  // namespace lfsim::sim::dataset
