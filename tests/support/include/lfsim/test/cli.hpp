// Running the `lfsim` executable as a user would, from tests: one command line in, exit
// code and output back.
#pragma once

#include <string>

namespace lfsim::test {

// Where the child's stderr goes.
enum class Stderr {
  kMerged,     // into `out`, interleaved with stdout (as a terminal shows it)
  kDiscarded,  // to /dev/null: `out` is stdout alone (JSON output; sanitizer builds print
               // their statistics on stderr at exit)
  kSeparate,   // into `err`
};

struct CliResult {
  int code = -1;    // exit status; -1 when the process did not exit normally
  std::string out;  // stdout (and stderr with Stderr::kMerged)
  std::string err;  // stderr with Stderr::kSeparate
};

// Runs `program args` through the shell. `program` is single-quoted; `args` is passed as
// written, so quote paths that may hold spaces (quote()).
CliResult run_program(const std::string& program, const std::string& args, Stderr stderr_to = Stderr::kMerged);

// Single-quoted for the shell.
std::string quote(const std::string& s);

#ifdef LFSIM_CLI
// The `lfsim` binary of this build (LFSIM_CLI, set by tests/CMakeLists.txt).
inline CliResult run_cli(const std::string& args, Stderr stderr_to = Stderr::kMerged) {
  return run_program(LFSIM_CLI, args, stderr_to);
}
#endif

}  // namespace lfsim::test
