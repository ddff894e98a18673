// The follower controller's settings (control::FollowerController; docs/control.md).
// A scene's `controller:` section carries the same names (docs/scenes.md), and so does
// anything else that builds a follower: this header needs nothing but the standard
// library and lfsim::core. controller_table() holds every key's limits, read by the scene
// parser and by validate().
#pragma once

#include "lfsim/core/config_table.hpp"

namespace lfsim::control {

struct ControllerConfig {
  double desired_range_m = 0.6;      // m, identifier distance ahead of the follower front
  double desired_bearing_deg = 0.0;  // deg, positive = leader to the left
  double rate_hz = 30.0;             // Hz, control rate
  double k_range = 1.2;              // 1/s, range gain
  double k_bearing = 2.5;            // 1/s, bearing gain
  double max_v = 0.6;                // m/s
  double max_omega = 2.5;            // rad/s
  double max_accel = 1.5;            // m/s^2
  double coast_s = 1.0;              // s, coast on the prediction before searching
  double lost_after_s = 5.0;         // s, out of sight this long = leader lost

  // Filter, limits and lost-leader behaviour.
  double max_angular_accel = 8.0;    // rad/s^2, rate limit on omega commands
  double max_reverse_v = 0.15;       // m/s, largest backward speed (only while tracking)
  double stop_range_m = 0.3;         // m, no forward motion while the leader is closer
  double feedforward = 1.0;          // 0..1, weight of the leader-velocity feed-forward
  double search_omega = 1.0;         // rad/s, turn rate while searching
  double search_sweep_deg = 90.0;    // deg, the search turns back after this much in vain
  double miss_tolerance_s = 0.1;     // s, gap without a measurement still counted as tracking
  double sigma_a = 1.0;              // m/s^2, std of the leader's unknown acceleration (filter)
  double odom_sigma_v = 0.01;        // m/sqrt(s), random-walk density of odometry speed error
  double odom_sigma_omega = 0.02;    // rad/sqrt(s), random-walk density of odometry turn error
  double init_velocity_std = 0.5;    // m/s, prior std of the leader velocity on (re)initialisation
  double gate_probability = 0.999;   // chi-square (2 dof) gate; a true measurement passes this often
  int max_gate_rejections = 5;       // consecutive rejections that re-initialise the filter
};

// The limits that tie one key to another, each blamed on the key a user would change.
inline void check_controller_rules(const ControllerConfig& c) {
  using core::ConfigError;
  if (c.max_reverse_v > c.max_v)
    throw ConfigError("max_reverse_v", "value " + format_double(c.max_reverse_v) + " > max_v = " +
                                           format_double(c.max_v) + " (allowed <= max_v)");
  if (!(c.stop_range_m < c.desired_range_m))
    throw ConfigError("stop_range_m", "value " + format_double(c.stop_range_m) + " >= desired_range_m = " +
                                          format_double(c.desired_range_m) + " (allowed < desired_range_m)");
  if (c.search_omega > c.max_omega)
    throw ConfigError("search_omega", "value " + format_double(c.search_omega) + " > max_omega = " +
                                          format_double(c.max_omega) + " (allowed <= max_omega)");
  if (c.coast_s < c.miss_tolerance_s)
    throw ConfigError("coast_s", "value " + format_double(c.coast_s) + " < miss_tolerance_s = " +
                                     format_double(c.miss_tolerance_s) + " (allowed >= miss_tolerance_s)");
}

// Where the two former rule sets disagreed, the physical one won:
// - k_range, k_bearing > 0: with a zero gain the follower never corrects that error.
// - desired_bearing_deg open at +-90: abeam the pivot the control law's matrix is
//   singular (determinant Y + d), so the target could never be held.
// - miss_tolerance_s > 0: measurements arrive one camera period apart, so a zero
//   tolerance would call every gap between two frames a miss.
inline const auto& controller_table() {
  using C = ControllerConfig;
  using core::number;
  using core::Range;
  static const auto t = core::table<C>(
      &check_controller_rules,
      number("desired_range_m", &C::desired_range_m, "m", Range::closed(0.05, 10.0),
             "identifier distance ahead of the follower front to hold"),
      number("desired_bearing_deg", &C::desired_bearing_deg, "deg", Range::open(-90.0, 90.0),
             "bearing to hold, positive = leader to the left"),
      number("rate_hz", &C::rate_hz, "Hz", Range::closed(0.1, 1000.0), "control rate"),
      number("k_range", &C::k_range, "1/s", {0.0, 100.0, true, false}, "range gain"),
      number("k_bearing", &C::k_bearing, "1/s", {0.0, 100.0, true, false}, "bearing gain"),
      number("max_v", &C::max_v, "m/s", {0.0, 20.0, true, false}, "largest forward speed"),
      number("max_omega", &C::max_omega, "rad/s", {0.0, 50.0, true, false}, "largest turn rate"),
      number("max_accel", &C::max_accel, "m/s^2", Range::closed(0.001, 100.0), "rate limit on v commands"),
      number("coast_s", &C::coast_s, "s", Range::non_negative(),
             "coast on the prediction this long before searching; at least miss_tolerance_s"),
      number("lost_after_s", &C::lost_after_s, "s", Range::positive(), "out of sight this long = leader lost"),
      number("max_angular_accel", &C::max_angular_accel, "rad/s^2", Range::closed(0.001, 1000.0),
             "rate limit on omega commands"),
      number("max_reverse_v", &C::max_reverse_v, "m/s", Range::closed(0.0, 20.0),
             "largest backward speed (only while tracking); at most max_v"),
      number("stop_range_m", &C::stop_range_m, "m", Range::closed(0.0, 10.0),
             "no forward motion while the leader is closer; less than desired_range_m"),
      number("feedforward", &C::feedforward, "", Range::closed(0.0, 1.0),
             "weight of the leader-velocity feed-forward"),
      number("search_omega", &C::search_omega, "rad/s", {0.0, 50.0, true, false},
             "turn rate while searching; at most max_omega"),
      number("search_sweep_deg", &C::search_sweep_deg, "deg", Range::closed(1.0, 360.0),
             "the search turns back after this much in vain"),
      number("miss_tolerance_s", &C::miss_tolerance_s, "s", Range::positive(),
             "gap without a measurement still counted as tracking; must exceed the camera period"),
      number("sigma_a", &C::sigma_a, "m/s^2", Range::positive(), "std of the leader's unknown acceleration (filter)"),
      number("odom_sigma_v", &C::odom_sigma_v, "m/sqrt(s)", Range::non_negative(),
             "random-walk density of the odometry speed error"),
      number("odom_sigma_omega", &C::odom_sigma_omega, "rad/sqrt(s)", Range::non_negative(),
             "random-walk density of the odometry turn error"),
      number("init_velocity_std", &C::init_velocity_std, "m/s", Range::positive(),
             "prior std of the leader velocity on (re)initialisation"),
      number("gate_probability", &C::gate_probability, "", Range::open(0.0, 1.0),
             "chi-square (2 dof) gate: a true measurement passes this often"),
      number("max_gate_rejections", &C::max_gate_rejections, "", Range::closed(1, 1000),
             "consecutive gate rejections that re-initialise the filter"));
  return t;
}

}  // namespace lfsim::control
