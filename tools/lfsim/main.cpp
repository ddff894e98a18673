// lfsim: command-line entry point. Subcommands live in cmd_*.cpp (see command.hpp).
#include "command.hpp"
#include "slurm.hpp"
#include "lfsim/io/temporaries.hpp"

#include <signal.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <exception>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

namespace lfsim::cli {
namespace {

std::vector<std::pair<int, CommandFactory>>& registry() {
  static std::vector<std::pair<int, CommandFactory>> r;
  return r;
}

// The length of the well-formed UTF-8 sequence at s[i] (RFC 3629: no overlongs, no
// surrogates, at most U+10FFFF), or 0.
std::size_t utf8_length(const std::string& s, std::size_t i) {
  const auto b = [&](std::size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = b(i);
  const std::size_t n = c >= 0xc2 && c <= 0xdf ? 2 : c >= 0xe0 && c <= 0xef ? 3 : c >= 0xf0 && c <= 0xf4 ? 4 : 0;
  if (n == 0 || i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k)
    if ((b(i + k) & 0xc0) != 0x80) return 0;
  if ((c == 0xe0 && b(i + 1) < 0xa0) || (c == 0xed && b(i + 1) > 0x9f) || (c == 0xf0 && b(i + 1) < 0x90) ||
      (c == 0xf4 && b(i + 1) > 0x8f))
    return 0;
  return n;
}

// Messages reach the terminal as one printable line, whatever bytes the input held:
// control bytes become spaces, bytes that are not UTF-8 `\xNN`, and a message that
// quotes too much is cut at kMaxMessageBytes.
std::string one_line(const std::string& s) {
  constexpr std::size_t kMaxMessageBytes = 2000;
  std::string out;
  for (std::size_t i = 0; i < s.size() && out.size() < kMaxMessageBytes;) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x20 || c == 0x7f) {
      out += ' ';
      ++i;
    } else if (c < 0x80) {
      out += s[i++];
    } else if (const std::size_t n = utf8_length(s, i)) {
      out.append(s, i, n);
      i += n;
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      out += buf;
      ++i;
    }
  }
  if (out.size() >= kMaxMessageBytes) out.append(" ...");
  return out;
}

// What CLI11 converts without complaint but no option of lfsim means: "nan" and "inf"
// for a number, a minus sign for an unsigned count or seed (it would wrap around).
// Checked for every option of every subcommand, by the type CLI11 parsed it as.
void check_numbers(const CLI::App& app) {
  for (const CLI::Option* opt : app.get_options()) {
    const std::string type = opt->get_type_name();
    for (const std::string& v : opt->results()) {
      std::string shown(1, '\'');  // (not "'" + ...: GCC 12 warns wrongly on it)
      shown.append(v, 0, 40).push_back('\'');
      if (type.rfind("FLOAT", 0) == 0) {  // "FLOAT" or "FLOAT:" and its validators
        char* end = nullptr;
        const double d = std::strtod(v.c_str(), &end);
        if (end != v.c_str() && !std::isfinite(d))
          throw CLI::ValidationError(opt->get_name(), shown + " is not a finite number");
      } else if (type.rfind("UINT", 0) == 0 && v.find('-') != std::string::npos) {
        throw CLI::ValidationError(opt->get_name(), shown + " is negative (a non-negative integer expected)");
      }
    }
  }
  for (const CLI::App* sub : app.get_subcommands()) check_numbers(*sub);
}

// Standard output is a result of most subcommands (JSON lines, CSV, tables): a write that
// failed (a full disk, a closed pipe) fails the command.
bool stdout_ok() {
  std::cout.flush();
  return std::fflush(stdout) == 0 && std::cout.good() && !std::ferror(stdout);
}

// SIGINT, SIGTERM, SIGHUP: delete the temporary files of outputs not yet committed, then
// die of the signal as if not caught (the shell sees 128 + N). Only async-signal-safe calls.
extern "C" void on_stop_signal(int sig) {
  lfsim::io::remove_listed_temporaries();
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    // A signal ignored by whoever started us (nohup, a background job) stays ignored.
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    ::sigaction(sig, &sa, nullptr);
  }
}

}  // namespace

Register::Register(int order, CommandFactory factory) {
  registry().emplace_back(order, std::move(factory));
}

}  // namespace lfsim::cli

int main(int argc, char** argv) {
  using namespace lfsim::cli;
  install_stop_handlers();
  set_command_line(argc, argv);
  CLI::App app{"lfsim: simulation and synthetic-data test harness for vision-based "
               "leader-follower robots",
               "lfsim"};
  app.set_version_flag("--version", std::string("lfsim ") + LFSIM_VERSION);
  app.require_subcommand(1);

  auto& factories = registry();
  std::stable_sort(factories.begin(), factories.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Command> commands;
  commands.reserve(factories.size());
  for (auto& [order, factory] : factories) commands.push_back(factory(app));

  try {
    app.parse(argc, argv);
    check_numbers(app);
  } catch (const CLI::ParseError& e) {
    // --help and --version arrive here too, with exit code 0.
    if (e.get_exit_code() == 0) return app.exit(e) == 0 && stdout_ok() ? kExitOk : kExitFailed;
    std::string where = "lfsim";
    for (const CLI::App* sub = &app; !sub->get_subcommands().empty();) {
      sub = sub->get_subcommands().front();
      where += " " + sub->get_name();
    }
    std::cerr << where << ": " << one_line(e.what()) << " (" << where << " --help lists the options)\n";
    return kExitBadInput;
  }

  for (const Command& c : commands) {
    if (!c.app->parsed()) continue;
    const std::string name = c.app->get_name();
    int code = kExitFailed;
    try {
      code = c.run();
    } catch (const UsageError& e) {
      std::cerr << "lfsim " << name << ": " << one_line(e.what()) << '\n';
      code = kExitBadInput;
    } catch (const std::invalid_argument& e) {
      std::cerr << "lfsim " << name << ": " << one_line(e.what()) << '\n';
      code = kExitBadInput;
    } catch (const WorkFailed& e) {
      std::cerr << "lfsim " << name << ": " << one_line(e.what()) << '\n';
      code = kExitFailed;
    } catch (const std::exception& e) {
      std::cerr << "lfsim " << name << ": error: " << one_line(e.what()) << '\n';
      code = kExitFailed;
    }
    if (!stdout_ok()) {
      std::cerr << "lfsim " << name << ": cannot write standard output\n";
      return kExitFailed;
    }
    return code;
  }
  return kExitBadInput;
}
