// A literal-only DEFLATE encoder (RFC 1951) in a zlib wrapper (RFC 1950): one dynamic
// Huffman block per chunk of input, no LZ77 matching. On PNG-filtered camera images the
// sensor noise leaves almost no long matches, so Huffman coding of the filtered bytes
// gives nearly all of deflate's gain (within a few percent of zlib level 1) at a small
// fraction of its cost.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace lfsim::sim::dataset::detail {

// Appends the zlib stream of `data[0..size)` to `out`.
void zlib_huffman_only(const std::uint8_t* data, std::size_t size, std::vector<std::uint8_t>& out);

// Code lengths (<= max_bits) of a Huffman code for `freq` (0 = unused symbol). Exposed for tests.
std::vector<std::uint8_t> huffman_code_lengths(const std::vector<std::uint64_t>& freq, int max_bits);

}  // namespace lfsim::sim::dataset::detail
