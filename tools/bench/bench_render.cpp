// BM_Render: draw + readback of the follower's view of the built-in default scene.
//   BM_Render/640x480, BM_Render/320x240  the scene's own settings (one sample per
//                                         pixel, no distortion), leader moving so no
//                                         frame repeats
//   BM_Render/640x480/msaa4               msaa_samples = 4 (edges within 1/8 px)
//   BM_Render/640x480/distorted           Brown distortion on (adds the remap)
//   BM_Render/640x480/redressed           a new floor and 6 new distractors before every
//                                         frame (Renderer::set_world_dressing, as a
//                                         randomised dataset does per sample)
// llvmpipe's thread count comes from LP_NUM_THREADS (default: all cores). The counter
// `process_cpu_ms` is the CPU time of the whole process (llvmpipe's rasteriser threads
// included) per frame: on a loaded machine it, not the wall time, says what a frame costs.
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/sim/scene.hpp"

#include "lfsim/test/cpu_timer.hpp"

#include <benchmark/benchmark.h>

#include <algorithm>
#include <array>
#include <cmath>

namespace {

using namespace lfsim::sim;

// Two dressings to alternate between: a different floor pattern and six distractors.
struct Dressing {
  Material floor;
  std::vector<Distractor> distractors;
};
std::array<Dressing, 2> dressings(const Scene& scene) {
  std::array<Dressing, 2> d;
  const lfsim::Pose2 f = scene.follower.start;
  for (std::size_t k = 0; k < 2; ++k) {
    d[k].floor = {k == 0 ? "wood" : "carpet", {0.5, 0.45, 0.4}, 0.2 + 0.1 * static_cast<double>(k)};
    for (int i = 0; i < 6; ++i) {
      const double a = f.theta + 0.4 * (i - 2.5), r = 0.8 + 0.2 * static_cast<double>(i + k);
      const std::string shape = i % 3 == 0 ? "box" : i % 3 == 1 ? "sphere" : "plate";
      d[k].distractors.push_back({shape, {f.x + r * std::cos(a), f.y + r * std::sin(a), 0.05},
                                  {0.1, shape == "plate" ? 0.01 : 0.1, 0.1}, {0.7, 0.05, 0.05}});
    }
  }
  return d;
}

void run(benchmark::State& state, int w, int h, int msaa, bool distorted, bool redress = false) {
  Scene scene = default_scene();
  scene.camera.width = w;
  scene.camera.height = h;
  scene.camera.msaa_samples = msaa;
  if (distorted) scene.camera.dist = {-0.25, 0.08, 0.001, -0.001, 0.0};
  Renderer renderer(scene);
  const std::array<Dressing, 2> dressing = dressings(scene);
  RenderState st{0.0, scene.leader.start, scene.follower.start};
  std::int64_t frame = 0;
  renderer.render(st);  // first frame compiles the shader variants
  const double cpu0 = lfsim::test::process_cpu_seconds();
  for (auto _ : state) {
    // A small sway of the leader so every frame differs.
    st.t = static_cast<double>(frame) / 30.0;
    st.leader.x = scene.leader.start.x + 0.05 * std::sin(0.1 * static_cast<double>(frame));
    if (redress) {
      const Dressing& d = dressing[static_cast<std::size_t>(frame % 2)];
      renderer.set_world_dressing(d.floor, d.distractors);
    }
    const RenderOutput& out = renderer.render(st);
    benchmark::DoNotOptimize(out.radiance.data);
    ++frame;
  }
  state.counters["process_cpu_ms"] = 1e3 * (lfsim::test::process_cpu_seconds() - cpu0) / static_cast<double>(std::max<std::int64_t>(frame, 1));
  state.SetItemsProcessed(frame);
  state.counters["fps"] = benchmark::Counter(static_cast<double>(frame), benchmark::Counter::kIsRate);
  state.SetLabel(renderer.gl_description());
}

void BM_Render_640x480(benchmark::State& s) { run(s, 640, 480, 1, false); }
void BM_Render_320x240(benchmark::State& s) { run(s, 320, 240, 1, false); }
void BM_Render_640x480_msaa4(benchmark::State& s) { run(s, 640, 480, 4, false); }
void BM_Render_640x480_distorted(benchmark::State& s) { run(s, 640, 480, 1, true); }
void BM_Render_640x480_redressed(benchmark::State& s) { run(s, 640, 480, 1, false, true); }

}  // namespace

BENCHMARK(BM_Render_640x480)->Name("BM_Render/640x480")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Render_320x240)->Name("BM_Render/320x240")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Render_640x480_msaa4)->Name("BM_Render/640x480/msaa4")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Render_640x480_distorted)
    ->Name("BM_Render/640x480/distorted")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_Render_640x480_redressed)
    ->Name("BM_Render/640x480/redressed")
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
