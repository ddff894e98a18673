// Numbers as text: the shortest decimal that reads back to the same double, for CSV, JSON-free
// reports and error messages alike.
#pragma once

#include <charconv>
#include <cmath>
#include <string>

namespace lfsim {

// Shortest round-trip decimal ("0.1", "1e-05", "2500"); "nan", "inf", "-inf" otherwise.
inline std::string format_double(double x) {
  if (!std::isfinite(x)) return std::isnan(x) ? "nan" : (x > 0 ? "inf" : "-inf");
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, res.ptr);
}

}  // namespace lfsim
