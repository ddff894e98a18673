// Pieces shared by the CLI's subcommands: scene arguments and the output set.
#pragma once

#include "lfsim/core/format.hpp"  // format_double
#include "lfsim/core/shard.hpp"
#include "lfsim/io/atomic_file.hpp"
#include "lfsim/sim/scene.hpp"

#include <CLI/CLI.hpp>
#include <opencv2/core.hpp>

#include <cstdint>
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

// --jobs N (1..core::kMaxJobs) and --shards N (1..core::kMaxShards), with the same limits
// and messages on every subcommand; `help` is followed by the allowed range.
CLI::Option* add_jobs_option(CLI::App* app, unsigned& jobs, const std::string& help);
CLI::Option* add_shards_option(CLI::App* app, std::uint64_t& shards, const std::string& help);

// Encodes `image` as PNG (or JPEG, by the path's extension); UsageError for another
// extension, WorkFailed when the encoder fails.
std::string encode_image(const std::string& path, const cv::Mat& image);

// Creates the output directory `dir` (and parents) if missing. UsageError when `dir`, or
// a folder on the way to it, is something other than a directory; WorkFailed otherwise.
void ensure_directory(const std::string& flag, const std::string& dir);

// The files one command writes, checked before its work and made visible together after
// it (docs/errors.md, "Outputs"): every output is staged (its bytes in a temporary file
// beside it) as soon as they are ready, and commit() renames them all at the end. A
// command that fails before commit() leaves none of them and no temporary.
class OutputSet {
 public:
  enum class Stdout { refused, allowed };  // whether "-" means standard output

  // Checks option `flag`'s `path` now: "-" where allowed, a regular or absent file in an
  // existing directory, a character device or FIFO (written in place), or a symbolic link
  // to one of these. Throws UsageError "FLAG PATH: problem". Returns the output's index.
  std::size_t add(const std::string& flag, const std::string& path, Stdout to_stdout = Stdout::refused);
  // As add(), for an image: the path must end in .png, .jpg or .jpeg.
  std::size_t add_image(const std::string& flag, const std::string& path);

  // Stages output `i`'s bytes (with `fsync`, synced before the rename: survives a power
  // loss); WorkFailed naming the path when the disk refuses them.
  void put(std::size_t i, const std::string& bytes, bool fsync = false);
  void put_image(std::size_t i, const cv::Mat& image);
  // Stages output `i` as `tmp`, a file the caller writes (now or later) beside it; it is
  // deleted with the other temporaries if the command fails.
  void adopt(std::size_t i, const std::string& tmp);

  // Writes devices, FIFOs and standard output, then renames every staged file into place.
  void commit();

  bool uses_stdout() const;
  const std::string& path(std::size_t i) const { return outputs_.at(i).path; }

 private:
  struct Output {
    std::string flag, path;
    bool to_stdout = false;
    io::OutputTarget target;
    io::StagedFile staged;
    std::string stdout_bytes;
  };
  std::vector<Output> outputs_;
};

}  // namespace lfsim::cli
