// The detector a scene's identifier needs: the fiducial detectors are told the scene's tag
// family and id (leader.identifier.family, tag_id; docs/fiducials.md).
#pragma once

#include "lfsim/sim/scene.hpp"
#include "lfsim/vision/detector.hpp"

#include <memory>
#include <string>

namespace lfsim::harness {

// "refined" for the checker, the tag's kind (apriltag | aruco) for a tag.
std::string scene_detector_name(const sim::Scene& scene);

// vision::make_detector(name) with DetectorConfig::tag set from the scene's identifier;
// "" = scene_detector_name(scene). Throws std::invalid_argument for an unknown name.
std::unique_ptr<vision::IdentifierDetector> make_scene_detector(const sim::Scene& scene, const std::string& name = "");

}  // namespace lfsim::harness
