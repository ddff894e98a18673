#include "lfsim/harness/scene_detector.hpp"

#include "lfsim/sim/geometry.hpp"
#include "lfsim/sim/render/renderer.hpp"

#include <stdexcept>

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

control::PnpConfig scene_pnp_config(const sim::Scene& scene) {
  const std::optional<sim::TagLayout> tag = sim::tag_layout(scene.leader.identifier);
  if (!tag)
    throw std::invalid_argument("controller.source pnp needs a fiducial tag on the leader "
                                "(leader.identifier.kind is checker; allowed: apriltag, aruco)");
  control::PnpConfig c;
  c.kind = tag->kind;
  c.tag_size_m = 2.0 * tag->black_half_m;
  const sim::Intrinsics in = sim::resolve_intrinsics(scene.camera);
  c.intrinsics = {in.fx, in.fy, in.cx, in.cy, in.dist};
  const sim::CameraMount& m = scene.follower.camera;
  c.mounting = {m.height_m, m.tilt_deg, m.forward_m, m.lateral_m, m.yaw_deg};
  return c;
}

std::unique_ptr<control::PnpSource> make_scene_pnp_source(const sim::Scene& scene, const std::string& detector) {
  const control::PnpConfig c = scene_pnp_config(scene);
  const std::string kind = scene.leader.identifier.kind;
  if (!detector.empty() && detector != kind)
    throw std::invalid_argument("controller.source pnp: detector '" + detector + "' gives no " + kind +
                                " corners (allowed: " + kind + ", the tag's own)");
  return std::make_unique<control::PnpSource>(make_scene_detector(scene, kind), c);
}

}  // namespace lfsim::harness
