// BM_EndToEnd: the whole closed loop (physics + render + camera + vision + control) on
// the built-in default scene, frames per second of simulated camera frames.
//   BM_EndToEnd/640x480, BM_EndToEnd/320x240
// Each iteration runs 5 simulated seconds (150 frames at 30 Hz) from the scene's start,
// on a calibration made once beforehand (calibration is not part of the loop's cost).
// Counters: fps (frames per wall second), realtime (simulated / wall seconds), and the
// wall milliseconds per frame of each stage. `process_cpu_ms` is the CPU time of the
// whole process per frame (llvmpipe's rasteriser threads included); with LP_NUM_THREADS=0
// the renderer draws on the calling thread and the loop runs on one core.
#include "lfsim/harness/calibrate_sim.hpp"
#include "lfsim/harness/simulation.hpp"
#include "lfsim/sim/scene.hpp"

#include "lfsim/test/cpu_timer.hpp"

#include <benchmark/benchmark.h>

#include <string>

namespace {

void BM_EndToEnd(benchmark::State& state, int w, int h) {
  const lfsim::sim::Scene scene = lfsim::sim::default_scene(
      {{"camera.width", std::to_string(w)}, {"camera.height", std::to_string(h)}});
  const lfsim::vision::PlaneHomography h_fit = lfsim::harness::calibrate_in_sim(scene).calibration.lm;
  constexpr double kSeconds = 5.0;
  lfsim::harness::StageTimes total;
  double frames = 0.0, cpu = 0.0;
  for (auto _ : state) {
    lfsim::harness::Simulation sim(scene);
    sim.set_calibration(h_fit);
    lfsim::harness::RunOptions opts;
    opts.duration_s = kSeconds;
    const double cpu0 = lfsim::test::process_cpu_seconds();
    const lfsim::harness::RunResult r = sim.run(opts);
    cpu += lfsim::test::process_cpu_seconds() - cpu0;
    frames += r.metrics.frames;
    total.physics += r.times.physics;
    total.render += r.times.render;
    total.camera += r.times.camera;
    total.vision += r.times.vision;
    total.control += r.times.control;
    benchmark::DoNotOptimize(r.metrics.detection_rate);
  }
  using benchmark::Counter;
  state.counters["fps"] = Counter(frames, Counter::kIsRate);
  state.counters["realtime"] = Counter(frames / scene.camera.rate_hz, Counter::kIsRate);
  state.counters["physics_ms"] = 1e3 * total.physics / frames;
  state.counters["render_ms"] = 1e3 * total.render / frames;
  state.counters["camera_ms"] = 1e3 * total.camera / frames;
  state.counters["vision_ms"] = 1e3 * total.vision / frames;
  state.counters["control_ms"] = 1e3 * total.control / frames;
  state.counters["process_cpu_ms"] = 1e3 * cpu / frames;
}

BENCHMARK_CAPTURE(BM_EndToEnd, 640x480, 640, 480)->Name("BM_EndToEnd/640x480")->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(BM_EndToEnd, 320x240, 320, 240)->Name("BM_EndToEnd/320x240")->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
