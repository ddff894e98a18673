// Subcommand registration for the lfsim CLI.
//
// Each tools/lfsim/cmd_*.cpp file defines its subcommands and registers them with a
// file-scope `lfsim::cli::Register` object, so adding a subcommand touches one file.
//
// Exit codes (the whole CLI):
//   0  success
//   1  the work failed (e.g. some images unreadable, no position for a point)
//   2  bad usage or bad input (unknown flag, malformed file, out-of-range value)
// Errors go to stderr as one line naming the file, line, key or value at fault.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <stdexcept>
#include <string>

namespace lfsim::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;
inline constexpr int kExitBadInput = 2;

// Thrown by a command for bad usage or input the user can fix; main prints
// "lfsim SUB: <what>" and exits with kExitBadInput. Libraries throw
// std::invalid_argument for the same purpose, which main treats alike.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Thrown when the work itself failed; exit kExitFailed.
struct WorkFailed : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A subcommand: `setup` adds it to the app and returns the CLI11 subcommand
// together with the function that runs it after a successful parse.
struct Command {
  CLI::App* app = nullptr;
  std::function<int()> run;
};

using CommandFactory = std::function<Command(CLI::App& root)>;

// `order` sorts subcommands in `lfsim --help` (lower first).
struct Register {
  Register(int order, CommandFactory factory);
};

}  // namespace lfsim::cli
