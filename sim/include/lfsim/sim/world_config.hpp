// Scene configuration of the physical world: arena, obstacles, robots, leader motion,
// follower controller. Plain structs with defaults; the YAML schema is docs/scenes.md.
#pragma once

#include "lfsim/control/controller_config.hpp"
#include "lfsim/core/frames.hpp"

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
// top row green | red, bottom row red | green (docs/paper.md).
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

// A scene's `controller:` section: the follower controller's settings, plus the
// harness's choice of controller and measurement source and, for a scripted follower,
// its motion. The keys are flat in the file (controller.k_range, controller.type).
struct ControllerSetup : control::ControllerConfig {
  std::string type = "follow";    // follow | script | parked
  std::string source = "vision";  // vision | oracle
  MotionConfig script;            // follower motion when type == script
};

// The controller: section's own keys beside the controller's (control::controller_table());
// `script` is a leader_motion-shaped map read on its own.
inline const auto& controller_setup_table() {
  using C = ControllerSetup;
  static const auto t = core::table<C>(
      core::name("type", &C::type, {"follow", "script", "parked"},
                 "follow = the follower controller, script = controller.script's motion, parked = still"),
      core::name("source", &C::source, {"vision", "oracle"},
                 "what the follower measures: the camera and detector, or the ground truth with noise"),
      core::base<C, control::ControllerConfig>(control::controller_table()));
  return t;
}

}  // namespace lfsim::sim
