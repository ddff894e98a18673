// FNV-1a, 64 bit (Fowler, Noll, Vo; offset basis 14695981039346656037, prime 2^40 + 435):
// a short, stable fingerprint of text, for recording which input made an output. Not a
// defence against a forger.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace lfsim::core {

inline std::uint64_t fnv1a64(std::string_view bytes) {
  std::uint64_t h = 14695981039346656037ull;
  for (char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

// 16 lower-case hex digits.
inline std::string fnv1a64_hex(std::string_view bytes) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fnv1a64(bytes)));
  return buf;
}

}  // namespace lfsim::core
