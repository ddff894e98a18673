// Scene configuration of the physical world: arena, obstacles, robots, leader motion,
// follower controller. Plain structs with defaults; the YAML schema is docs/scenes.md.
#pragma once

#include "lfsim/control/controller_config.hpp"
#include "lfsim/core/frames.hpp"
#include "lfsim/vision/fiducial.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace lfsim::sim {

// A floor or wall surface, used by the renderer.
struct Material {
  // A procedural pattern's three keys; the photo keys keep their defaults.
  Material() = default;
  Material(std::string pattern_, const std::array<double, 3>& colour_, double tile_size_m_)
      : pattern(std::move(pattern_)), colour(colour_), tile_size_m(tile_size_m_) {}

  std::string pattern = "tiles";              // tiles | carpet | wood | plain | photo
  std::array<double, 3> colour{0.6, 0.6, 0.6};  // linear RGB albedo, 0..1 (not used by photo)
  double tile_size_m = 0.3;                   // m, period of the pattern
  // pattern photo: the photograph's linearised texels are the albedo (docs/rendering.md,
  // "Photo textures").
  std::string texture;                        // image file (PNG, JPEG), relative to the scene
                                              // file; held resolved
  std::uint64_t texture_hash = 0;             // FNV-1a 64 of the file's bytes, set when read
  std::array<double, 2> texture_size_m{0.0, 0.0};  // m, surface one copy of the photo covers
                                                   // (width, height), repeated; 0 = one copy
                                                   // spans the floor or each wall; typical [2, 1.5]
  std::array<double, 2> texture_offset{0.0, 0.0};  // copies, shift of the photo along the
                                                   // surface's width and height; typical 0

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
// top row green | red, bottom row red | green (docs/paper.md), or a fiducial tag
// (kind apriltag | aruco, docs/fiducials.md) centred where the checker's centre would be.
// Its look (frame, inks, block shape, surface) is drawn by the renderer; the albedos
// of each name are identifier_frame_albedo() and identifier_ink_albedos()
// (lfsim/sim/render/renderer.hpp, docs/rendering.md "The identifier's look").
struct IdentifierConfig {
  double block_size_m = 0.04;   // m, height of one of the four blocks (the side when square)
  double centre_height_m = 0.15;  // m, height of the checker centre above the floor
  double back_offset_m = 0.0;   // m, extra offset behind the leader's rear edge
  double border_m = 0.01;       // m, width of the frame around the checker
  std::string frame_colour = "white";  // white | black | grey | none (the checker alone)
  std::string inks = "primary";        // primary (saturated red/green) | print (process inks on paper)
  double block_aspect = 1.0;    // width / height of each block; typical 0.5..2
  std::string material = "matte";      // matte (Lambertian) | glossy (plus a Blinn-Phong lobe)
  double specular = 0.3;        // glossy: strength of the specular lobe, 0..1; typical 0.3
  double shininess = 80.0;      // glossy: Blinn-Phong exponent; typical 20 (satin) .. 300 (laminate)
  // Fiducial tags (docs/fiducials.md). The tag's bitmap, quiet zone included, is a square
  // centred on the plate's centre; the frame (border_m, frame_colour) surrounds it.
  std::string kind = "checker";  // checker | apriltag | aruco
  std::string family;            // tag family; "" = tag36h11 (apriltag), DICT_4X4_50 (aruco)
  int tag_id = 0;                // 1; the tag's id within its family
  double tag_size_m = 0.0;       // m, side of the tag's black border square; 0 = the bitmap
                                 // fills the checker's 2 block_size_m square (the plate keeps
                                 // the checker plate's outer size): tag36h11 0.064, DICT_4X4_50 0.06

  bool operator==(const IdentifierConfig&) const = default;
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

// The limits of the world:, leader:/follower:, leader_motion: keys, read by the scene
// parser and by validate(const Scene&). Poses ({x, y, theta_deg}) and polyline points
// are read beside the tables (scene/scene.cpp); their rules are here.
namespace world_tables {
// A photo surface without its photograph would render as nothing in particular, and a
// photograph on another pattern would be ignored.
inline void check_material(const Material& m) {
  if (m.pattern == "photo" && m.texture.empty())
    throw core::ConfigError("texture", "pattern 'photo' needs a texture (an image file)");
  if (m.pattern != "photo" && !m.texture.empty())
    throw core::ConfigError("texture", std::string("a texture is drawn only by pattern 'photo' (pattern is '").append(m.pattern).append("')"));
  for (double s : m.texture_size_m) {
    if (s != 0.0 && s < 0.01)
      throw core::ConfigError("texture_size_m", std::string("value ") + format_double(s) +
                                                    " (allowed 0 = spans the surface, or in [0.01, 1000])");
  }
}
inline const auto& material() {
  using C = Material;
  static const auto t = core::table<C>(
      &check_material,
      core::name("pattern", &C::pattern, {"tiles", "carpet", "wood", "plain", "photo"},
                 "surface pattern; photo = the texture's photograph"),
      core::number("colour", &C::colour, "linear RGB", core::Range::closed(0.0, 1.0), "albedo (not used by photo)"),
      core::number("tile_size_m", &C::tile_size_m, "m", core::Range::closed(0.01, 10.0), "period of the pattern"),
      // The photo keys came after datasets were made: left out of the scene hash at their defaults.
      core::added(core::number("texture_size_m", &C::texture_size_m, "m", core::Range::closed(0.0, 1000.0),
                               "photo: surface one copy covers (width, height), repeated; 0 = one copy spans the floor or each wall")),
      core::added(core::number("texture_offset", &C::texture_offset, "copies", core::Range::closed(-1000.0, 1000.0),
                               "photo: shift of the photo along the surface's width and height")));
  return t;
}
// Box2D needs a polyline of at least one segment, each long enough to have a normal.
inline void check_obstacle(const Obstacle& o) {
  if (o.shape == "polyline" && o.points.size() < 2)
    throw core::ConfigError("points", "a polyline needs at least 2 points");
  for (std::size_t i = 1; i < o.points.size(); ++i) {
    const double dx = o.points[i][0] - o.points[i - 1][0], dy = o.points[i][1] - o.points[i - 1][1];
    if (dx * dx + dy * dy < 1e-6)
      throw core::ConfigError("points", "points " + std::to_string(i - 1) + " and " + std::to_string(i) +
                                            " coincide (segments must be at least 1 mm long)");
  }
}
inline const auto& obstacle() {
  using C = Obstacle;
  using core::number;
  using core::Range;
  static const auto t = core::table<C>(
      &check_obstacle, core::name("shape", &C::shape, {"box", "circle", "polyline"},
                                  "polyline: two-sided segments through points"),
      number("size", &C::size, "m", Range::closed(0.001, 100.0), "box full width (x) and depth (y)"),
      number("radius", &C::radius, "m", Range::closed(0.001, 100.0), "circle"),
      number("height", &C::height, "m", Range::closed(0.001, 10.0), "rendered height"),
      number("colour", &C::colour, "linear RGB", Range::closed(0.0, 1.0), "a red or green obstacle is a distractor"));
  return t;
}
inline const auto& world() {
  using C = WorldConfig;
  using core::number;
  using core::Range;
  static const auto t = core::table<C>(
      number("size", &C::size, "m", Range::closed(0.5, 1000.0), "arena width (x) and depth (y), centred on 0"),
      core::flag("walls", &C::walls, "enclose the arena; the walls' inner faces lie on the boundary"),
      number("wall_height", &C::wall_height, "m", Range::closed(0.01, 10.0), "rendered height"),
      number("wall_thickness", &C::wall_thickness, "m", Range::closed(0.005, 5.0), "collision and rendered thickness"),
      core::section("floor", &C::floor, material(), "floor surface"),
      core::section("wall", &C::wall, material(), "wall surface"),
      core::list("obstacles", &C::obstacles, obstacle(), "static obstacles"),
      number("physics_dt", &C::physics_dt, "s", Range::closed(1e-5, 0.05),
             "fixed physics step, independent of camera and control rates"),
      number("velocity_iterations", &C::velocity_iterations, "", Range::closed(1, 100),
             "Box2D contact solver velocity iterations"),
      number("position_iterations", &C::position_iterations, "", Range::closed(1, 100),
             "Box2D contact solver position iterations"),
      number("gravity", &C::gravity, "m/s^2", Range::closed(0.1, 100.0),
             "only for the wheels' normal force m g / 2 (the world is top-down)"));
  return t;
}
// "" and every family of either kind: the names a scene may write for identifier.family.
inline std::vector<std::string> tag_family_choices() {
  std::vector<std::string> v{""};
  for (const std::string& n : vision::tag_family_names()) v.push_back(n);
  return v;
}
// A tag's family must belong to its kind and its id to the family (the libraries' tables,
// lfsim/vision/fiducial.hpp).
inline void check_identifier(const IdentifierConfig& c) {
  if (c.kind == "checker") {
    if (!c.family.empty()) throw core::ConfigError("family", "'" + c.family + "' given for kind checker (tags only)");
    return;
  }
  const vision::TagKind kind = vision::tag_kind(c.kind);
  const std::string family = c.family.empty() ? vision::default_tag_family(kind) : c.family;
  const std::vector<std::string> allowed = vision::tag_family_names(kind);
  if (std::find(allowed.begin(), allowed.end(), family) == allowed.end())
    throw core::ConfigError("family", "unknown value '" + family + "' for kind " + c.kind + " (allowed: " +
                                          core::join(allowed) + ")");
  const vision::TagFamily& f = vision::tag_family(kind, family);
  if (c.tag_id >= f.ids)
    throw core::ConfigError("tag_id", "value " + std::to_string(c.tag_id) + " out of range for " + family +
                                          " (allowed 0.." + std::to_string(f.ids - 1) + ")");
}
inline const auto& identifier() {
  using C = IdentifierConfig;
  using core::number;
  using core::Range;
  static const auto t = core::table<C>(
      &check_identifier,
      number("block_size_m", &C::block_size_m, "m", Range::closed(0.001, 1.0), "side of one of the four blocks"),
      number("centre_height_m", &C::centre_height_m, "m", Range::closed(0.0, 5.0),
             "checker centre above the floor (the calibration plane height)"),
      number("back_offset_m", &C::back_offset_m, "m", Range::closed(-1.0, 1.0), "extra offset behind the rear edge"),
      number("border_m", &C::border_m, "m", Range::closed(0.0, 1.0), "width of the frame around the checker"),
      // The look's keys came after datasets were made: left out of the scene hash at their defaults.
      core::added(core::name("frame_colour", &C::frame_colour, {"white", "black", "grey", "none"},
                             "the frame's albedo: white 0.85, black 0.021, grey 0.18; none = no frame")),
      core::added(core::name("inks", &C::inks, {"primary", "print"},
                             "block colours: primary = red 0.7,0.04,0.04 / green 0.05,0.5,0.08; print = ISO 12647-2 overprints")),
      core::added(number("block_aspect", &C::block_aspect, "", Range::closed(0.25, 4.0),
                         "width / height of each block (block_size_m is the height)")),
      core::added(core::name("material", &C::material, {"matte", "glossy"}, "the plate's surface; glossy adds a specular lobe")),
      core::added(number("specular", &C::specular, "", Range::closed(0.0, 1.0), "glossy: strength of the specular lobe")),
      core::added(number("shininess", &C::shininess, "", Range::closed(1.0, 10000.0), "glossy: Blinn-Phong exponent")),
      core::added(core::name("kind", &C::kind, {"checker", "apriltag", "aruco"},
                             "what the plate shows: the red/green checker or a fiducial tag (docs/fiducials.md)")),
      core::added(core::name("family", &C::family, tag_family_choices(),
                             "tag family of the kind; \"\" = tag36h11 (apriltag), DICT_4X4_50 (aruco)")),
      core::added(number("tag_id", &C::tag_id, "", Range::closed(0, 999999), "the tag's id, below its family's size")),
      core::added(number("tag_size_m", &C::tag_size_m, "m", Range::closed(0.0, 2.0),
                         "side of the tag's black border square; 0 = the bitmap fills the checker's 2 block_size_m")));
  return t;
}
inline const auto& camera_mount() {
  using C = CameraMount;
  using core::number;
  using core::Range;
  static const auto t = core::table<C>(
      number("height_m", &C::height_m, "m", Range::closed(0.0, 5.0),
             "optical centre above the floor; must differ from the identifier height"),
      number("tilt_deg", &C::tilt_deg, "deg", Range::closed(-89.0, 89.0), "downward pitch of the optical axis"),
      number("forward_m", &C::forward_m, "m", Range::closed(-5.0, 5.0), "along F's Y from the front-edge centre"),
      number("lateral_m", &C::lateral_m, "m", Range::closed(-5.0, 5.0), "along F's X (right)"),
      number("yaw_deg", &C::yaw_deg, "deg", Range::closed(-180.0, 180.0), "rotation about Z, positive to the left"));
  return t;
}
// The wheels sit on the body's sides: a wheel base much wider than the body is a typo.
inline void check_robot(const RobotConfig& r) {
  if (r.wheel_base_m > r.footprint[1] + 0.1)
    throw core::ConfigError("wheel_base_m", "wheel base " + format_double(r.wheel_base_m) +
                                                " m is wider than the footprint width plus 0.1 m");
}
inline const auto& robot() {
  using C = RobotConfig;
  using core::number;
  using core::Range;
  static const auto t = core::table<C>(
      &check_robot, number("footprint", &C::footprint, "m", Range::closed(0.02, 5.0),
                           "body length (forward) and width; the rigid body is this box"),
      number("mass_kg", &C::mass_kg, "kg", Range::closed(0.01, 1000.0), ""),
      number("wheel_base_m", &C::wheel_base_m, "m", Range::closed(0.01, 5.0),
             "distance between the driven wheels (axle through the body centre); at most the width + 0.1"),
      number("wheel_radius_m", &C::wheel_radius_m, "m", Range::closed(0.001, 1.0),
             "rendered only: speeds are rim speeds"),
      number("max_wheel_speed", &C::max_wheel_speed, "m/s", Range::closed(0.001, 20.0), "rim speed limit"),
      number("max_wheel_accel", &C::max_wheel_accel, "m/s^2", Range::closed(0.001, 1000.0), "rim acceleration limit"),
      number("motor_tau_s", &C::motor_tau_s, "s", Range::closed(0.0, 10.0), "first-order motor lag (0 = none)"),
      number("friction", &C::friction, "", Range::closed(0.01, 5.0),
             "tyre-floor friction mu; traction per wheel <= mu m g / 2"),
      number("body_height_m", &C::body_height_m, "m", Range::closed(0.01, 5.0), "rendered height"),
      number("colour", &C::colour, "linear RGB", Range::closed(0.0, 1.0), "body albedo"),
      core::section("identifier", &C::identifier, identifier(), "the identifier plate (leader)"),
      core::section("camera", &C::camera, camera_mount(), "the camera mount (follower)"));
  return t;
}
inline const auto& waypoint() {
  using C = Waypoint;
  static const auto t = core::table<C>(core::number("x", &C::x, "m", {}, "in W"),
                                       core::number("y", &C::y, "m", {}, "in W"),
                                       core::number("speed", &C::speed, "m/s", core::Range::closed(0.0, 5.0),
                                                    "towards this waypoint"));
  return t;
}
// A path or a recording type without its path or recording would stand still silently.
inline void check_motion(const MotionConfig& m) {
  if (m.type == "waypoints" && m.waypoints.empty())
    throw core::ConfigError("waypoints", "type 'waypoints' needs at least one waypoint");
  if (m.type == "operator" && m.operator_samples.empty())
    throw core::ConfigError("operator_file", "type 'operator' needs an operator_file");
}
inline const auto& motion() {
  using C = MotionConfig;
  using core::number;
  using core::Range;
  static const auto t = core::table<C>(
      &check_motion,
      core::name("type", &C::type,
                 {"none", "twist", "straight", "arc", "figure-eight", "stop-and-go", "random-walk", "waypoints", "operator"},
                 "what drives the robot (motion types below)"),
      number("v", &C::v, "m/s", Range::closed(-5.0, 5.0), "forward speed; waypoints and operator set their own"),
      number("omega", &C::omega, "rad/s", Range::closed(-20.0, 20.0),
             "turn rate (twist, stop-and-go; arc: 0 = v / radius_m)"),
      number("radius_m", &C::radius_m, "m", Range::closed(0.05, 100.0),
             "figure-eight lobe radius; arc radius when omega is 0"),
      number("go_s", &C::go_s, "s", Range::positive(), "stop-and-go: time moving"),
      number("stop_s", &C::stop_s, "s", Range::non_negative(), "stop-and-go: time stopped"),
      number("turn_rate_std", &C::turn_rate_std, "rad/s", Range::closed(0.0, 20.0), "random walk: std of the turn-rate target"),
      number("change_every_s", &C::change_every_s, "s", Range::closed(0.01, 1000.0), "random walk: interval between targets"),
      core::list("waypoints", &C::waypoints, waypoint(), "waypoints: the path"),
      core::flag("loop", &C::loop, "waypoints: start again after the last"),
      number("lookahead_m", &C::lookahead_m, "m", Range::closed(0.01, 10.0),
             "waypoints: minimum pure-pursuit look-ahead"),
      number("reach_m", &C::reach_m, "m", Range::closed(0.001, 10.0), "waypoints: a waypoint this close is reached"),
      core::name("operator_interp", &C::operator_interp, {"linear", "hold"}, "operator: interpolation between samples"),
      number("start_delay_s", &C::start_delay_s, "s", Range::non_negative(), "stand still this long first"));
  return t;
}
}  // namespace world_tables

// A scene's `controller:` section: the follower controller's settings, plus the
// harness's choice of controller and measurement source and, for a scripted follower,
// its motion. The keys are flat in the file (controller.k_range, controller.type).
struct ControllerSetup : control::ControllerConfig {
  std::string type = "follow";    // follow | script | parked
  std::string source = "vision";  // vision | pnp (tags only) | oracle
  MotionConfig script;            // follower motion when type == script
};

// The controller: section's own keys beside the controller's (control::controller_table());
// `script` is a leader_motion-shaped map read on its own.
inline const auto& controller_setup_table() {
  using C = ControllerSetup;
  static const auto t = core::table<C>(
      core::name("type", &C::type, {"follow", "script", "parked"},
                 "follow = the follower controller, script = controller.script's motion, parked = still"),
      core::name("source", &C::source, {"vision", "pnp", "oracle"},
                 "what the follower measures: the camera and detector on the calibrated plane (vision), "
                 "a tag's pose from its corners (pnp, tags only), or the ground truth with noise"),
      core::base<C, control::ControllerConfig>(control::controller_table()));
  return t;
}

}  // namespace lfsim::sim
