// `lfsim scene-keys [SECTION]`: every key a scene file accepts, with its unit, default,
// allowed values and meaning, printed from the same tables the scene parser checks
// (docs/scenes.md carries the --markdown output).
#include "command.hpp"

#include "lfsim/sim/scene.hpp"

#include <algorithm>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

namespace lfsim::cli {
namespace {

struct SceneKeysOptions {
  std::string section;  // empty = all
  bool markdown = false;
};

void print_plain(const std::string& section) {
  const std::vector<core::KeyDoc> rows = sim::scene_keys(section);
  std::size_t width = 0;
  for (const auto& k : rows) width = std::max(width, k.key.size());
  for (const auto& k : rows) {
    std::cout << "  " << section << (k.key.starts_with("[") ? "" : ".") << k.key
              << std::string(width - k.key.size() + 2, ' ') << k.doc << "\n"
              << std::string(section.size() + width + 5, ' ') << "unit " << (k.unit.empty() ? "-" : k.unit)
              << "; default " << k.fallback << "; allowed " << k.allowed << "\n";
  }
}

int run_scene_keys(const SceneKeysOptions& o) {
  const std::vector<std::string> sections =
      o.section.empty() ? sim::scene_key_sections() : std::vector<std::string>{o.section};
  for (const std::string& s : sections) {
    if (o.markdown) {
      std::cout << sim::scene_keys_markdown(s);
    } else {
      std::cout << s << ":\n";
      print_plain(s);
    }
    if (sections.size() > 1) std::cout << "\n";
  }
  return kExitOk;
}

const Register reg(90, [](CLI::App& root) {
  auto opts = std::make_shared<SceneKeysOptions>();
  CLI::App* app = root.add_subcommand(
      "scene-keys", "List the keys of a scene file: unit, default, allowed values and meaning");
  app->add_option("section", opts->section, "Only this section (" + [] {
    std::string list;
    for (const auto& s : sim::scene_key_sections()) list += (list.empty() ? "" : ", ") + s;
    return list;
  }() + ")")
      ->check(CLI::IsMember(sim::scene_key_sections()));
  app->add_flag("--markdown", opts->markdown, "Print Markdown tables (the key tables of docs/scenes.md)");
  return Command{app, [opts] { return run_scene_keys(*opts); }};
});

}  // namespace
}  // namespace lfsim::cli
