// The evaluation tools' command-line errors: a bad argument is one line on stderr that
// names the tool, the flag and the value, and exit status 2.
#pragma once

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace lfsim::eval {

struct ToolArgs {
  const char* tool;  // as the messages name it, e.g. "lfsim eval-detect-hash"

  [[noreturn]] void error(const std::string& what) const {
    std::fprintf(stderr, "%s: %s\n", tool, what.c_str());
    std::exit(2);
  }

  // `value` as an integer in [lo, hi], or error() naming `flag`.
  long count(const std::string& flag, const char* value, long lo, long hi) const {
    char* end = nullptr;
    errno = 0;
    const long n = std::strtol(value, &end, 10);
    if (errno || end == value || *end || n < lo || n > hi)
      error(flag + ": '" + std::string(value).substr(0, 40) + "' is not an integer in [" + std::to_string(lo) + ", " +
            std::to_string(hi) + "]");
    return n;
  }
};

}  // namespace lfsim::eval
