// core::Shard: the one K/N parser behind every --shard, and the split it defines.
#include "lfsim/core/shard.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using lfsim::core::kMaxShards;
using lfsim::core::parse_shard;
using lfsim::core::Shard;

std::string error_of(const std::string& text) {
  try {
    parse_shard(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(Shard, ParsesKOfN) {
  const Shard s = parse_shard("1/3");
  EXPECT_EQ(s.index, 1u);
  EXPECT_EQ(s.count, 3u);
  EXPECT_EQ(parse_shard("0/1").count, 1u);
  EXPECT_EQ(parse_shard("9999/10000").index, 9999u);
}

TEST(Shard, RefusesWhatIsNotAShardSayingWhy) {
  const std::string allowed = "expected K/N with integers 0 <= K < N <= 10000";
  EXPECT_EQ(error_of("3"), "--shard '3': " + allowed);
  EXPECT_EQ(error_of("x/2"), "--shard 'x/2': " + allowed);
  EXPECT_EQ(error_of("-1/2"), "--shard '-1/2': " + allowed);
  EXPECT_EQ(error_of("1/2/3"), "--shard '1/2/3': " + allowed);
  EXPECT_EQ(error_of("/2"), "--shard '/2': " + allowed);
  EXPECT_EQ(error_of("1/"), "--shard '1/': " + allowed);
  EXPECT_EQ(error_of(" 1/2"), "--shard ' 1/2': " + allowed);
  EXPECT_EQ(error_of("99999999999999999999/2"), "--shard '99999999999999999999/2': " + allowed);
  EXPECT_EQ(error_of("2/2"), "--shard '2/2': K = 2 not below N = 2; " + allowed);
  EXPECT_EQ(error_of("0/0"), "--shard '0/0': N = 0 out of range (allowed 1..10000); " + allowed);
  EXPECT_EQ(error_of("0/10001"), "--shard '0/10001': N = 10001 out of range (allowed 1..10000); " + allowed);
  try {
    parse_shard("5", "shards file");
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("shards file '5': ", 0), 0u) << e.what();
  }
}

// The N shards own every unit exactly once.
TEST(Shard, TheShardsOfNOwnEveryUnitOnce) {
  for (const std::uint64_t n : {1u, 2u, 3u, 7u}) {
    std::vector<int> owners(50, 0);
    for (std::uint64_t k = 0; k < n; ++k)
      for (std::uint64_t u = 0; u < owners.size(); ++u) owners[u] += Shard{k, n}.owns(u) ? 1 : 0;
    for (std::size_t u = 0; u < owners.size(); ++u) EXPECT_EQ(owners[u], 1) << "unit " << u << " of N = " << n;
  }
  EXPECT_TRUE(lfsim::core::shard_problem(0, kMaxShards).empty());
  EXPECT_FALSE(lfsim::core::shard_problem(0, kMaxShards + 1).empty());
}

}  // namespace
