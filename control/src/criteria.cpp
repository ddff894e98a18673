#include "lfsim/control/criteria.hpp"

#include "lfsim/core/format.hpp"

namespace lfsim::control {

const std::vector<std::string>& criterion_names() {
  static const std::vector<std::string> names{"follow_range_error_m_rmse", "detection_rate", "position_error_m_rmse",
                                              "collisions", "leader_lost"};
  return names;
}

std::vector<CriterionResult> judge(const Metrics& m, const FollowCriteria& c) {
  const std::vector<std::string>& n = criterion_names();
  // Written as "value <= bound" so that a NaN metric (nothing measured) fails.
  const auto at_most = [](const std::string& name, double v, double bound) {
    const bool ok = v <= bound;
    return CriterionResult{name, ok, ok ? "" : name + " " + format_double(v) + " > " + format_double(bound)};
  };
  std::vector<CriterionResult> out;
  out.push_back(at_most(n[0], m.follow_range_error_m_rmse, c.max_follow_range_rmse_m));
  {
    const bool ok = m.detection_rate >= c.min_detection_rate;
    out.push_back({n[1], ok,
                   ok ? "" : n[1] + " " + format_double(m.detection_rate) + " < " + format_double(c.min_detection_rate)});
  }
  out.push_back(at_most(n[2], m.position_error_m_rmse, c.max_position_rmse_m));
  {
    const bool ok = m.collisions <= c.max_collisions;
    out.push_back({n[3], ok,
                   ok ? "" : n[3] + " " + std::to_string(m.collisions) + " > " + std::to_string(c.max_collisions)});
  }
  {
    const bool ok = c.allow_leader_lost || !m.leader_lost;
    out.push_back({n[4], ok, ok ? "" : "leader lost at the end of the run"});
  }
  return out;
}

}  // namespace lfsim::control
