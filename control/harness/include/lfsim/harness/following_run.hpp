// One closed-loop following run as `lfsim run` and `lfsim campaign` make it: calibration in
// the sim when the source is vision, the chosen detector, the loop; and the run's
// metrics.json. One definition, so a campaign's runs are the runs `lfsim run` makes.
#pragma once

#include "lfsim/harness/simulation.hpp"
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/sim/scene.hpp"

#include <nlohmann/json.hpp>

#include <string>

namespace lfsim::harness {

struct FollowingRun {
  RunResult result;
  nlohmann::json calibration;  // the calibration's summary; null for the oracle source
};

// Prepares `simulation` as run_following runs it: for the vision source, the calibration in
// the sim and the detector `detector` (as run_following's). Returns the calibration's
// summary (null for the oracle source).
nlohmann::json configure_following(Simulation& simulation, const std::string& detector = "");

// Runs `scene` from its start. `detector`: paper | refined | opencv_baseline | apriltag |
// aruco (the vision source's; the calibration in the sim keeps its own detector); "" = the
// scene's own (scene_detector_name: refined, or the tag's kind).
FollowingRun run_following(const sim::Scene& scene, const RunOptions& options = {},
                           const std::string& detector = "");

// metrics.json of a run (docs/running.md): the metrics, the scene's name and source, the
// calibration summary. The same for every run of a scene (campaigns compare them).
nlohmann::json following_metrics_json(const sim::Scene& scene, const FollowingRun& run);

// metrics.json as `lfsim run` and the Python module write it: following_metrics_json plus
// what this process did (the stage seconds; the render back-end, its EGL platform and
// llvmpipe's `threads`; the camera model's threads).
nlohmann::json run_metrics_json(const sim::Scene& scene, const FollowingRun& run, const sim::RenderThreads& threads);

}  // namespace lfsim::harness
