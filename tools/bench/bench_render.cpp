// BM_Render: draw + readback of the follower's view of the built-in default scene.
//   BM_Render/640x480, BM_Render/320x240  the scene's own settings (one sample per
//                                         pixel, no distortion), leader moving so no
//                                         frame repeats
//   BM_Render/640x480/msaa4               msaa_samples = 4 (edges within 1/8 px)
//   BM_Render/640x480/distorted           Brown distortion on (adds the remap)
// llvmpipe's thread count comes from LP_NUM_THREADS (default: all cores). The counter
// `process_cpu_ms` is the CPU time of the whole process (llvmpipe's rasteriser threads
// included) per frame: on a loaded machine it, not the wall time, says what a frame costs.
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/sim/scene.hpp"

#include <benchmark/benchmark.h>

#include <sys/resource.h>

#include <algorithm>
#include <cmath>

namespace {

using namespace lfsim::sim;

double process_cpu_s() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

void run(benchmark::State& state, int w, int h, int msaa, bool distorted) {
  Scene scene = default_scene();
  scene.camera.width = w;
  scene.camera.height = h;
  scene.camera.msaa_samples = msaa;
  if (distorted) scene.camera.dist = {-0.25, 0.08, 0.001, -0.001, 0.0};
  Renderer renderer(scene);
  RenderState st{0.0, scene.leader.start, scene.follower.start};
  std::int64_t frame = 0;
  renderer.render(st);  // first frame compiles the shader variants
  const double cpu0 = process_cpu_s();
  for (auto _ : state) {
    // A small sway of the leader so every frame differs.
    st.t = static_cast<double>(frame) / 30.0;
    st.leader.x = scene.leader.start.x + 0.05 * std::sin(0.1 * static_cast<double>(frame));
    const RenderOutput& out = renderer.render(st);
    benchmark::DoNotOptimize(out.radiance.data);
    ++frame;
  }
  state.counters["process_cpu_ms"] = 1e3 * (process_cpu_s() - cpu0) / static_cast<double>(std::max<std::int64_t>(frame, 1));
  state.SetItemsProcessed(frame);
  state.counters["fps"] = benchmark::Counter(static_cast<double>(frame), benchmark::Counter::kIsRate);
  state.SetLabel(renderer.gl_description());
}

void BM_Render_640x480(benchmark::State& s) { run(s, 640, 480, 1, false); }
void BM_Render_320x240(benchmark::State& s) { run(s, 320, 240, 1, false); }
void BM_Render_640x480_msaa4(benchmark::State& s) { run(s, 640, 480, 4, false); }
void BM_Render_640x480_distorted(benchmark::State& s) { run(s, 640, 480, 1, true); }

}  // namespace

BENCHMARK(BM_Render_640x480)->Name("BM_Render/640x480")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Render_320x240)->Name("BM_Render/320x240")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Render_640x480_msaa4)->Name("BM_Render/640x480/msaa4")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Render_640x480_distorted)
    ->Name("BM_Render/640x480/distorted")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
