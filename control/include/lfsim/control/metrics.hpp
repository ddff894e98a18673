// Per-frame records of a closed-loop run and the metrics computed from them.
// Every metric is defined here once; docs/running.md repeats the definitions.
#pragma once

#include "lfsim/core/frames.hpp"

#include <nlohmann/json_fwd.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace lfsim::control {

// One camera frame of a run. NaN marks a value that does not exist in that frame
// (no detection, identifier not in view, no measurement).
struct FrameRecord {
  double t = 0.0;                        // s, the frame's capture time
  bool visible = false;                  // identifier in view (ground truth)
  double occluded_fraction = 0.0;        // 0..1, ground truth
  double true_u = 0.0, true_v = 0.0;     // px, true identifier centre (NaN if not in view)
  bool found = false;                    // the detector reported the identifier
  double det_u = 0.0, det_v = 0.0;       // px, detected centre (NaN if not found)
  double true_x = 0.0, true_y = 0.0;     // m, true identifier centre in F
  bool measured = false;                 // a position measurement reached the controller
  double meas_x = 0.0, meas_y = 0.0;     // m, measured position in F (NaN if none)
  double est_x = 0.0, est_y = 0.0;       // m, the controller's filtered estimate in F
  double cmd_v = 0.0, cmd_omega = 0.0;   // m/s, rad/s, the command in force after this frame
  std::string controller_state;          // e.g. tracking | coasting | searching
  lfsim::Pose2 leader, follower;           // ground-truth poses in W
  int collisions = 0;                    // collisions so far
};

// What a run is judged on (metrics.json).
struct Metrics {
  int frames = 0;
  double sim_seconds = 0.0;
  double wall_seconds = 0.0;
  double realtime_factor = 0.0;         // sim_seconds / wall_seconds
  double detection_rate = 0.0;          // found / frames with the identifier visible
  double centre_error_px_median = 0.0;  // |detected - true| px, frames found and visible
  double position_error_m_rmse = 0.0;   // |measured - true| in F, frames with a measurement
  double range_error_m_rmse = 0.0;      // |measured| - |true|
  double bearing_error_deg_rmse = 0.0;  // measured - true bearing, deg
  double follow_range_error_m_rmse = 0.0;  // true range - desired range, after settle_s
  double max_lost_seconds = 0.0;        // longest run of frames without a detection
  int reacquisitions = 0;               // detections after a loss of >= reacquire_min_s
  int collisions = 0;
  bool leader_lost = false;             // run ends with the leader unseen for > lost_after_s
  int false_detections = 0;             // found while the identifier was not visible
};

struct MetricsOptions {
  double desired_range_m = 0.6;  // m, identifier distance ahead of the follower's front
  double settle_s = 2.0;         // s, follow error is counted from this time on
  double lost_after_s = 5.0;     // s, unseen this long at the end = leader lost
  double reacquire_min_s = 0.5;  // s, a loss at least this long counts for re-acquisition
  double frame_period_s = 1.0 / 30.0;  // s, camera period (length of one frame)
};

Metrics compute_metrics(const std::vector<FrameRecord>& frames, const MetricsOptions& opts,
                        double wall_seconds, int collisions);

nlohmann::json to_json(const Metrics& m);
// The inverse of to_json (null reads as NaN); throws std::invalid_argument naming the
// first key that is missing or of the wrong type.
Metrics metrics_from_json(const nlohmann::json& j);

// frames.csv (docs/running.md): the header row, then one row per frame. Numbers as
// format_double, NaN as an empty field, flags as 0 or 1.
std::string frames_csv(const std::vector<FrameRecord>& frames);

}  // namespace lfsim::control
