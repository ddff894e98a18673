// What one frame of the renderer costs on the default scene, with the procedural patterns
// box-filtered (camera.pattern_filter: box, the default) or point-sampled (none): the
// wall and process CPU time per frame, and a function, render_frames, that holds every
// measured draw, so that an instruction count of the frames alone (startup and shader
// compilation left out) comes from callgrind:
//
//   LP_NUM_THREADS=0 valgrind --tool=callgrind --toggle-collect='*render_frames*'
//       build/tools/lfsim_eval_render_cost --pattern-filter box --frames 10
//
// (one command line).
//
// LP_NUM_THREADS=0 keeps llvmpipe's rasterisation in the calling thread, where the toggle
// sees it. The frames are the states of one closed-loop run of the built-in scene, one per
// second from t = 2 s (frames 60, 90, ...), each drawn once after a first frame that
// compiles the shader variants (docs/performance.md, "The pattern filter").
//
//   lfsim_eval_render_cost [--pattern-filter box|none] [--frames N]
#include "eval_args.hpp"
#include "lfsim/harness/simulation.hpp"
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/sim/scene.hpp"

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <vector>

namespace {

using namespace lfsim;

constexpr int kMaxFrames = 28;  // frame 60 + 30 (N - 1) stays within the scene's 30 s run

double cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Every measured draw, and nothing else: the callgrind toggle's function. The sum keeps
// the readback from being optimised away.
__attribute__((noinline)) double render_frames(sim::Renderer& renderer, const std::vector<sim::RenderState>& states) {
  double sum = 0.0;
  for (const sim::RenderState& s : states) sum += renderer.render(s).radiance.at<cv::Vec3f>(0, 0)[1];
  return sum;
}

constexpr lfsim::eval::ToolArgs kArgs{"lfsim_eval_render_cost"};

}  // namespace

int main(int argc, char** argv) {
  int frames = 10;
  std::string filter = "box";
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) kArgs.error(a.substr(0, 40) + ": unknown flag or missing value");
    if (a == "--frames") {
      frames = static_cast<int>(kArgs.count(a, argv[++i], 1, kMaxFrames));
    } else if (a == "--pattern-filter") {
      filter = argv[++i];
      if (filter != "box" && filter != "none") kArgs.error("--pattern-filter: '" + filter.substr(0, 40) + "' is not box or none");
    } else {
      kArgs.error(a.substr(0, 40) + ": unknown flag (allowed: --frames, --pattern-filter)");
    }
  }
  sim::Scene scene = sim::default_scene();
  std::vector<sim::RenderState> states;
  const std::int64_t first = 60, step = 30, last = first + step * (frames - 1);
  {
    harness::Simulation simulation(scene);
    harness::RunOptions run;
    run.duration_s = (static_cast<double>(last) + 0.5) / scene.camera.rate_hz;
    std::int64_t f = -1;  // on_frame sees every camera frame in order
    run.on_frame = [&](const harness::FrameView& v) {
      ++f;
      if (f >= first && (f - first) % step == 0) states.push_back({v.labels.t, v.labels.leader, v.labels.follower});
    };
    simulation.run(run);
  }
  if (static_cast<int>(states.size()) != frames) {
    std::fprintf(stderr, "lfsim_eval_render_cost: the run gave %zu of %d frames\n", states.size(), frames);
    return 1;
  }
  scene.camera.pattern_filter = filter;
  sim::Renderer renderer(scene);
  renderer.render(states.front());  // compiles the shader variants
  const double cpu0 = cpu_seconds();
  const auto wall0 = std::chrono::steady_clock::now();
  const double sum = render_frames(renderer, states);
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double cpu = cpu_seconds() - cpu0;
  const char* lp = std::getenv("LP_NUM_THREADS");
  std::printf("pattern_filter %s, %dx%d, %d frames, LP_NUM_THREADS %s, back-end %s: wall %.3f ms/frame, process CPU %.3f ms/frame (checksum %.6g)\n",
              filter.c_str(), scene.camera.width, scene.camera.height, frames, lp ? lp : "unset",
              renderer.backend().c_str(), 1e3 * wall / frames, 1e3 * cpu / frames, sum);
  return 0;
}
