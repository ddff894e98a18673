// `lfsim render`: one frame of a scene through the renderer and the CMOS camera, with
// its ground-truth labels (docs/rendering.md).
#include "command.hpp"
#include "common.hpp"

#include "lfsim/harness/simulation.hpp"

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
  SceneArgs scene;
  double time = -1.0;
  long long frame = -1;
  std::string out;
  std::string labels;
};

// Frame N of a scene is frame N of `lfsim run` on it: the closed loop runs up to that
// frame, so the poses, the auto-exposure history and the motion blur are the ones the
// loop would see. What cannot reach frame N is skipped (RunOptions::only_frame): for a
// parked or scripted follower the calibration and the detection, and without
// auto-exposure the earlier frames' images too.
int run_render(const RenderOptions& o) {
  const std::string ext = std::filesystem::path(o.out).extension().string();
  if (ext != ".png") throw UsageError("--out " + o.out + ": must end in .png");
  OutputSet outputs;
  const std::size_t image_out = outputs.add("--out", o.out);
  const std::size_t labels_out = o.labels.empty() ? 0 : outputs.add("--labels", o.labels, OutputSet::Stdout::allowed);
  const sim::Scene scene = load_scene(o.scene);
  sim::choose_render_threads(1);

  const double rate = scene.camera.rate_hz;
  const long long frame =
      o.frame >= 0 ? o.frame : static_cast<long long>(std::floor(std::max(0.0, o.time) * rate + 1e-9));
  const double t = static_cast<double>(frame) / rate;
  // The loop's frames are those with N / rate_hz before the scene's end.
  const long long last = static_cast<long long>(std::ceil(scene.duration_s * rate)) - 1;
  if (frame > last)
    throw UsageError((o.frame >= 0 ? "--frame " + std::to_string(o.frame) : "--time " + format_double(o.time)) +
                     ": past the end of scene " + scene.name + " (duration " + format_double(scene.duration_s) +
                     " s: frames 0.." + std::to_string(last) + " at " + format_double(rate) + " Hz)");

  harness::Simulation simulation(scene);
  harness::RunOptions run;
  run.duration_s = t + 0.5 / rate;
  run.only_frame = frame;
  cv::Mat image;
  nlohmann::json labels;
  run.on_frame = [&](const harness::FrameView& v) {
    image = v.image.clone();
    labels = v.labels.to_json();
  };
  run.stop_when = [&](const control::FrameRecord&) { return !image.empty(); };
  simulation.run(run);
  if (image.empty()) throw WorkFailed("frame " + std::to_string(frame) + " was not reached");

  outputs.put_image(image_out, image);
  if (!o.labels.empty()) {
    labels["scene"] = scene.name;
    labels["seed"] = scene.seed;
    outputs.put(labels_out, labels.dump(2) + "\n");
  }
  outputs.commit();
  (outputs.uses_stdout() ? std::cerr : std::cout) << "render " << scene.name << ": frame " << frame << " (t = " << t << " s) -> " << o.out
            << (o.labels.empty() ? "" : ", labels -> " + o.labels) << '\n';
  return kExitOk;
}

const Register reg(30, [](CLI::App& root) {
  auto opts = std::make_shared<RenderOptions>();
  CLI::App* app = root.add_subcommand("render", "Render one camera frame of a scene with its ground-truth labels");
  add_scene_options(app, opts->scene, true);
  auto* time = app->add_option("--time", opts->time, "Scene time in seconds")->check(CLI::Range(0.0, 1e6));
  auto* frame = app->add_option("--frame", opts->frame, "Frame index at the camera rate (t = N / rate_hz)")
                    ->check(CLI::Range(0LL, 100000000LL));
  time->excludes(frame);
  app->add_option("--out", opts->out, "Output image (.png, 8-bit from the CMOS camera)")->required();
  app->add_option("--labels", opts->labels, "Write the frame's labels as JSON (- for standard output)");
  return Command{app, [opts] { return run_render(*opts); }};
});

}  // namespace
}  // namespace lfsim::cli
