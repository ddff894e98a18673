// What "it follows" means: bounds on a run's metrics, checked one by one. The GoogleTest
// helper testing::follows() and `lfsim campaign` (docs/campaigns.md) both judge runs with
// these, so a criterion is defined once. follow_criteria_table() holds each bound's limits
// for the campaign spec parser and `lfsim campaign --keys`.
#pragma once

#include "lfsim/control/metrics.hpp"
#include "lfsim/core/config_table.hpp"

#include <string>
#include <vector>

namespace lfsim::control {

struct FollowCriteria {
  double max_follow_range_rmse_m = 0.15;  // m, actual range against desired
  double min_detection_rate = 0.95;       // of the frames with the identifier visible
  double max_position_rmse_m = 0.05;      // m, vision against truth
  int max_collisions = 0;
  bool allow_leader_lost = false;
};

inline const auto& follow_criteria_table() {
  using C = FollowCriteria;
  using core::Range;
  static const auto t = core::table<C>(
      core::number("max_follow_range_rmse_m", &C::max_follow_range_rmse_m, "m", Range::closed(0.0, 100.0),
                   "RMSE of the true range against the desired range, after the settle time"),
      core::number("min_detection_rate", &C::min_detection_rate, "", Range::closed(0.0, 1.0),
                   "detections / frames with the identifier visible"),
      core::number("max_position_rmse_m", &C::max_position_rmse_m, "m", Range::closed(0.0, 100.0),
                   "RMSE of the measured identifier position against the truth"),
      core::number("max_collisions", &C::max_collisions, "", Range::closed(0, 1000000), "collisions allowed"),
      core::flag("allow_leader_lost", &C::allow_leader_lost, "whether ending with the leader lost may pass"));
  return t;
}

// One criterion's verdict on one run.
struct CriterionResult {
  std::string name;    // the metric judged: follow_range_error_m_rmse, detection_rate, ...
  bool pass = false;
  std::string detail;  // when failed: "detection_rate 0.91 < 0.95"
};

// Every criterion, in table order: follow_range_error_m_rmse, detection_rate,
// position_error_m_rmse, collisions, leader_lost. A NaN metric fails its bound.
std::vector<CriterionResult> judge(const Metrics& m, const FollowCriteria& c);

// The names judge() reports, in its order.
const std::vector<std::string>& criterion_names();

}  // namespace lfsim::control
