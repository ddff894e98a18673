#include "huffman_deflate.hpp"

#include <libdeflate.h>

#include <algorithm>
#include <array>
#include <queue>
#include <stdexcept>

namespace lfsim::sim::dataset::detail {
namespace {

// Input bytes per DEFLATE block: small enough that each block's code follows local
// statistics, large enough that the ~140-byte code description stays negligible.
constexpr std::size_t kBlockBytes = std::size_t{1} << 17;
constexpr int kMaxBits = 15;  // RFC 1951 3.2.7: literal/length codes are at most 15 bits
constexpr int kEndOfBlock = 256;
constexpr int kNumLitLen = 257;  // literals 0..255 and end-of-block; no length codes

// Writes into a buffer sized in advance (the caller's bound), 32 bits at a time.
class BitWriter {
 public:
  explicit BitWriter(std::uint8_t* out) : out_(out) {}
  // DEFLATE packs bits from the least significant end (RFC 1951 3.1.1). `count` <= 32.
  void put(std::uint32_t bits, int count) {
    acc_ |= static_cast<std::uint64_t>(bits) << fill_;
    fill_ += count;
    if (fill_ >= 32) spill();
  }
  // Up to two codes of <= 15 bits each without a spill check (fill_ < 32 on entry).
  void put2(std::uint32_t bits_a, int count_a, std::uint32_t bits_b, int count_b) {
    acc_ |= static_cast<std::uint64_t>(bits_a) << fill_;
    fill_ += count_a;
    acc_ |= static_cast<std::uint64_t>(bits_b) << fill_;
    fill_ += count_b;
    if (fill_ >= 32) spill();
  }
  // Pads to a byte boundary; returns the bytes written.
  std::size_t finish() {
    while (fill_ > 0) {
      *out_++ = static_cast<std::uint8_t>(acc_);
      acc_ >>= 8;
      fill_ -= 8;
    }
    fill_ = 0;
    acc_ = 0;
    return static_cast<std::size_t>(out_ - start_);
  }
  void set_start() { start_ = out_; }

 private:
  void spill() {
    const auto low = static_cast<std::uint32_t>(acc_);
    for (int i = 0; i < 4; ++i) out_[i] = static_cast<std::uint8_t>(low >> (8 * i));
    out_ += 4;
    acc_ >>= 32;
    fill_ -= 32;
  }
  std::uint8_t* out_;
  std::uint8_t* start_ = nullptr;
  std::uint64_t acc_ = 0;
  int fill_ = 0;
};

std::uint32_t reverse_bits(std::uint32_t code, int len) {
  std::uint32_t r = 0;
  for (int i = 0; i < len; ++i) {
    r = (r << 1) | (code & 1u);
    code >>= 1;
  }
  return r;
}

// Canonical codes from lengths (RFC 1951 3.2.2), bit-reversed because Huffman codes
// are sent most significant bit first into an LSB-first stream.
std::vector<std::uint32_t> canonical_codes(const std::vector<std::uint8_t>& lens) {
  std::array<std::uint32_t, kMaxBits + 2> count{}, next{};
  for (auto l : lens) ++count[l];
  count[0] = 0;
  std::uint32_t code = 0;
  for (int bits = 1; bits <= kMaxBits; ++bits) {
    code = (code + count[static_cast<std::size_t>(bits - 1)]) << 1;
    next[static_cast<std::size_t>(bits)] = code;
  }
  std::vector<std::uint32_t> codes(lens.size(), 0);
  for (std::size_t s = 0; s < lens.size(); ++s)
    if (lens[s] != 0) codes[s] = reverse_bits(next[lens[s]]++, lens[s]);
  return codes;
}

void write_block(const std::uint8_t* data, std::size_t size, bool last, BitWriter& bw) {
  // Four histograms break the store-to-load dependency on runs of equal bytes.
  std::array<std::array<std::uint32_t, 256>, 4> h{};
  std::size_t k = 0;
  for (; k + 4 <= size; k += 4) {
    ++h[0][data[k]];
    ++h[1][data[k + 1]];
    ++h[2][data[k + 2]];
    ++h[3][data[k + 3]];
  }
  for (; k < size; ++k) ++h[0][data[k]];
  std::vector<std::uint64_t> freq(kNumLitLen, 0);
  for (std::size_t sym = 0; sym < 256; ++sym) freq[sym] = std::uint64_t{h[0][sym]} + h[1][sym] + h[2][sym] + h[3][sym];
  freq[kEndOfBlock] = 1;
  const std::vector<std::uint8_t> lens = huffman_code_lengths(freq, kMaxBits);
  const std::vector<std::uint32_t> codes = canonical_codes(lens);

  bw.put(last ? 1u : 0u, 1);  // BFINAL
  bw.put(2u, 2);              // BTYPE = 10: dynamic Huffman codes
  bw.put(kNumLitLen - 257, 5);  // HLIT
  bw.put(1, 5);               // HDIST: two distance codes of length 1 (a complete, unused code)
  bw.put(19 - 4, 4);          // HCLEN: all 19 code-length code lengths follow
  // The code-length alphabet: symbols 0..15 (a literal code length) each get a 4-bit
  // code, a complete code; the repeat symbols 16..18 are unused. Lengths are sent in
  // the RFC's permuted order 16,17,18,0,8,7,9,6,10,5,11,4,12,3,13,2,14,1,15.
  static constexpr int kOrder[19] = {16, 17, 18, 0, 8, 7, 9, 6, 10, 5, 11, 4, 12, 3, 13, 2, 14, 1, 15};
  for (int sym : kOrder) bw.put(sym <= 15 ? 4u : 0u, 3);
  // With all lengths 4, symbol s has canonical code s, sent bit-reversed.
  for (auto l : lens) bw.put(reverse_bits(l, 4), 4);
  bw.put(reverse_bits(1, 4), 4);  // distance code 0: length 1
  bw.put(reverse_bits(1, 4), 4);  // distance code 1: length 1

  // code | length << 16 in one table: one load per input byte.
  std::array<std::uint32_t, 256> table;
  for (std::size_t sym = 0; sym < 256; ++sym) table[sym] = codes[sym] | (std::uint32_t{lens[sym]} << 16);
  std::size_t i = 0;
  for (; i + 2 <= size; i += 2) {
    const std::uint32_t a = table[data[i]], b = table[data[i + 1]];
    bw.put2(a & 0xffffu, static_cast<int>(a >> 16), b & 0xffffu, static_cast<int>(b >> 16));
  }
  for (; i < size; ++i) bw.put(table[data[i]] & 0xffffu, static_cast<int>(table[data[i]] >> 16));
  bw.put(codes[kEndOfBlock], lens[kEndOfBlock]);
}

}  // namespace

std::vector<std::uint8_t> huffman_code_lengths(const std::vector<std::uint64_t>& freq_in,
                                               int max_bits) {
  std::vector<std::uint64_t> freq = freq_in;
  const std::size_t n = freq.size();
  std::vector<std::uint8_t> lens(n, 0);
  std::size_t used = 0;
  for (auto f : freq) used += f != 0;
  if (used == 0) return lens;
  if (used == 1) {
    for (std::size_t s = 0; s < n; ++s)
      if (freq[s] != 0) lens[s] = 1;
    return lens;
  }
  // Huffman's algorithm; if the deepest leaf exceeds max_bits, flatten the
  // frequencies (halve, keeping non-zero ones non-zero) and rebuild. Each halving
  // loses little, and for 257 symbols it terminates within a few rounds.
  for (;;) {
    struct Node {
      std::uint64_t weight;
      int index;
    };
    auto cmp = [](const Node& a, const Node& b) {
      return a.weight != b.weight ? a.weight > b.weight : a.index > b.index;
    };
    std::priority_queue<Node, std::vector<Node>, decltype(cmp)> heap(cmp);
    std::vector<int> parent(2 * n, -1);
    int next = static_cast<int>(n);
    for (std::size_t s = 0; s < n; ++s)
      if (freq[s] != 0) heap.push({freq[s], static_cast<int>(s)});
    while (heap.size() > 1) {
      const Node a = heap.top();
      heap.pop();
      const Node b = heap.top();
      heap.pop();
      parent[static_cast<std::size_t>(a.index)] = next;
      parent[static_cast<std::size_t>(b.index)] = next;
      heap.push({a.weight + b.weight, next++});
    }
    int deepest = 0;
    for (std::size_t s = 0; s < n; ++s) {
      if (freq[s] == 0) continue;
      int depth = 0;
      for (int p = parent[s]; p != -1; p = parent[static_cast<std::size_t>(p)]) ++depth;
      lens[s] = static_cast<std::uint8_t>(std::min(depth, 255));
      deepest = std::max(deepest, depth);
    }
    if (deepest <= max_bits) return lens;
    for (auto& f : freq)
      if (f != 0) f = (f >> 1) | 1u;
  }
}

void zlib_huffman_only(const std::uint8_t* data, std::size_t size, std::vector<std::uint8_t>& out) {
  out.push_back(0x78);  // CMF: deflate, 32 KiB window
  out.push_back(0x01);  // FLG: fastest, no dictionary; 0x7801 % 31 == 0 (RFC 1950 2.2)
  // At most 15 bits per byte, plus < 200 bytes of code description per block.
  const std::size_t blocks = size / kBlockBytes + 1;
  const std::size_t bound = size * 15 / 8 + 256 * blocks + 16;
  // A per-thread scratch buffer: growing `out` by the bound would zero-fill ~2x the image.
  thread_local std::vector<std::uint8_t> scratch;
  if (scratch.size() < bound) scratch.resize(bound);
  BitWriter bw(scratch.data());
  bw.set_start();
  std::size_t pos = 0;
  do {
    const std::size_t n = std::min(kBlockBytes, size - pos);
    write_block(data + pos, n, pos + n == size, bw);
    pos += n;
  } while (pos < size);
  const std::size_t n = bw.finish();
  out.insert(out.end(), scratch.data(), scratch.data() + n);
  const std::uint32_t adler = libdeflate_adler32(1, data, size);
  for (int shift = 24; shift >= 0; shift -= 8) out.push_back(static_cast<std::uint8_t>(adler >> shift));
}

}  // namespace lfsim::sim::dataset::detail
