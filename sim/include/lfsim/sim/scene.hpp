// A scene: everything that defines one lfsim run. Loaded from YAML (docs/scenes.md)
// or the built-in default, with `--set key.path=value` overrides.
#pragma once

#include "lfsim/sim/camera/cmos_config.hpp"
#include "lfsim/sim/dataset_randomisation.hpp"
#include "lfsim/sim/render/render_config.hpp"
#include "lfsim/sim/world_config.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace lfsim::sim {

struct Scene {
  std::string name = "default";
  std::string source = "<built-in>";  // file the scene came from
  double duration_s = 30.0;   // s
  std::uint64_t seed = 1;     // seeds every random process of the run
  WorldConfig world;
  RobotConfig leader;
  RobotConfig follower;
  MotionConfig leader_motion;
  ControllerSetup controller;
  CameraOptics camera;
  CmosConfig cmos;
  LightingConfig lighting;
  RenderSettings render;  // the OpenGL back-end
  std::vector<Distractor> distractors;
  DatasetRandomisation dataset;  // `lfsim dataset` only
};

// One `--set key.path=value` override. `value` is parsed as YAML ("0.5", "[1, 2]",
// "true", "figure-eight"); list elements are addressed as `key[2]` or `key.2`.
struct Override {
  std::string path;
  std::string value;
};

// Parses "key.path=value"; throws std::invalid_argument naming the text if malformed.
Override parse_override(const std::string& text);

// Loads a scene file. Unknown keys, wrong types and out-of-range values throw
// std::invalid_argument("FILE:LINE: key.path: what is wrong (allowed ...)").
Scene load_scene(const std::string& path, const std::vector<Override>& overrides = {});

// The built-in default scene compiled into the binary (a figure-eight with a
// lighting change and a green cast part-way).
Scene default_scene(const std::vector<Override>& overrides = {});

// Loads `path`, or the built-in default when `path` is empty.
Scene load_scene_or_default(const std::string& path, const std::vector<Override>& overrides = {});

// Parses YAML text (used for the built-in default and by tests); `source_name`
// appears in error messages.
Scene parse_scene(const std::string& yaml_text, const std::string& source_name,
                  const std::vector<Override>& overrides = {});

// Throws std::invalid_argument "section.key: what is wrong (allowed ...)" for the first
// value of a scene built in code outside the section tables, the same limits the
// parser reports at FILE:LINE.
void validate(const Scene& scene);

// The scene as canonical text: every value of every section, one `key=value` line each
// in key-table order (numbers as the shortest decimal that reads back exactly), the
// poses, polyline points and operator samples the tables cannot hold, and the duration
// and seed; not `name` or `source`, which change no simulated value. Equal exactly when
// the loaded scenes are equal, so comments, whitespace, key order and `--set` versus
// editing the file do not change it.
std::string canonical_scene_text(const Scene& scene);

// FNV-1a 64 of canonical_scene_text, as 16 hex digits: what `lfsim dataset` records as
// the scene a dataset was made from.
std::string scene_hash(const Scene& scene);

// The sections with a key table, in file order: world, robot (the keys of both
// leader: and follower:), leader_motion (and controller.script), controller, camera,
// cmos, lighting, distractors (each list item), dataset.
const std::vector<std::string>& scene_key_sections();

// The keys of one section, relative to it ("floor.pattern", "schedule[].t"), with unit,
// default, allowed values and doc; throws std::invalid_argument for an unknown section.
std::vector<core::KeyDoc> scene_keys(const std::string& section);

// scene_keys(section) as a Markdown table (the key tables of docs/scenes.md).
std::string scene_keys_markdown(const std::string& section);

}  // namespace lfsim::sim
