#include "lfsim/harness/following_run.hpp"

#include "lfsim/harness/calibrate_sim.hpp"
#include "lfsim/harness/scene_detector.hpp"
#include "lfsim/sim/camera/cmos.hpp"
#include "lfsim/vision/detector.hpp"

namespace lfsim::harness {

nlohmann::json configure_following(Simulation& simulation, const std::string& detector) {
  const sim::Scene& scene = simulation.scene();
  if (scene.controller.source == "pnp") {
    // The tag's own detector, no calibration: the pose comes from the corners.
    simulation.set_source(make_scene_pnp_source(scene, detector));
    return nullptr;
  }
  if (scene.controller.source != "vision") return nullptr;
  const CalibrateSimResult cal = calibrate_in_sim(scene);
  simulation.set_calibration(cal.calibration.lm);
  simulation.set_detector(make_scene_detector(scene, detector));
  return {{"points", cal.calibration.residuals.size()},
          {"rms_world_ls_m", cal.calibration.rms_world_ls_m},
          {"rms_world_lm_m", cal.calibration.rms_world_lm_m},
          {"true_max_px", cal.true_max_px}};
}

FollowingRun run_following(const sim::Scene& scene, const RunOptions& options, const std::string& detector) {
  Simulation simulation(scene);
  FollowingRun out;
  out.calibration = configure_following(simulation, detector);
  out.result = simulation.run(options);
  return out;
}

nlohmann::json following_metrics_json(const sim::Scene& scene, const FollowingRun& run) {
  nlohmann::json metrics = control::to_json(run.result.metrics);
  metrics["scene"] = scene.name;
  metrics["source"] = scene.controller.source;
  if (!run.calibration.is_null()) metrics["calibration"] = run.calibration;
  return metrics;
}

nlohmann::json run_metrics_json(const sim::Scene& scene, const FollowingRun& run, const sim::RenderThreads& threads) {
  const RunResult& result = run.result;
  nlohmann::json metrics = following_metrics_json(scene, run);
  metrics["stage_seconds"] = {{"physics", result.times.physics}, {"render", result.times.render},
                              {"camera", result.times.camera},   {"vision", result.times.vision},
                              {"control", result.times.control}};
  metrics["render"] = {{"backend", result.render_backend}, {"threads", threads.to_json()}};
  if (!result.render_platform.empty()) metrics["render"]["platform"] = result.render_platform;
  metrics["camera_model"] = {{"threads", sim::camera_threads().to_json()}};
  return metrics;
}

}  // namespace lfsim::harness
