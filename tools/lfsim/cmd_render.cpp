// `lfsim render`: one frame of a scene through the renderer and the CMOS camera, with
// its ground-truth labels (docs/rendering.md).
#include "command.hpp"

#include "lfsim/sim/camera/cmos.hpp"
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/sim/scene.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <system_error>
#include <unistd.h>
#include <vector>

namespace lfsim::cli {
namespace {

struct RenderOptions {
  std::string scene;
  double time = -1.0;
  long long frame = -1;
  std::string out;
  std::string labels;
  std::string camera;
  std::vector<std::string> sets;
};

// Written next to the target and renamed over it: a reader never sees half a file.
void write_atomically(const std::string& path, const std::string& bytes) {
  const std::filesystem::path target(path);
  const std::filesystem::path tmp = target.string() + ".tmp." + std::to_string(::getpid());
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw WorkFailed(path + ": cannot write (" + tmp.string() + ")");
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    f.close();
    if (!f) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw WorkFailed(path + ": write failed");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, target, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw WorkFailed(path + ": cannot rename the temporary file into place");
  }
}

// The robots' poses at time t.
// WIRING POINT: these are the scene's start poses. With the physics world available,
// replace the body by: sim::World world(scene); world.advance_to(t);
// const auto g = world.truth(); return {t, g.leader, g.follower};
sim::RenderState poses_at(const sim::Scene& scene, double t) {
  return {t, scene.leader.start, scene.follower.start};
}

int run_render(const RenderOptions& o) {
  if (o.time >= 0.0 && o.frame >= 0) throw UsageError("--time and --frame are exclusive");
  if (o.out.empty()) throw UsageError("--out is required");
  const std::string ext = std::filesystem::path(o.out).extension().string();
  if (ext != ".png") throw UsageError("--out " + o.out + ": must end in .png");
  std::vector<sim::Override> overrides;
  for (const std::string& s : o.sets) overrides.push_back(sim::parse_override(s));
  sim::Scene scene = sim::load_scene_or_default(o.scene, overrides);
  if (!o.camera.empty()) scene.cmos = sim::cmos_preset(o.camera);

  const double rate = scene.camera.rate_hz;
  const long long frame = o.frame >= 0 ? o.frame : static_cast<long long>(std::floor(std::max(0.0, o.time) * rate + 1e-9));
  const double t = o.frame >= 0 ? static_cast<double>(o.frame) / rate : std::max(0.0, o.time);

  sim::Renderer renderer(scene);
  const sim::RenderOutput& r = renderer.render(poses_at(scene, t));
  // One frame in isolation: auto-exposure starts from its initial state; the follower's
  // motion during the exposure (motion blur) needs the world's twist and is zero here.
  sim::CmosCamera camera(scene.cmos, scene.seed);
  const cv::Mat bgr = camera.capture(r.radiance, t, static_cast<std::uint64_t>(frame));
  sim::FrameLabels labels = r.labels;
  labels.frame = frame;
  labels.camera_effects = camera.last_parameters();

  std::vector<unsigned char> png;
  if (!cv::imencode(".png", bgr, png)) throw WorkFailed(o.out + ": PNG encoding failed");
  write_atomically(o.out, std::string(png.begin(), png.end()));
  if (!o.labels.empty()) {
    nlohmann::json j = labels.to_json();
    j["scene"] = scene.name;
    j["seed"] = scene.seed;
    write_atomically(o.labels, j.dump(2) + "\n");
  }
  std::cout << "render " << scene.name << ": frame " << frame << " (t = " << t << " s) -> " << o.out
            << (o.labels.empty() ? "" : ", labels -> " + o.labels) << '\n';
  return kExitOk;
}

const Register reg(30, [](CLI::App& root) {
  auto opts = std::make_shared<RenderOptions>();
  CLI::App* app = root.add_subcommand("render", "Render one camera frame of a scene with its ground-truth labels");
  app->add_option("scene", opts->scene, "Scene YAML file (default: the built-in scene)");
  auto* time = app->add_option("--time", opts->time, "Scene time in seconds")->check(CLI::Range(0.0, 1e6));
  auto* frame = app->add_option("--frame", opts->frame, "Frame index at the camera rate (t = N / rate_hz)")
                    ->check(CLI::Range(0LL, 100000000LL));
  time->excludes(frame);
  app->add_option("--out", opts->out, "Output image (.png, 8-bit from the CMOS camera)")->required();
  app->add_option("--labels", opts->labels, "Write the frame's labels as JSON");
  app->add_option("--camera", opts->camera, "CMOS preset (ideal, normal, green-cast, weak-light, bright-light); "
                                             "default: the scene's");
  app->add_option("--set", opts->sets, "Override a scene key: key.path=value (repeatable)");
  return Command{app, [opts] { return run_render(*opts); }};
});

}  // namespace
}  // namespace lfsim::cli
