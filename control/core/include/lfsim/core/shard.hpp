// Splitting one job over processes or machines, and how many threads one process runs:
// the one definition that `lfsim dataset`, `lfsim stress` and `lfsim campaign`, their merge
// steps and the Slurm arrays all use (docs/scaling.md).
#pragma once

#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

namespace lfsim::core {

// At most this many shards (N of K/N): one Slurm array task each, and Slurm's default
// MaxArraySize is 1001; a merge step looks for every one of them.
inline constexpr std::uint64_t kMaxShards = 10000;

// At most this many worker threads in one process (--jobs).
inline constexpr unsigned kMaxJobs = 1024;

// Shard K of N: the part of a job that makes the units u (samples, tar files, stress cell
// groups, campaign runs) with u % N == K. The N shards together make every unit exactly
// once, and the merged result equals one unsharded run's.
struct Shard {
  std::uint64_t index = 0;  // K, 0 <= K < N
  std::uint64_t count = 1;  // N, 1 <= N <= kMaxShards

  bool owns(std::uint64_t unit) const { return unit % count == index; }
};

// Why `index`/`count` is not a shard, or empty when it is one.
inline std::string shard_problem(std::uint64_t index, std::uint64_t count) {
  if (count < 1 || count > kMaxShards)
    return "N = " + std::to_string(count) + " out of range (allowed 1.." + std::to_string(kMaxShards) + ")";
  if (index >= count) return "K = " + std::to_string(index) + " not below N = " + std::to_string(count);
  return {};
}

// Parses "K/N" (decimal integers, 0 <= K < N <= kMaxShards). Throws std::invalid_argument
// "OPTION 'TEXT': ..." saying what is wrong and what is allowed.
inline Shard parse_shard(std::string_view text, std::string_view option = "--shard") {
  const std::string head = std::string(option) + " '" + std::string(text) + "': ";
  const std::string allowed = "expected K/N with integers 0 <= K < N <= " + std::to_string(kMaxShards);
  const auto number = [&](std::string_view part) {
    // Seven digits cannot overflow and already exceed kMaxShards.
    if (part.empty() || part.size() > 7 || part.find_first_not_of("0123456789") != std::string_view::npos)
      throw std::invalid_argument(head + allowed);
    std::uint64_t v = 0;
    for (const char c : part) v = v * 10 + static_cast<std::uint64_t>(c - '0');
    return v;
  };
  const std::size_t slash = text.find('/');
  if (slash == std::string_view::npos) throw std::invalid_argument(head + allowed);
  const Shard s{number(text.substr(0, slash)), number(text.substr(slash + 1))};
  if (const std::string problem = shard_problem(s.index, s.count); !problem.empty())
    throw std::invalid_argument(head + problem + "; " + allowed);
  return s;
}

}  // namespace lfsim::core
