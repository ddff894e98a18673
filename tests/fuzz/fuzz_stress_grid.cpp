// The grid file of `lfsim stress --grid FILE` (YAML or JSON), read onto the default
// options and validated, as the command does before it runs anything.
#include "lfsim/harness/stress.hpp"

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  lfsim::harness::StressOptions options;
  try {
    lfsim::harness::parse_stress_grid(text, "grid.yaml", options);
    lfsim::harness::validate(options);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  const lfsim::harness::StressGrid grid = options.resolved_grid();
  if (grid.casts.empty() || grid.angles.empty()) __builtin_trap();
  return 0;
}
