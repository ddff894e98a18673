// Scene configuration of the physical world: arena, obstacles, robots, leader motion,
// follower controller. Plain structs with defaults; the YAML schema is docs/scenes.md.
#pragma once

#include "lfsim/sim/frames.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace lfsim::sim {

// A floor or wall surface, used by the renderer.
struct Material {
  std::string pattern = "tiles";              // tiles | carpet | wood | plain
  std::array<double, 3> colour{0.6, 0.6, 0.6};  // linear RGB albedo, 0..1
  double tile_size_m = 0.3;                   // m, period of the pattern

  bool operator==(const Material&) const = default;
};

struct Obstacle {
  std::string shape = "box";          // box | circle | polyline
  Pose2 pose;                         // m, rad: centre (box, circle) or origin (polyline)
  std::array<double, 2> size{0.2, 0.2};  // m, box full width (x) and depth (y)
  double radius = 0.1;                // m, circle
  std::vector<std::array<double, 2>> points;  // m, polyline vertices relative to pose
  double height = 0.3;                // m, rendered height
  std::array<double, 3> colour{0.5, 0.5, 0.5};  // linear RGB albedo; a red or green
                                                // obstacle is a distractor
};

struct WorldConfig {
  std::array<double, 2> size{8.0, 8.0};  // m, arena width (x) and depth (y), centred on 0
  bool walls = true;                      // enclose the arena with walls
  double wall_height = 0.5;               // m
  double wall_thickness = 0.05;           // m
  Material floor;
  Material wall{"plain", {0.8, 0.8, 0.75}, 1.0};
  std::vector<Obstacle> obstacles;
  double physics_dt = 1.0 / 240.0;        // s, fixed physics step
  int velocity_iterations = 6;            // Box2D contact solver velocity iterations
  int position_iterations = 2;            // Box2D contact solver position iterations
  double gravity = 9.81;                  // m/s^2, for wheel normal force
};

// The identifier plate on the leader's back: a 2x2 checker, seen from behind as
// top row green | red, bottom row red | green (../shared/paper-notes.md).
struct IdentifierConfig {
  double block_size_m = 0.04;   // m, side of one of the four square blocks
  double centre_height_m = 0.15;  // m, height of the checker centre above the floor
  double back_offset_m = 0.0;   // m, extra offset behind the leader's rear edge
  double border_m = 0.01;       // m, white border around the checker
};

// The follower's camera mount, relative to the follower frame F.
struct CameraMount {
  double height_m = 0.25;   // m, optical centre above the floor
  double tilt_deg = 10.0;   // deg, downward pitch of the optical axis (0 = horizontal)
  double forward_m = 0.0;   // m, along F's Y from the front-edge centre
  double lateral_m = 0.0;   // m, along F's X
  double yaw_deg = 0.0;     // deg, rotation about Z (positive = to the left)
};

struct RobotConfig {
  std::array<double, 2> footprint{0.30, 0.25};  // m, length (forward) and width
  double mass_kg = 3.0;          // kg
  double wheel_base_m = 0.22;    // m, distance between the driven wheels
  double wheel_radius_m = 0.04;  // m
  double max_wheel_speed = 0.8;  // m/s, at the wheel rim
  double max_wheel_accel = 2.0;  // m/s^2
  double motor_tau_s = 0.05;     // s, first-order motor lag
  double friction = 0.8;         // tyre-floor friction coefficient mu; traction per wheel
                                 // is limited to mu * mass * g / 2
  double body_height_m = 0.2;    // m, rendered height
  std::array<double, 3> colour{0.15, 0.15, 0.18};  // linear RGB albedo
  Pose2 start;                   // initial pose in W
  IdentifierConfig identifier;   // used on the leader
  CameraMount camera;            // used on the follower
};

// One waypoint of a leader path (pure pursuit towards it at `speed`).
struct Waypoint {
  double x = 0.0, y = 0.0;  // m, in W
  double speed = 0.3;       // m/s, towards this waypoint
};

// One sample of an operator recording (CSV t,v,omega).
struct OperatorSample {
  double t = 0.0, v = 0.0, omega = 0.0;  // s, m/s, rad/s
};

struct MotionConfig {
  // none | twist | straight | arc | figure-eight | stop-and-go | random-walk |
  // waypoints | operator
  std::string type = "figure-eight";
  double v = 0.3;          // m/s, forward speed (twist, straight, arc, figure-eight)
  double omega = 0.0;      // rad/s (twist, arc)
  double radius_m = 1.0;   // m, figure-eight lobe radius (and arc radius when omega == 0)
  double go_s = 3.0;       // s, stop-and-go: time moving
  double stop_s = 2.0;     // s, stop-and-go: time stopped
  double turn_rate_std = 0.5;   // rad/s, random walk: std of the turn-rate target
  double change_every_s = 2.0;  // s, random walk: interval between new targets
  std::vector<Waypoint> waypoints;
  bool loop = false;            // waypoints: start again after the last
  std::string operator_file;    // operator CSV, relative to the scene file
  std::vector<OperatorSample> operator_samples;  // loaded from operator_file
  std::string operator_interp = "linear";  // linear | hold (zero-order hold)
  double lookahead_m = 0.25;    // m, waypoints: pure-pursuit look-ahead distance
  double reach_m = 0.1;         // m, waypoints: a waypoint closer than this is reached
  double start_delay_s = 0.0;   // s, leader waits before moving
};

// The follower's controller (control/ reads this).
struct ControllerConfig {
  std::string type = "follow";       // follow | script | parked
  std::string source = "vision";     // vision | oracle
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
  MotionConfig script;               // follower motion when type == script

  // Filter, limits and lost-leader behaviour of control::FollowerController
  // (docs/control.md). Scene keys under `controller:` carry the same names.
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

}  // namespace lfsim::sim
