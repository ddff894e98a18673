// A run shard's file of `lfsim stress --shard K/N` (DIR/shards/stress-K-of-N.json), read
// and merged as `lfsim stress-merge` does, then turned into the run's tables and report.
#include "lfsim/harness/stress.hpp"

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const lfsim::harness::StressShardFile f = lfsim::harness::parse_stress_shard(text, "stress-0-of-1.json");
    const lfsim::harness::StressResult r = lfsim::harness::merge_stress_shards({f});
    const std::string csv = lfsim::harness::stress_results_csv(r) + lfsim::harness::stress_transfer_csv(r);
    const std::string md = lfsim::harness::stress_report(r, f.options, f.seconds);
    if (md.empty() || csv.empty() || lfsim::harness::stress_summary(r, f.options, f.seconds).empty()) __builtin_trap();
  } catch (const std::invalid_argument&) {
    return 0;
  }
  return 0;
}
