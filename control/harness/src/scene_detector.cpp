#include "lfsim/harness/scene_detector.hpp"

namespace lfsim::harness {

std::string scene_detector_name(const sim::Scene& scene) {
  const std::string& kind = scene.leader.identifier.kind;
  return kind == "checker" ? "refined" : kind;
}

std::unique_ptr<vision::IdentifierDetector> make_scene_detector(const sim::Scene& scene, const std::string& name) {
  const std::string n = name.empty() ? scene_detector_name(scene) : name;
  vision::DetectorConfig cfg;
  const sim::IdentifierConfig& id = scene.leader.identifier;
  // A tag detector searches the scene's family and id; a detector of the other kind keeps
  // its own default family (it is then a false-positive test).
  if (n == id.kind) {
    cfg.tag.family = id.family;
    cfg.tag.id = id.tag_id;
  }
  return vision::make_detector(n, cfg);
}

}  // namespace lfsim::harness
