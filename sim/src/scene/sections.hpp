// Parsers for the sections of a scene file (docs/scenes.md). Each one reads every key
// of its section through `r` and calls r.finish(), so unknown keys are errors.
// scene.cpp assembles them; each section's parser lives beside the code that uses it.
#pragma once

#include "lfsim/sim/scene.hpp"
#include "scene/yaml_reader.hpp"

namespace lfsim::sim::scene_parse {

// scene.cpp / world sections
void parse_world(const yaml::Reader& r, WorldConfig& out);
void parse_robot(const yaml::Reader& r, RobotConfig& out);
void parse_motion(const yaml::Reader& r, MotionConfig& out);
void parse_controller(const yaml::Reader& r, ControllerSetup& out);

// parse_render.cpp
void parse_camera_optics(const yaml::Reader& r, CameraOptics& out);
void parse_lighting(const yaml::Reader& r, LightingConfig& out);
void parse_render_settings(const yaml::Reader& r, RenderSettings& out);
void parse_distractor(const yaml::Reader& r, Distractor& out);

// parse_cmos.cpp
void parse_cmos(const yaml::Reader& r, CmosConfig& out);

// parse_dataset.cpp
void parse_dataset(const yaml::Reader& r, DatasetRandomisation& out);

}  // namespace lfsim::sim::scene_parse
