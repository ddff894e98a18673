// Scene assembly: the top-level keys and the world, robot, motion and controller
// sections (docs/scenes.md). Camera, lighting, distractor, CMOS and dataset sections are
// parsed beside the code that uses them (parse_render.cpp, parse_cmos.cpp, parse_dataset.cpp).
#include "lfsim/sim/scene.hpp"

#include "lfsim/core/input_file.hpp"
#include "lfsim/core/angles.hpp"

#include "lfsim/sim/motion.hpp"
#include "scene/sections.hpp"
#include "scene/yaml_reader.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace lfsim::sim {

// Generated at build time from scenes/default.yaml (sim/CMakeLists.txt).
extern const char* const kDefaultSceneYaml;

namespace scene_parse {
namespace {


using yaml::Range;

// A pose written as {x: m, y: m, theta_deg: deg}.
Pose2 parse_pose(const yaml::Reader& r, Pose2 pose) {
  pose.x = r.get("x", pose.x);
  pose.y = r.get("y", pose.y);
  pose.theta = radians(r.get("theta_deg", pose.theta / radians(1.0), Range::closed(-360.0, 360.0)));
  r.finish();
  return pose;
}

void parse_material(const yaml::Reader& r, Material& m) {
  m.pattern = r.get_enum("pattern", m.pattern, {"tiles", "carpet", "wood", "plain"});
  m.colour = r.get_array<3>("colour", m.colour, Range::closed(0.0, 1.0));
  m.tile_size_m = r.get("tile_size_m", m.tile_size_m, Range::closed(0.01, 10.0));
  r.finish();
}

void parse_obstacle(const yaml::Reader& r, Obstacle& o) {
  o.shape = r.get_enum("shape", o.shape, {"box", "circle", "polyline"});
  o.pose = parse_pose(r.child("pose"), o.pose);
  o.size = r.get_array<2>("size", o.size, Range::closed(0.001, 100.0));
  o.radius = r.get("radius", o.radius, Range::closed(0.001, 100.0));
  if (r.has("points")) o.points = r.get_pairs("points");
  else r.get_pairs("points");
  o.height = r.get("height", o.height, Range::closed(0.001, 10.0));
  o.colour = r.get_array<3>("colour", o.colour, Range::closed(0.0, 1.0));
  if (o.shape == "polyline" && o.points.size() < 2)
    r.fail("points", "a polyline needs at least 2 points");
  for (std::size_t i = 1; i < o.points.size(); ++i) {
    const double dx = o.points[i][0] - o.points[i - 1][0], dy = o.points[i][1] - o.points[i - 1][1];
    if (dx * dx + dy * dy < 1e-6)
      r.fail("points", "points " + std::to_string(i - 1) + " and " + std::to_string(i) +
                           " coincide (segments must be at least 1 mm long)");
  }
  r.finish();
}

void parse_waypoint(const yaml::Reader& r, Waypoint& w) {
  w.x = r.get("x", w.x);
  w.y = r.get("y", w.y);
  w.speed = r.get("speed", w.speed, Range::closed(0.0, 5.0));
  r.finish();
}

}  // namespace

void parse_world(const yaml::Reader& r, WorldConfig& out) {
  out.size = r.get_array<2>("size", out.size, Range::closed(0.5, 1000.0));
  out.walls = r.get_bool("walls", out.walls);
  out.wall_height = r.get("wall_height", out.wall_height, Range::closed(0.01, 10.0));
  out.wall_thickness = r.get("wall_thickness", out.wall_thickness, Range::closed(0.005, 5.0));
  parse_material(r.child("floor"), out.floor);
  parse_material(r.child("wall"), out.wall);
  if (r.has("obstacles")) out.obstacles.clear();
  for (const yaml::Reader& o : r.list("obstacles")) {
    Obstacle ob;
    parse_obstacle(o, ob);
    out.obstacles.push_back(ob);
  }
  out.physics_dt = r.get("physics_dt", out.physics_dt, Range::closed(1e-5, 0.05));
  out.velocity_iterations = r.get_int("velocity_iterations", out.velocity_iterations, Range::closed(1, 100));
  out.position_iterations = r.get_int("position_iterations", out.position_iterations, Range::closed(1, 100));
  out.gravity = r.get("gravity", out.gravity, Range::closed(0.1, 100.0));
  r.finish();
}

void parse_robot(const yaml::Reader& r, RobotConfig& out) {
  out.footprint = r.get_array<2>("footprint", out.footprint, Range::closed(0.02, 5.0));
  out.mass_kg = r.get("mass_kg", out.mass_kg, Range::closed(0.01, 1000.0));
  out.wheel_base_m = r.get("wheel_base_m", out.wheel_base_m, Range::closed(0.01, 5.0));
  out.wheel_radius_m = r.get("wheel_radius_m", out.wheel_radius_m, Range::closed(0.001, 1.0));
  out.max_wheel_speed = r.get("max_wheel_speed", out.max_wheel_speed, Range::closed(0.001, 20.0));
  out.max_wheel_accel = r.get("max_wheel_accel", out.max_wheel_accel, Range::closed(0.001, 1000.0));
  out.motor_tau_s = r.get("motor_tau_s", out.motor_tau_s, Range::closed(0.0, 10.0));
  out.friction = r.get("friction", out.friction, Range::closed(0.01, 5.0));
  out.body_height_m = r.get("body_height_m", out.body_height_m, Range::closed(0.01, 5.0));
  out.colour = r.get_array<3>("colour", out.colour, Range::closed(0.0, 1.0));
  out.start = parse_pose(r.child("start"), out.start);

  const yaml::Reader id = r.child("identifier");
  IdentifierConfig& i = out.identifier;
  i.block_size_m = id.get("block_size_m", i.block_size_m, Range::closed(0.001, 1.0));
  i.centre_height_m = id.get("centre_height_m", i.centre_height_m, Range::closed(0.0, 5.0));
  i.back_offset_m = id.get("back_offset_m", i.back_offset_m, Range::closed(-1.0, 1.0));
  i.border_m = id.get("border_m", i.border_m, Range::closed(0.0, 1.0));
  id.finish();

  const yaml::Reader cam = r.child("camera");
  CameraMount& c = out.camera;
  c.height_m = cam.get("height_m", c.height_m, Range::closed(0.0, 5.0));
  c.tilt_deg = cam.get("tilt_deg", c.tilt_deg, Range::closed(-89.0, 89.0));
  c.forward_m = cam.get("forward_m", c.forward_m, Range::closed(-5.0, 5.0));
  c.lateral_m = cam.get("lateral_m", c.lateral_m, Range::closed(-5.0, 5.0));
  c.yaw_deg = cam.get("yaw_deg", c.yaw_deg, Range::closed(-180.0, 180.0));
  cam.finish();

  if (out.wheel_base_m > out.footprint[1] + 0.1)
    r.fail("wheel_base_m", "wheel base " + std::to_string(out.wheel_base_m) +
                               " m is wider than the footprint width plus 0.1 m");
  r.finish();
}

void parse_motion(const yaml::Reader& r, MotionConfig& out) {
  out.type = r.get_enum("type", out.type,
                        {"none", "twist", "straight", "arc", "figure-eight", "stop-and-go",
                         "random-walk", "waypoints", "operator"});
  out.v = r.get("v", out.v, Range::closed(-5.0, 5.0));
  out.omega = r.get("omega", out.omega, Range::closed(-20.0, 20.0));
  out.radius_m = r.get("radius_m", out.radius_m, Range::closed(0.05, 100.0));
  out.go_s = r.get("go_s", out.go_s, Range::positive());
  out.stop_s = r.get("stop_s", out.stop_s, Range::non_negative());
  out.turn_rate_std = r.get("turn_rate_std", out.turn_rate_std, Range::closed(0.0, 20.0));
  out.change_every_s = r.get("change_every_s", out.change_every_s, Range::closed(0.01, 1000.0));
  if (r.has("waypoints")) out.waypoints.clear();
  for (const yaml::Reader& w : r.list("waypoints")) {
    Waypoint wp;
    parse_waypoint(w, wp);
    out.waypoints.push_back(wp);
  }
  out.loop = r.get_bool("loop", out.loop);
  out.lookahead_m = r.get("lookahead_m", out.lookahead_m, Range::closed(0.01, 10.0));
  out.reach_m = r.get("reach_m", out.reach_m, Range::closed(0.001, 10.0));
  out.operator_interp = r.get_enum("operator_interp", out.operator_interp, {"linear", "hold"});
  out.start_delay_s = r.get("start_delay_s", out.start_delay_s, Range::non_negative());

  const std::string file = r.get_string("operator_file", out.operator_file);
  if (r.has("operator_file")) {
    // Relative paths are resolved against the scene file's folder, so a scene and its
    // recording move together.
    std::filesystem::path p(file);
    if (p.is_relative() && !r.file().empty() && r.file().front() != '<')
      p = std::filesystem::path(r.file()).parent_path() / p;
    out.operator_file = p.lexically_normal().string();
    try {
      out.operator_samples = load_operator_csv(out.operator_file);
    } catch (const std::invalid_argument& e) {
      r.fail("operator_file", e.what());
    }
  }
  if (out.type == "waypoints" && out.waypoints.empty())
    r.fail("waypoints", "type 'waypoints' needs at least one waypoint");
  if (out.type == "operator" && out.operator_samples.empty())
    r.fail("operator_file", "type 'operator' needs an operator_file");
  r.finish();
}

void parse_controller(const yaml::Reader& r, ControllerSetup& out) {
  out.type = r.get_enum("type", out.type, {"follow", "script", "parked"});
  out.source = r.get_enum("source", out.source, {"vision", "oracle"});
  out.desired_range_m = r.get("desired_range_m", out.desired_range_m, Range::closed(0.05, 10.0));
  out.desired_bearing_deg =
      r.get("desired_bearing_deg", out.desired_bearing_deg, Range::closed(-90.0, 90.0));
  out.rate_hz = r.get("rate_hz", out.rate_hz, Range::closed(0.1, 1000.0));
  out.k_range = r.get("k_range", out.k_range, Range::closed(0.0, 100.0));
  out.k_bearing = r.get("k_bearing", out.k_bearing, Range::closed(0.0, 100.0));
  out.max_v = r.get("max_v", out.max_v, Range::closed(0.0, 20.0));
  out.max_omega = r.get("max_omega", out.max_omega, Range::closed(0.0, 50.0));
  out.max_accel = r.get("max_accel", out.max_accel, Range::closed(0.001, 100.0));
  out.coast_s = r.get("coast_s", out.coast_s, Range::non_negative());
  out.lost_after_s = r.get("lost_after_s", out.lost_after_s, Range::positive());
  out.max_angular_accel = r.get("max_angular_accel", out.max_angular_accel, Range::closed(0.001, 1000.0));
  out.max_reverse_v = r.get("max_reverse_v", out.max_reverse_v, Range::closed(0.0, 20.0));
  out.stop_range_m = r.get("stop_range_m", out.stop_range_m, Range::closed(0.0, 10.0));
  out.feedforward = r.get("feedforward", out.feedforward, Range::closed(0.0, 1.0));
  out.search_omega = r.get("search_omega", out.search_omega, Range::closed(0.0, 50.0));
  out.search_sweep_deg = r.get("search_sweep_deg", out.search_sweep_deg, Range::closed(1.0, 360.0));
  out.miss_tolerance_s = r.get("miss_tolerance_s", out.miss_tolerance_s, Range::positive());
  out.sigma_a = r.get("sigma_a", out.sigma_a, Range::positive());
  out.odom_sigma_v = r.get("odom_sigma_v", out.odom_sigma_v, Range::non_negative());
  out.odom_sigma_omega = r.get("odom_sigma_omega", out.odom_sigma_omega, Range::non_negative());
  out.init_velocity_std = r.get("init_velocity_std", out.init_velocity_std, Range::positive());
  out.gate_probability = r.get("gate_probability", out.gate_probability, {0.0, 1.0, true, true});
  out.max_gate_rejections = r.get_int("max_gate_rejections", out.max_gate_rejections, Range::closed(1, 1000));
  out.script.type = "none";  // a follower script must be asked for
  parse_motion(r.child("script"), out.script);
  r.finish();
}

}  // namespace scene_parse

namespace {

// Every corner of a robot's footprint must start inside the arena: Box2D would push
// an overlapping robot out of a wall violently on the first step.
void check_inside(const yaml::Reader& robot, const WorldConfig& w, const RobotConfig& rc) {
  const double hx = 0.5 * w.size[0], hy = 0.5 * w.size[1];
  const double c = std::cos(rc.start.theta), s = std::sin(rc.start.theta);
  for (double a : {-0.5, 0.5}) {
    for (double b : {-0.5, 0.5}) {
      const double x = rc.start.x + a * rc.footprint[0] * c - b * rc.footprint[1] * s;
      const double y = rc.start.y + a * rc.footprint[0] * s + b * rc.footprint[1] * c;
      if (std::abs(x) > hx || std::abs(y) > hy)
        robot.fail("start", "the footprint at (" + std::to_string(rc.start.x) + ", " +
                                std::to_string(rc.start.y) + ") reaches outside the arena (" +
                                std::to_string(w.size[0]) + " x " + std::to_string(w.size[1]) +
                                " m, centred on 0)");
    }
  }
}

Scene parse_root(YAML::Node root, const std::string& source, const std::vector<Override>& overrides) {
  for (const Override& o : overrides) yaml::apply_override(root, o.path, o.value);
  using yaml::Range;
  namespace sp = scene_parse;
  yaml::Reader r(root, std::make_shared<const std::string>(source), "");
  Scene s;
  s.source = source;
  s.name = r.get_string("name", std::filesystem::path(source).stem().string());
  if (source.front() == '<' && !r.has("name")) s.name = "default";
  s.duration_s = r.get("duration", s.duration_s, Range::closed(0.0, 1e6));
  s.seed = r.get_u64("seed", s.seed);
  sp::parse_world(r.child("world"), s.world);
  // Default start: both heading +y, the leader's identifier 0.6 m ahead of the follower.
  const yaml::Reader leader = r.child("leader"), follower = r.child("follower");
  s.leader.start = Pose2{0.0, 0.0, kPi / 2.0};
  s.follower.start = Pose2{0.0, -0.9, kPi / 2.0};  // front edge 0.6 m behind the identifier
  sp::parse_robot(leader, s.leader);
  sp::parse_robot(follower, s.follower);
  check_inside(leader, s.world, s.leader);
  check_inside(follower, s.world, s.follower);
  sp::parse_motion(r.child("leader_motion"), s.leader_motion);
  sp::parse_controller(r.child("controller"), s.controller);
  if (s.controller.type == "script" && s.controller.script.type == "none")
    r.child("controller").fail("script", "controller type 'script' needs controller.script.type");
  sp::parse_camera_optics(r.child("camera"), s.camera);
  sp::parse_cmos(r.child("cmos"), s.cmos);
  sp::parse_lighting(r.child("lighting"), s.lighting);
  if (r.has("distractors")) s.distractors.clear();
  for (const yaml::Reader& d : r.list("distractors")) {
    Distractor dist;
    sp::parse_distractor(d, dist);
    s.distractors.push_back(dist);
  }
  sp::parse_dataset(r.child("dataset"), s.dataset);
  r.finish();
  return s;
}

}  // namespace

Override parse_override(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw std::invalid_argument("--set '" + text + "': expected key.path=value");
  const std::string path = text.substr(0, eq);
  for (char c : path) {
    const bool ok = std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.' ||
                    c == '[' || c == ']';
    if (!ok) throw std::invalid_argument("--set '" + text + "': bad character '" + c + "' in key path");
  }
  return {path, text.substr(eq + 1)};
}

Scene parse_scene(const std::string& yaml_text, const std::string& source_name,
                  const std::vector<Override>& overrides) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(source_name + ":" + std::to_string(e.mark.line + 1) +
                                ": YAML syntax error: " + e.msg);
  }
  if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
  return parse_root(root, source_name, overrides);
}

Scene load_scene(const std::string& path, const std::vector<Override>& overrides) {
  // 64 MiB: far beyond any scene (the shipped ones are a few kB), short of what a
  // mistaken path (/dev/zero, a video) would make the YAML parser chew on.
  constexpr std::uint64_t kMaxSceneFileBytes = 64ull << 20;
  return parse_scene(read_input_file(path, kMaxSceneFileBytes, "scene file"), path, overrides);
}

Scene default_scene(const std::vector<Override>& overrides) {
  return parse_scene(kDefaultSceneYaml, "<built-in>", overrides);
}

Scene load_scene_or_default(const std::string& path, const std::vector<Override>& overrides) {
  return path.empty() ? default_scene(overrides) : load_scene(path, overrides);
}

}  // namespace lfsim::sim
