#include "lfsim/control/metrics.hpp"
#include "lfsim/core/angles.hpp"
#include "lfsim/core/format.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <sstream>

namespace lfsim::control {
namespace {

double rms(double sum_sq, int n) { return n > 0 ? std::sqrt(sum_sq / n) : 0.0; }

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2) return *mid;
  return 0.5 * (*mid + *std::max_element(v.begin(), mid));
}

// JSON has no NaN or infinity: a metric without data is written as null.
nlohmann::json number(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); }

}  // namespace


Metrics compute_metrics(const std::vector<FrameRecord>& frames, const MetricsOptions& opts,
                        double wall_seconds, int collisions) {
  Metrics m;
  m.frames = static_cast<int>(frames.size());
  m.sim_seconds = frames.empty() ? 0.0 : frames.back().t + opts.frame_period_s;
  m.wall_seconds = wall_seconds;
  m.realtime_factor = wall_seconds > 0.0 ? m.sim_seconds / wall_seconds : 0.0;
  m.collisions = collisions;

  int visible = 0, found_visible = 0, n_pos = 0, n_follow = 0;
  double sq_pos = 0.0, sq_range = 0.0, sq_bearing = 0.0, sq_follow = 0.0;
  std::vector<double> centre_errors;
  double lost_since = frames.empty() ? 0.0 : frames.front().t;
  bool lost = false, ever_found = false;
  for (const FrameRecord& f : frames) {
    if (f.visible) {
      ++visible;
      if (f.found) ++found_visible;
      if (f.found && std::isfinite(f.true_u))
        centre_errors.push_back(std::hypot(f.det_u - f.true_u, f.det_v - f.true_v));
    } else if (f.found) {
      ++m.false_detections;
    }
    if (f.measured) {
      ++n_pos;
      sq_pos += std::pow(f.meas_x - f.true_x, 2) + std::pow(f.meas_y - f.true_y, 2);
      sq_range += std::pow(std::hypot(f.meas_x, f.meas_y) - std::hypot(f.true_x, f.true_y), 2);
      const double db = lfsim::wrap_angle(bearing_of({f.meas_x, f.meas_y}) - bearing_of({f.true_x, f.true_y}));
      sq_bearing += std::pow(db * 180.0 / kPi, 2);
    }
    if (f.t >= opts.settle_s) {
      ++n_follow;
      sq_follow += std::pow(std::hypot(f.true_x, f.true_y) - opts.desired_range_m, 2);
    }
    // Loss bookkeeping: a loss starts at the first frame without a detection and ends at
    // the next detection; its length is measured in frame time. Finding the leader for
    // the first time is an acquisition, not a re-acquisition.
    if (!f.found) {
      if (!lost) lost_since = f.t;
      lost = true;
      m.max_lost_seconds = std::max(m.max_lost_seconds, f.t + opts.frame_period_s - lost_since);
    } else {
      if (lost && ever_found && f.t - lost_since >= opts.reacquire_min_s) ++m.reacquisitions;
      lost = false;
      ever_found = true;
    }
  }
  m.detection_rate = visible > 0 ? static_cast<double>(found_visible) / visible : 0.0;
  m.centre_error_px_median = median(centre_errors);
  m.position_error_m_rmse = rms(sq_pos, n_pos);
  m.range_error_m_rmse = rms(sq_range, n_pos);
  m.bearing_error_deg_rmse = rms(sq_bearing, n_pos);
  m.follow_range_error_m_rmse = rms(sq_follow, n_follow);
  m.leader_lost = lost && !frames.empty() &&
                  frames.back().t + opts.frame_period_s - lost_since > opts.lost_after_s;
  return m;
}

nlohmann::json to_json(const Metrics& m) {
  return {
      {"frames", m.frames},
      {"sim_seconds", number(m.sim_seconds)},
      {"wall_seconds", number(m.wall_seconds)},
      {"realtime_factor", number(m.realtime_factor)},
      {"detection_rate", number(m.detection_rate)},
      {"centre_error_px_median", number(m.centre_error_px_median)},
      {"position_error_m_rmse", number(m.position_error_m_rmse)},
      {"range_error_m_rmse", number(m.range_error_m_rmse)},
      {"bearing_error_deg_rmse", number(m.bearing_error_deg_rmse)},
      {"follow_range_error_m_rmse", number(m.follow_range_error_m_rmse)},
      {"max_lost_seconds", number(m.max_lost_seconds)},
      {"reacquisitions", m.reacquisitions},
      {"collisions", m.collisions},
      {"leader_lost", m.leader_lost},
      {"false_detections", m.false_detections},
  };
}

Metrics metrics_from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw std::invalid_argument("metrics: expected an object");
  const auto num = [&](const char* key) {
    const auto it = j.find(key);
    if (it == j.end()) throw std::invalid_argument(std::string("metrics: ") + key + ": missing");
    if (it->is_null()) return std::numeric_limits<double>::quiet_NaN();
    if (!it->is_number()) throw std::invalid_argument(std::string("metrics: ") + key + ": not a number");
    return it->get<double>();
  };
  const auto whole = [&](const char* key) {
    const auto it = j.find(key);
    if (it == j.end() || !it->is_number_integer())
      throw std::invalid_argument(std::string("metrics: ") + key + ": missing or not an integer");
    return it->get<int>();
  };
  Metrics m;
  m.frames = whole("frames");
  m.sim_seconds = num("sim_seconds");
  if (j.contains("wall_seconds")) m.wall_seconds = num("wall_seconds");
  if (j.contains("realtime_factor")) m.realtime_factor = num("realtime_factor");
  m.detection_rate = num("detection_rate");
  m.centre_error_px_median = num("centre_error_px_median");
  m.position_error_m_rmse = num("position_error_m_rmse");
  m.range_error_m_rmse = num("range_error_m_rmse");
  m.bearing_error_deg_rmse = num("bearing_error_deg_rmse");
  m.follow_range_error_m_rmse = num("follow_range_error_m_rmse");
  m.max_lost_seconds = num("max_lost_seconds");
  m.reacquisitions = whole("reacquisitions");
  m.collisions = whole("collisions");
  const auto lost = j.find("leader_lost");
  if (lost == j.end() || !lost->is_boolean()) throw std::invalid_argument("metrics: leader_lost: missing or not a boolean");
  m.leader_lost = lost->get<bool>();
  m.false_detections = whole("false_detections");
  return m;
}

std::string frames_csv(const std::vector<FrameRecord>& frames) {
  auto number = [](double x) { return std::isfinite(x) ? format_double(x) : std::string(); };
  std::ostringstream out;
  out << "t,true_x,true_y,meas_x,meas_y,det_u,det_v,true_u,true_v,found,cmd_v,cmd_omega,"
         "est_x,est_y,visible,controller_state,leader_x,leader_y,leader_theta,follower_x,"
         "follower_y,follower_theta\n";
  for (const FrameRecord& f : frames) {
    for (double x : {f.t, f.true_x, f.true_y, f.meas_x, f.meas_y, f.det_u, f.det_v, f.true_u, f.true_v})
      out << number(x) << ',';
    out << (f.found ? 1 : 0) << ',' << number(f.cmd_v) << ',' << number(f.cmd_omega) << ',' << number(f.est_x)
        << ',' << number(f.est_y) << ',' << (f.visible ? 1 : 0) << ',' << f.controller_state;
    for (double x : {f.leader.x, f.leader.y, f.leader.theta, f.follower.x, f.follower.y, f.follower.theta})
      out << ',' << number(x);
    out << '\n';
  }
  return out.str();
}

}  // namespace lfsim::control
