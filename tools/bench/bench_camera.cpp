// BM_Camera: the CMOS camera model on a 640x480 frame, one core unless /threads says otherwise.
//   BM_Camera/640x480       every stage on except JPEG (the `normal` preset plus a
//                           motion of (4, 1) px during the exposure)
//   BM_Camera/640x480/jpeg  the same plus JPEG re-encode at quality 85
//   BM_Camera/640x480/no_blur, /ideal   the same frame without motion; the ideal preset
//   BM_Camera/640x480/STAGE  `normal` plus one lens or ISP stage at a moderate setting
//                           (defocus_disc r 1.5, defocus_gaussian sigma 1, lateral_ca
//                           k +-0.002, sharpen 0.6 / 1 px, chroma_denoise 2 px,
//                           yuv420 bilinear), and /all_stages with every one of them
//   BM_Camera/640x480/threads/N, /all_stages/threads/N   BM_Camera/640x480 and
//                           /all_stages with each frame's rows split over N threads
//                           (wall time: the workers' CPU time is not the caller's)
//   BM_StdNormal/640x480    the baseline the noise design avoids: one
//                           std::normal_distribution draw (mt19937_64) per pixel
#include "lfsim/sim/camera/cmos.hpp"

#include <benchmark/benchmark.h>
#include <opencv2/core.hpp>

#include <cmath>
#include <vector>
#include <cstdint>
#include <random>
#include <string>

namespace {

using lfsim::sim::CmosCamera;
using lfsim::sim::CmosConfig;

// A frame with the statistics of a render: smooth shading, edges and saturated colours.
cv::Mat reference_radiance(int w, int h) {
  cv::Mat img(h, w, CV_32FC3);
  for (int y = 0; y < h; ++y) {
    auto* row = img.ptr<cv::Vec3f>(y);
    for (int x = 0; x < w; ++x) {
      const float u = static_cast<float>(x) / static_cast<float>(w);
      const float v = static_cast<float>(y) / static_cast<float>(h);
      cv::Vec3f c{0.1f + 0.6f * u, 0.15f + 0.5f * v, 0.3f * (1 - u)};
      if (((x / 40) + (y / 40)) % 2 == 0) c *= 0.5f;
      if (x > w / 3 && x < w / 2 && y > h / 3 && y < h / 2) c = {0.8f, 0.05f, 0.05f};
      row[x] = c;
    }
  }
  return img;
}

void run(benchmark::State& state, CmosConfig config, lfsim::sim::ImageMotion motion, int threads = 1) {
  const cv::Mat radiance = reference_radiance(640, 480);
  CmosCamera camera(std::move(config), 42);
  camera.set_threads(threads);
  std::uint64_t frame = 0;
  for (auto _ : state) {
    cv::Mat out = camera.capture(radiance, static_cast<double>(frame) / 30.0, frame, motion);
    benchmark::DoNotOptimize(out.data);
    ++frame;
  }
  state.SetItemsProcessed(state.iterations() * 640 * 480);
}

void BM_Camera(benchmark::State& state) { run(state, lfsim::sim::cmos_preset("normal"), {4.0, 1.0}); }

void BM_CameraJpeg(benchmark::State& state) {
  CmosConfig c = lfsim::sim::cmos_preset("normal");
  c.jpeg.enabled = true;
  run(state, c, {4.0, 1.0});
}

void BM_CameraNoBlur(benchmark::State& state) { run(state, lfsim::sim::cmos_preset("normal"), {0.0, 0.0}); }

void BM_CameraIdeal(benchmark::State& state) { run(state, lfsim::sim::cmos_preset("ideal"), {0.0, 0.0}); }

// `normal` with the lens and ISP stages named by `stages` switched on.
CmosConfig with_stages(const std::vector<std::string>& stages) {
  CmosConfig c = lfsim::sim::cmos_preset("normal");
  for (const std::string& s : stages) {
    if (s == "defocus_disc") c.defocus = {true, "disc", 1.5, 0.7};
    if (s == "defocus_gaussian") c.defocus = {true, "gaussian", 1.0, 1.0};
    if (s == "lateral_ca") c.lateral_ca = {true, 0.002, -0.002};
    if (s == "sharpen") c.sharpen = {true, 0.6, 1.0};
    if (s == "chroma_denoise") c.chroma_denoise = {true, 2.0};
    if (s == "yuv420") c.yuv = {true, "420", "bilinear"};
  }
  return c;
}

void BM_CameraStage(benchmark::State& state, const std::vector<std::string>& stages) {
  run(state, with_stages(stages), {4.0, 1.0});
}

// The frame's rows split over state.range(0) threads (the same bytes; the wall time).
void BM_CameraThreads(benchmark::State& state) {
  run(state, lfsim::sim::cmos_preset("normal"), {4.0, 1.0}, static_cast<int>(state.range(0)));
}
void BM_CameraAllStagesThreads(benchmark::State& state) {
  run(state, with_stages({"defocus_disc", "lateral_ca", "sharpen", "chroma_denoise", "yuv420"}), {4.0, 1.0},
      static_cast<int>(state.range(0)));
}

void BM_StdNormal(benchmark::State& state) {
  std::mt19937_64 rng(42);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::vector<float> out(640 * 480);
  for (auto _ : state) {
    for (float& v : out) v = normal(rng);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * 640 * 480);
}

}  // namespace

BENCHMARK(BM_Camera)->Name("BM_Camera/640x480")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CameraJpeg)->Name("BM_Camera/640x480/jpeg")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CameraNoBlur)->Name("BM_Camera/640x480/no_blur")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CameraIdeal)->Name("BM_Camera/640x480/ideal")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CameraStage, defocus_disc, std::vector<std::string>{"defocus_disc"})
    ->Name("BM_Camera/640x480/defocus_disc")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CameraStage, defocus_gaussian, std::vector<std::string>{"defocus_gaussian"})
    ->Name("BM_Camera/640x480/defocus_gaussian")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CameraStage, lateral_ca, std::vector<std::string>{"lateral_ca"})
    ->Name("BM_Camera/640x480/lateral_ca")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CameraStage, sharpen, std::vector<std::string>{"sharpen"})
    ->Name("BM_Camera/640x480/sharpen")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CameraStage, chroma_denoise, std::vector<std::string>{"chroma_denoise"})
    ->Name("BM_Camera/640x480/chroma_denoise")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CameraStage, yuv420, std::vector<std::string>{"yuv420"})
    ->Name("BM_Camera/640x480/yuv420")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_CameraStage, all_stages,
                  std::vector<std::string>{"defocus_disc", "lateral_ca", "sharpen", "chroma_denoise", "yuv420"})
    ->Name("BM_Camera/640x480/all_stages")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CameraThreads)->Name("BM_Camera/640x480/threads")->Arg(1)->Arg(2)->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CameraAllStagesThreads)->Name("BM_Camera/640x480/all_stages/threads")->Arg(1)->Arg(2)->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_StdNormal)->Name("BM_StdNormal/640x480")->Unit(benchmark::kMillisecond);
