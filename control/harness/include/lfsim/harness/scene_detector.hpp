// The detector a scene's identifier needs: the fiducial detectors are told the scene's tag
// family and id (leader.identifier.family, tag_id; docs/fiducials.md).
#pragma once

#include "lfsim/control/pnp_source.hpp"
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

// What the pnp source knows of a scene, as a robot's own calibration would give it: the
// tag's kind and black-square side (leader.identifier, its tag_size_m or the side the plate
// implies), the camera's intrinsics with its distortion (camera:) and its mounting
// (follower.camera). Nothing of the run's ground truth. Throws std::invalid_argument for a
// checker scene (it has no corners to solve from).
control::PnpConfig scene_pnp_config(const sim::Scene& scene);

// The source controller.source names, for a scene whose leader shows a tag: a PnpSource on
// the scene's tag detector. Throws std::invalid_argument for a checker scene or a detector
// name that is not the tag's kind ("" = the scene's own).
std::unique_ptr<control::PnpSource> make_scene_pnp_source(const sim::Scene& scene, const std::string& detector = "");

}  // namespace lfsim::harness
