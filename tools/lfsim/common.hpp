// Pieces shared by the CLI's subcommands: scene arguments and atomic file output.
#pragma once

#include "lfsim/core/format.hpp"  // format_double
#include "lfsim/sim/scene.hpp"

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace lfsim::cli {

// The scene a subcommand runs: an optional positional SCENE file (empty = the built-in
// default), repeated --set key.path=value overrides and, where offered, --camera NAME
// (the same as --set cmos.preset=NAME).
struct SceneArgs {
  std::string file;
  std::vector<std::string> sets;
  std::string camera;
};

// Adds SCENE, --set and (if `with_camera`) --camera to `app`.
void add_scene_options(CLI::App* app, SceneArgs& args, bool with_camera);

// Loads the scene with its overrides; bad files or values throw std::invalid_argument.
sim::Scene load_scene(const SceneArgs& args);

// Writes `bytes` to `path` via a temporary file in the same folder and a rename, so a
// reader never sees a half-written file; throws WorkFailed naming the path.
void write_file_atomic(const std::string& path, const std::string& bytes);

// Encodes `image` as PNG (or JPEG, by the path's extension) and writes it atomically.
void write_image_atomic(const std::string& path, const cv::Mat& image);

// Creates `dir` (and parents) if missing; throws WorkFailed naming it otherwise.
void ensure_directory(const std::string& dir);

}  // namespace lfsim::cli
