// The operator recording a scene's `leader_motion.operator_file` names (type: operator):
// parsed, then replayed, in both interpolations, at and between its samples.
#include "lfsim/sim/motion.hpp"

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace ls = lfsim::sim;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  ls::MotionConfig config;
  config.type = "operator";
  try {
    config.operator_samples = ls::parse_operator_csv(text, "fuzz.csv");
  } catch (const std::invalid_argument&) {
    return 0;
  }
  for (const char* interp : {"linear", "hold"}) {
    config.operator_interp = interp;
    const auto source = ls::make_motion_source(config, 1, ls::WorldConfig{});
    const double end = config.operator_samples.back().t;
    for (int i = 0; i <= 16; ++i) {
      const lfsim::Twist2 c = source->command(end * i / 15.0, lfsim::Pose2{}, lfsim::Twist2{});
      // Samples are bounded (|v| <= 5 m/s, |omega| <= 20 rad/s); the replay stays within them.
      if (!(std::abs(c.v) <= 5.0 && std::abs(c.omega) <= 20.0)) __builtin_trap();
    }
  }
  return 0;
}
