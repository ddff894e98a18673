// lfsim: command-line entry point. Subcommands live in cmd_*.cpp (see command.hpp).
#include "command.hpp"

#include <algorithm>
#include <cstdio>
#include <exception>
#include <iostream>
#include <utility>
#include <vector>

namespace lfsim::cli {
namespace {

std::vector<std::pair<int, CommandFactory>>& registry() {
  static std::vector<std::pair<int, CommandFactory>> r;
  return r;
}

}  // namespace

Register::Register(int order, CommandFactory factory) {
  registry().emplace_back(order, std::move(factory));
}

}  // namespace lfsim::cli

int main(int argc, char** argv) {
  using namespace lfsim::cli;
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
  } catch (const CLI::ParseError& e) {
    // --help and --version arrive here too, with exit code 0.
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitBadInput;
  }

  for (const Command& c : commands) {
    if (!c.app->parsed()) continue;
    const std::string name = c.app->get_name();
    try {
      return c.run();
    } catch (const UsageError& e) {
      std::cerr << "lfsim " << name << ": " << e.what() << '\n';
      return kExitBadInput;
    } catch (const std::invalid_argument& e) {
      std::cerr << "lfsim " << name << ": " << e.what() << '\n';
      return kExitBadInput;
    } catch (const WorkFailed& e) {
      std::cerr << "lfsim " << name << ": " << e.what() << '\n';
      return kExitFailed;
    } catch (const std::exception& e) {
      std::cerr << "lfsim " << name << ": error: " << e.what() << '\n';
      return kExitFailed;
    }
  }
  return kExitBadInput;
}
