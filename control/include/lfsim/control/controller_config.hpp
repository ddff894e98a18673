// The follower controller's settings (control::FollowerController; docs/control.md).
// A scene's `controller:` section carries the same names (docs/scenes.md), and so does
// anything else that builds a follower: this header needs nothing but the standard library.
#pragma once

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

}  // namespace lfsim::control
