// The scene reader the CLI runs (`lfsim sim SCENE --set KEY=VALUE ...`): the lines before
// the input's first blank line are --set overrides, one per line, the rest is the scene's
// YAML. A scene the reader accepts must also pass validate(), which checks the same
// limits on a scene built in code: the two are one table and must not disagree.
// An input whose first line is `#campaign` is a campaign spec instead (`lfsim campaign
// SPEC`, the same strict reader): one it accepts has a scene and at most
// kMaxCampaignRuns runs.
#include "lfsim/sim/campaign_spec.hpp"
#include "lfsim/sim/scene.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

// Beside the shipped scenes, so that a relative operator_file resolves as theirs do.
const std::string kSource = std::string(LFSIM_SCENES_DIR) + "/fuzz.yaml";

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string input(reinterpret_cast<const char*>(data), size);
  if (input.starts_with("#campaign\n")) {
    lfsim::sim::CampaignSpec spec;
    try {
      spec = lfsim::sim::parse_campaign_spec(input, kSource);
    } catch (const std::invalid_argument&) {
      return 0;
    }
    double runs = static_cast<double>(spec.scenes.size() * spec.presets.size() * spec.seeds.size());
    for (const auto& axis : spec.grid) runs *= static_cast<double>(axis.values.size());
    if (spec.scenes.empty() || spec.presets.empty() || spec.seeds.empty() ||
        runs * std::max(1, spec.draws.count) > static_cast<double>(lfsim::sim::kMaxCampaignRuns))
      __builtin_trap();
    return 0;
  }
  const std::size_t blank = input.find("\n\n");
  const std::string head = blank == std::string::npos ? std::string() : input.substr(0, blank);
  const std::string yaml = blank == std::string::npos ? input : input.substr(blank + 2);
  lfsim::sim::Scene scene;
  try {
    std::vector<lfsim::sim::Override> overrides;
    std::size_t start = 0;
    while (start < head.size()) {
      std::size_t end = head.find('\n', start);
      if (end == std::string::npos) end = head.size();
      overrides.push_back(lfsim::sim::parse_override(head.substr(start, end - start)));
      start = end + 1;
    }
    scene = lfsim::sim::parse_scene(yaml, kSource, overrides);
  } catch (const std::invalid_argument&) {
    return 0;  // bad input, reported as one line: the expected outcome
  }
  lfsim::sim::validate(scene);  // throws (and so fails the run) if the two disagree
  return 0;
}
