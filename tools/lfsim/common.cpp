#include "common.hpp"

#include "command.hpp"
#include "lfsim/io/atomic_file.hpp"

#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace lfsim::cli {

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

void write_file_atomic(const std::string& path, const std::string& bytes) {
  try {
    io::write_file_atomic(path, bytes);
  } catch (const std::system_error& e) {
    throw WorkFailed(path + ": cannot write: " + e.code().message());
  }
}

void write_image_atomic(const std::string& path, const cv::Mat& image) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  const bool jpeg = ext == ".jpg" || ext == ".jpeg";
  if (!jpeg && ext != ".png") throw UsageError(path + ": image output must end in .png, .jpg or .jpeg");
  std::vector<unsigned char> buf;
  const std::vector<int> params = jpeg ? std::vector<int>{cv::IMWRITE_JPEG_QUALITY, 95}
                                       : std::vector<int>{cv::IMWRITE_PNG_COMPRESSION, 3};
  if (!cv::imencode(jpeg ? ".jpg" : ".png", image, buf, params)) throw WorkFailed(path + ": cannot encode");
  write_file_atomic(path, std::string(buf.begin(), buf.end()));
}

void ensure_directory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw WorkFailed(dir + ": cannot create output directory" + (ec ? ": " + ec.message() : ""));
}

}  // namespace lfsim::cli
