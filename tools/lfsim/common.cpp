#include "common.hpp"

#include "command.hpp"
#include "lfsim/io/atomic_file.hpp"

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <system_error>
#include <unistd.h>

namespace lfsim::cli {

CLI::Option* add_jobs_option(CLI::App* app, unsigned& jobs, const std::string& help) {
  return app->add_option("--jobs", jobs, help + ", 1.." + std::to_string(core::kMaxJobs))
      ->check(CLI::Range(1u, core::kMaxJobs));
}

CLI::Option* add_shards_option(CLI::App* app, std::uint64_t& shards, const std::string& help) {
  return app->add_option("--shards", shards, help + ", 1.." + std::to_string(core::kMaxShards))
      ->check(CLI::Range(std::uint64_t{1}, core::kMaxShards));
}

void add_scene_options(CLI::App* app, SceneArgs& args, bool with_camera) {
  app->add_option("scene", args.file, "Scene file (YAML, docs/scenes.md); default: the built-in scene");
  app->add_option("--set", args.sets, "Override a scene key: key.path=value (repeatable)")
      ->type_name("KEY=VALUE");
  if (with_camera)
    app->add_option("--camera", args.camera,
                    "Camera preset: ideal, normal, green-cast, weak-light, bright-light "
                    "(same as --set cmos.preset=NAME)")
        ->check([](const std::string& name) {
          return name.empty() ? std::string("empty preset name (allowed: ideal, normal, green-cast, weak-light, "
                                            "bright-light)")
                              : std::string();
        });
}

sim::Scene load_scene(const SceneArgs& args) {
  std::vector<sim::Override> overrides;
  if (!args.camera.empty()) overrides.push_back({"cmos.preset", args.camera});
  for (const std::string& s : args.sets) overrides.push_back(sim::parse_override(s));
  return sim::load_scene_or_default(args.file, overrides);
}

std::string encode_image(const std::string& path, const cv::Mat& image) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const bool jpeg = ext == ".jpg" || ext == ".jpeg";
  if (!jpeg && ext != ".png") throw UsageError(path + ": image output must end in .png, .jpg or .jpeg");
  std::vector<unsigned char> buf;
  const std::vector<int> params = jpeg ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, 95}
                                       : std::vector<int>{cv::IMWRITE_PNG_COMPRESSION, 3};
  if (!cv::imencode(jpeg ? ".jpg" : ".png", image, buf, params)) throw WorkFailed(path + ": cannot encode");
  return std::string(buf.begin(), buf.end());
}

void ensure_directory(const std::string& flag, const std::string& dir) {
  namespace fs = std::filesystem;
  if (dir == "-") throw UsageError(flag + " -: an output directory expected, not standard output (./- names a directory called -)");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (!ec && fs::is_directory(dir)) return;
  for (fs::path q = dir; !q.empty(); q = q.parent_path()) {
    std::error_code ignored;
    if (fs::exists(q, ignored) && !fs::is_directory(q, ignored))
      throw UsageError(flag + " " + dir + ": '" + q.string() + "' is not a directory (an output directory expected)");
    if (q == q.parent_path()) break;
  }
  throw WorkFailed(dir + ": cannot create the output directory" + (ec ? ": " + ec.message() : std::string()));
}

std::size_t OutputSet::add(const std::string& flag, const std::string& path, Stdout to_stdout) {
  Output o;
  o.flag = flag;
  o.path = path;
  if (path == "-") {
    if (to_stdout == Stdout::refused)
      throw UsageError(flag + " -: standard output is not offered for this output (write ./- for a file named -)");
    if (uses_stdout()) throw UsageError(flag + " -: standard output is already another output");
    o.to_stdout = true;
  } else {
    o.target = io::resolve_output(path);
    if (o.target.kind == io::OutputKind::refused) throw UsageError(flag + " " + path + ": " + o.target.problem);
    // Two outputs on one file: the second rename would destroy the first.
    if (o.target.kind != io::OutputKind::stream) {
      std::error_code ec;
      const std::filesystem::path mine = std::filesystem::weakly_canonical(o.target.path, ec);
      for (const Output& other : outputs_) {
        if (other.to_stdout || other.target.kind == io::OutputKind::stream) continue;
        std::error_code ec2;
        if (std::filesystem::weakly_canonical(other.target.path, ec2) == mine)
          throw UsageError(flag + " " + path + ": the same file as " + other.flag + " " + other.path);
      }
    }
  }
  outputs_.push_back(std::move(o));
  return outputs_.size() - 1;
}

std::size_t OutputSet::add_image(const std::string& flag, const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext != ".png" && ext != ".jpg" && ext != ".jpeg")
    throw UsageError(flag + " " + path + ": image output must end in .png, .jpg or .jpeg");
  return add(flag, path);
}

void OutputSet::put(std::size_t i, const std::string& bytes, bool fsync) {
  Output& o = outputs_.at(i);
  if (o.to_stdout) {
    o.stdout_bytes = bytes;
    return;
  }
  try {
    o.staged = io::StagedFile(o.path, bytes, {.tmp = {}, .fsync = fsync});
  } catch (const std::system_error& e) {
    throw WorkFailed(o.path + ": cannot write: " + e.code().message());
  }
}

void OutputSet::put_image(std::size_t i, const cv::Mat& image) { put(i, encode_image(path(i), image)); }

void OutputSet::adopt(std::size_t i, const std::string& tmp) {
  Output& o = outputs_.at(i);
  try {
    o.staged = io::StagedFile::adopt(o.path, tmp);
  } catch (const std::system_error& e) {
    throw WorkFailed(o.path + ": cannot write: " + e.code().message());
  }
}

void OutputSet::commit() {
  const auto commit_one = [](Output& o) {
    try {
      o.staged.commit();
    } catch (const std::system_error& e) {
      throw WorkFailed(o.path + ": cannot write: " + e.code().message());
    }
  };
  // In-place writes first: they are what fails in practice (a full device, a closed
  // pipe), and then no file has been renamed into place yet. A rename of a staged file
  // fails only when the folder changed under the command.
  for (Output& o : outputs_) {
    if (o.to_stdout)
      std::cout << o.stdout_bytes;
    else if (o.target.kind == io::OutputKind::stream)
      commit_one(o);
  }
  for (Output& o : outputs_)
    if (!o.to_stdout && o.target.kind != io::OutputKind::stream) commit_one(o);
}

bool OutputSet::uses_stdout() const {
  for (const Output& o : outputs_)
    if (o.to_stdout) return true;
  return false;
}

}  // namespace lfsim::cli
