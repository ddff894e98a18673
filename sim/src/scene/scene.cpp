// Scene assembly: the top-level keys and the world, robot, motion and controller
// sections (docs/scenes.md). Camera, lighting, distractor, CMOS and dataset sections are
// parsed beside the code that uses them (parse_render.cpp, parse_cmos.cpp, parse_dataset.cpp).
#include "lfsim/sim/scene.hpp"

#include "lfsim/io/input_file.hpp"
#include "lfsim/core/angles.hpp"
#include "lfsim/core/hash.hpp"

#include "lfsim/sim/camera/cmos.hpp"
#include "lfsim/sim/motion.hpp"
#include "lfsim/sim/render/photo_texture.hpp"
#include "scene/read_table.hpp"
#include "scene/sections.hpp"
#include "scene/write_table.hpp"
#include "scene/yaml_reader.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <stdexcept>

namespace lfsim::sim {

// Generated at build time from scenes/default.yaml (sim/CMakeLists.txt).
extern const char* const kDefaultSceneYaml;

namespace {

// A pose written as {x: m, y: m, theta_deg: deg}.
Pose2 parse_pose(const yaml::Reader& r, Pose2 pose) {
  pose.x = r.get("x", pose.x);
  pose.y = r.get("y", pose.y);
  pose.theta = radians(r.get("theta_deg", pose.theta / radians(1.0), core::Range::closed(-360.0, 360.0)));
  r.finish();
  return pose;
}

}  // namespace

void read_beyond_table(const yaml::Reader& r, Obstacle& o) {
  o.pose = parse_pose(r.child("pose"), o.pose);
  if (r.has("points")) o.points = r.get_pairs("points");
  else r.get_pairs("points");
}

void read_beyond_table(const yaml::Reader& r, RobotConfig& out) { out.start = parse_pose(r.child("start"), out.start); }

void read_beyond_table(const yaml::Reader& r, MotionConfig& out) {
  const std::string file = r.get_string("operator_file", out.operator_file);
  if (!r.has("operator_file")) return;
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

// A photo surface's texture, resolved like operator_file and read now, so that a
// missing or broken photograph is an error at its key, before anything renders.
void read_beyond_table(const yaml::Reader& r, Material& out) {
  const std::string file = r.get_string("texture", out.texture);
  if (!r.has("texture")) return;
  if (file.empty()) r.fail("texture", "an image file expected, got an empty path");
  std::filesystem::path p(file);
  if (p.is_relative() && !r.file().empty() && r.file().front() != '<')
    p = std::filesystem::path(r.file()).parent_path() / p;
  out.texture = p.lexically_normal().string();
  try {
    out.texture_hash = load_photo_texture(out.texture).hash;
  } catch (const std::invalid_argument& e) {
    r.fail("texture", e.what());
  }
}

// controller.script is a motion section of its own.
void read_beyond_table(const yaml::Reader& r, ControllerSetup& out) {
  out.script.type = "none";  // a follower script must be asked for
  scene_parse::parse_motion(r.child("script"), out.script);
}

// The canonical text of what read_beyond_table reads (write_table.hpp).
namespace {

void write_pose(const Pose2& p, const std::string& key, std::string& out) {
  scene_parse::write_line(out, key, scene_parse::canonical_value(std::array<double, 3>{p.x, p.y, p.theta}));
}

}  // namespace

void write_beyond_table(const Obstacle& o, const std::string& prefix, std::string& out) {
  write_pose(o.pose, prefix + "pose", out);
  scene_parse::write_line(out, prefix + "points.size", std::to_string(o.points.size()));
  for (std::size_t i = 0; i < o.points.size(); ++i)
    scene_parse::write_line(out, prefix + "points[" + std::to_string(i) + "]", scene_parse::canonical_value(o.points[i]));
}

void write_beyond_table(const RobotConfig& r, const std::string& prefix, std::string& out) {
  write_pose(r.start, prefix + "start", out);
}

// The recording's samples, not its path: an edited recording is another scene.
void write_beyond_table(const MotionConfig& m, const std::string& prefix, std::string& out) {
  scene_parse::write_line(out, prefix + "operator_samples.size", std::to_string(m.operator_samples.size()));
  for (std::size_t i = 0; i < m.operator_samples.size(); ++i) {
    const OperatorSample& s = m.operator_samples[i];
    scene_parse::write_line(out, prefix + "operator_samples[" + std::to_string(i) + "]",
                            scene_parse::canonical_value(std::array<double, 3>{s.t, s.v, s.omega}));
  }
}

// The photograph's bytes, not its path: an edited photograph is another scene.
void write_beyond_table(const Material& m, const std::string& prefix, std::string& out) {
  if (m.texture.empty()) return;
  char hex[17];
  std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(m.texture_hash));
  scene_parse::write_line(out, prefix + "texture.hash", hex);
}

// The photographs' paths as given (resolved): their files are drawn per sample and each
// sample's labels name the file and its content hash.
void write_beyond_table(const BackgroundRandomisation& b, const std::string& prefix, std::string& out) {
  scene_parse::write_line(out, prefix + "photos", scene_parse::canonical_value(b.photos));
}

void write_beyond_table(const ControllerSetup& c, const std::string& prefix, std::string& out) {
  scene_parse::write_table(world_tables::motion(), c.script, prefix + "script.", out);
}

void write_beyond_table(const CmosEvent& e, const std::string& prefix, std::string& out) {
  scene_parse::write_line(out, prefix + "set", scene_parse::canonical_value(std::array<int, 3>{
                                                   e.set_white_balance_gains, e.set_colour_matrix,
                                                   e.set_illumination_scale}));
}

namespace scene_parse {

void parse_world(const yaml::Reader& r, WorldConfig& out) { read_table(r, world_tables::world(), out); }

void parse_robot(const yaml::Reader& r, RobotConfig& out) { read_table(r, world_tables::robot(), out); }

void parse_motion(const yaml::Reader& r, MotionConfig& out) { read_table(r, world_tables::motion(), out); }

void parse_controller(const yaml::Reader& r, ControllerSetup& out) {
  read_table(r, controller_setup_table(), out);
}

}  // namespace scene_parse

namespace {

// Every corner of a robot's footprint must start inside the arena: Box2D would push
// an overlapping robot out of a wall violently on the first step.
void check_inside(const WorldConfig& w, const RobotConfig& rc) {
  const double hx = 0.5 * w.size[0], hy = 0.5 * w.size[1];
  const double c = std::cos(rc.start.theta), s = std::sin(rc.start.theta);
  for (double a : {-0.5, 0.5}) {
    for (double b : {-0.5, 0.5}) {
      const double x = rc.start.x + a * rc.footprint[0] * c - b * rc.footprint[1] * s;
      const double y = rc.start.y + a * rc.footprint[0] * s + b * rc.footprint[1] * c;
      if (std::abs(x) > hx || std::abs(y) > hy)
        throw core::ConfigError("start", "the footprint at (" + std::to_string(rc.start.x) + ", " +
                                             std::to_string(rc.start.y) + ") reaches outside the arena (" +
                                             std::to_string(w.size[0]) + " x " + std::to_string(w.size[1]) +
                                             " m, centred on 0)");
    }
  }
}

// Measurements arrive one camera period apart: a tolerance no longer than that would
// call every gap between two frames a miss. The rule ties two sections, so it lives here.
void check_miss_tolerance(const ControllerSetup& c, const CameraOptics& camera) {
  const double period = 1.0 / camera.rate_hz;
  if (!(c.miss_tolerance_s > period))
    throw core::ConfigError("miss_tolerance_s", "value " + format_double(c.miss_tolerance_s) +
                                                    " <= the camera period 1/camera.rate_hz = " +
                                                    format_double(period) + " s (allowed > 1/camera.rate_hz)");
}

// The pnp source solves a tag's pose from its four corners: the checker has none. The rule
// ties two sections, so it lives here.
void check_source_kind(const ControllerSetup& c, const IdentifierConfig& identifier) {
  if (c.source == "pnp" && identifier.kind == "checker")
    throw core::ConfigError("source", "value 'pnp' needs a fiducial tag on the leader (leader.identifier.kind is "
                                      "checker; allowed with kind apriltag or aruco, or source vision | oracle)");
}

// A camera centre in the identifier's plane sees every plane point on one image line: no
// homography, no position (vision's plane_homography_from_pinhole refuses it too).
void check_camera_height(const RobotConfig& leader, const RobotConfig& follower) {
  constexpr double kMinHeightDifferenceM = 1e-6;
  const double h = leader.identifier.centre_height_m;
  if (std::abs(follower.camera.height_m - h) < kMinHeightDifferenceM)
    throw core::ConfigError("camera.height_m", "value " + format_double(follower.camera.height_m) +
                                                   " is the identifier's height (leader.identifier.centre_height_m = " +
                                                   format_double(h) +
                                                   "): the camera would see the identifier plane edge-on "
                                                   "(allowed: at least 1e-6 m above or below it)");
}

void check_inside(const yaml::Reader& robot, const WorldConfig& w, const RobotConfig& rc) {
  try {
    check_inside(w, rc);
  } catch (const core::ConfigError& e) {
    robot.fail(e.key(), e.message());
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
  try {
    check_camera_height(s.leader, s.follower);
  } catch (const core::ConfigError& e) {
    follower.fail(e.key(), e.message());
  }
  sp::parse_motion(r.child("leader_motion"), s.leader_motion);
  sp::parse_controller(r.child("controller"), s.controller);
  if (s.controller.type == "script" && s.controller.script.type == "none")
    r.child("controller").fail("script", "controller type 'script' needs controller.script.type");
  try {
    check_source_kind(s.controller, s.leader.identifier);
  } catch (const core::ConfigError& e) {
    r.child("controller").fail(e.key(), e.message());
  }
  sp::parse_camera_optics(r.child("camera"), s.camera);
  try {
    check_miss_tolerance(s.controller, s.camera);
  } catch (const core::ConfigError& e) {
    r.child("controller").fail(e.key(), e.message());
  }
  sp::parse_cmos(r.child("cmos"), s.cmos);
  sp::parse_lighting(r.child("lighting"), s.lighting);
  sp::parse_render_settings(r.child("render"), s.render);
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

void validate(const Scene& s) {
  core::check_section(world_tables::world(), s.world, "world");
  core::check_section(world_tables::robot(), s.leader, "leader");
  core::check_section(world_tables::robot(), s.follower, "follower");
  for (const auto& [name, robot] : {std::pair{"leader", &s.leader}, std::pair{"follower", &s.follower}}) {
    try {
      check_inside(s.world, *robot);
    } catch (const core::ConfigError& e) {
      throw core::ConfigError(std::string(name) + "." + e.key(), e.message());
    }
  }
  try {
    check_camera_height(s.leader, s.follower);
  } catch (const core::ConfigError& e) {
    throw core::ConfigError("follower." + e.key(), e.message());
  }
  core::check_section(world_tables::motion(), s.leader_motion, "leader_motion");
  core::check_section(controller_setup_table(), s.controller, "controller");
  core::check_section(world_tables::motion(), s.controller.script, "controller.script");
  core::check_section(render_tables::optics(), s.camera, "camera");
  try {
    check_source_kind(s.controller, s.leader.identifier);
    check_miss_tolerance(s.controller, s.camera);
  } catch (const core::ConfigError& e) {
    throw core::ConfigError("controller." + e.key(), e.message());
  }
  core::check_section(cmos_tables::config(), s.cmos, "cmos");
  core::check_section(render_tables::lighting(), s.lighting, "lighting");
  core::check_section(render_tables::settings(), s.render, "render");
  for (std::size_t i = 0; i < s.distractors.size(); ++i)
    core::check_section(render_tables::distractor(), s.distractors[i], "distractors[" + std::to_string(i) + "]");
  core::check_section(dataset_tables::config(), s.dataset, "dataset");
}

std::string canonical_scene_text(const Scene& s) {
  namespace sp = scene_parse;
  std::string out;
  sp::write_line(out, "duration", sp::canonical_value(s.duration_s));
  sp::write_line(out, "seed", std::to_string(s.seed));
  sp::write_table(world_tables::world(), s.world, "world.", out);
  sp::write_table(world_tables::robot(), s.leader, "leader.", out);
  sp::write_table(world_tables::robot(), s.follower, "follower.", out);
  sp::write_table(world_tables::motion(), s.leader_motion, "leader_motion.", out);
  sp::write_table(controller_setup_table(), s.controller, "controller.", out);
  sp::write_table(render_tables::optics(), s.camera, "camera.", out);
  sp::write_table(cmos_tables::config(), s.cmos, "cmos.", out);
  sp::write_table(render_tables::lighting(), s.lighting, "lighting.", out);
  sp::write_table(render_tables::settings(), s.render, "render.", out);
  sp::write_line(out, "distractors.size", std::to_string(s.distractors.size()));
  for (std::size_t i = 0; i < s.distractors.size(); ++i)
    sp::write_table(render_tables::distractor(), s.distractors[i], "distractors[" + std::to_string(i) + "].", out);
  sp::write_table(dataset_tables::config(), s.dataset, "dataset.", out);
  return out;
}

std::string scene_hash(const Scene& scene) { return core::fnv1a64_hex(canonical_scene_text(scene)); }

const std::vector<std::string>& scene_key_sections() {
  static const std::vector<std::string> names{"world",  "robot", "leader_motion", "controller",  "camera",
                                              "cmos",   "lighting", "render", "distractors", "dataset"};
  return names;
}

std::vector<core::KeyDoc> scene_keys(const std::string& section) {
  std::vector<core::KeyDoc> rows;
  if (section == "world") core::describe(world_tables::world(), WorldConfig{}, "", rows);
  else if (section == "robot") core::describe(world_tables::robot(), RobotConfig{}, "", rows);
  else if (section == "leader_motion") core::describe(world_tables::motion(), MotionConfig{}, "", rows);
  else if (section == "controller") core::describe(controller_setup_table(), ControllerSetup{}, "", rows);
  else if (section == "camera") core::describe(render_tables::optics(), CameraOptics{}, "", rows);
  else if (section == "cmos") core::describe(cmos_tables::config(), CmosConfig{}, "", rows);
  else if (section == "lighting") core::describe(render_tables::lighting(), LightingConfig{}, "", rows);
  else if (section == "render") core::describe(render_tables::settings(), RenderSettings{}, "", rows);
  else if (section == "distractors") core::describe(render_tables::distractor(), Distractor{}, "[].", rows);
  else if (section == "dataset") core::describe(dataset_tables::config(), DatasetRandomisation{}, "", rows);
  else
    throw std::invalid_argument("unknown scene section '" + section + "' (allowed: " +
                                core::join(scene_key_sections()) + ")");
  return rows;
}

std::string scene_keys_markdown(const std::string& section) {
  // A '|' inside a cell would split it.
  auto cell = [](const std::string& text) {
    std::string out;
    for (char c : text) out += c == '|' ? std::string("\\|") : std::string(1, c);
    return out;
  };
  std::string out = "| key | unit | default | allowed | meaning |\n|---|---|---|---|---|\n";
  for (const core::KeyDoc& k : scene_keys(section))
    out += "| `" + k.key + "` | " + cell(k.unit) + " | " + cell(k.fallback) + " | " + cell(k.allowed) + " | " +
           cell(k.doc) + " |\n";
  return out;
}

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
