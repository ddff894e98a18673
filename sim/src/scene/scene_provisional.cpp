// PROVISIONAL: a stand-in for the scene loader (sim/src/scene/scene.cpp, developed
// separately) so that `lfsim render` links and runs on its own. It knows only the
// built-in default scene's poses and lighting and rejects scene files and --set.
// Delete this file when scene.cpp is merged: the duplicate symbols make that link fail
// loudly rather than pick one silently.
#include "lfsim/sim/scene.hpp"

#include <stdexcept>

namespace lfsim::sim {

Override parse_override(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw std::invalid_argument("--set '" + text + "': expected key.path=value");
  }
  return {text.substr(0, eq), text.substr(eq + 1)};
}

Scene default_scene(const std::vector<Override>& overrides) {
  if (!overrides.empty()) {
    throw std::invalid_argument("--set " + overrides.front().path +
                                ": overrides need the scene loader, which this build lacks");
  }
  Scene s;
  // scenes/default.yaml: follower front edge 0.6 m behind the identifier, both heading +y.
  s.leader.start = {0.0, 0.0, M_PI / 2};
  s.follower.start = {0.0, -0.9, M_PI / 2};
  s.lighting.schedule = {LightingEvent{10.0, 0.4, 0.0, 2.0}, LightingEvent{16.0, 1.0, 0.0, 2.0}};
  return s;
}

Scene parse_scene(const std::string&, const std::string& source_name, const std::vector<Override>&) {
  throw std::invalid_argument(source_name + ": scene files need the scene loader, which this build lacks");
}

Scene load_scene(const std::string& path, const std::vector<Override>& overrides) {
  return parse_scene("", path, overrides);
}

Scene load_scene_or_default(const std::string& path, const std::vector<Override>& overrides) {
  return path.empty() ? default_scene(overrides) : load_scene(path, overrides);
}

}  // namespace lfsim::sim
