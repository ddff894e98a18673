// Identifier detection: paper (Algorithm 1), refined and the OpenCV baseline on one shared
// set of synthetic frames (textured floor, red/green clutter, the identifier at sizes from
// 4 to 40 px per block, turned and under mild perspective, light noise).
//   build/tools/lfsim_bench --benchmark_filter=BM_Detect
// Each iteration detects in one frame; the frames are cycled. Counter `found` is the
// fraction of iterations with a detection (all BM_Detect frames contain the identifier;
// BM_DetectNoIdentifier runs the same clutter without it). BM_Detect/<mode>/photo_negative
// cycles through 32 identifier-free photo composites (lfsim/sim/dataset/photo_corpus.hpp, seed 1,
// the first 32 indices without the identifier): the common case on a real camera, a
// cluttered photograph with red and green in it and no identifier.
#include "lfsim/sim/dataset/photo_corpus.hpp"
#include "lfsim/test/synth_checker.hpp"

#include "lfsim/vision/detector.hpp"

#include <benchmark/benchmark.h>

#include <functional>
#include <string>
#include <vector>

namespace {

using lfsim::test::Rgb;

std::vector<cv::Mat> make_frames(int width, int height, bool with_identifier = true) {
  const double s = width / 640.0;  // scene scale
  const double blocks[] = {40, 32, 24, 16, 12, 8, 6, 4};
  std::vector<cv::Mat> frames;
  for (int n = 0; n < 8; ++n) {
    cv::Mat img = lfsim::test::floor_texture(width, height, 100 + static_cast<std::uint64_t>(n));
    // Clutter: separate red and green boxes and a touching red|green pair.
    lfsim::test::draw_patch(img, {s * (80 + 30 * n), s * 400}, {s * 50, s * 40}, 7.0 * n, Rgb{185, 40, 38});
    lfsim::test::draw_patch(img, {s * (560 - 25 * n), s * 90}, {s * 36, s * 60}, -9.0 * n, Rgb{45, 140, 60});
    lfsim::test::draw_patch(img, {s * 520, s * 380}, {s * 30, s * 30}, 0, Rgb{185, 40, 38});
    lfsim::test::draw_patch(img, {s * 550, s * 380}, {s * 30, s * 30}, 0, Rgb{45, 140, 60});
    lfsim::test::CheckerSpec spec;
    const double block = std::max(4.0, blocks[n] * s);
    spec.H = lfsim::test::checker_homography(s * (200 + 35 * n) + 0.3, s * (150 + 20 * n) + 0.6,
                                             block, -14.0 + 4.0 * n, 0.05, -0.03, 0.92, 0.04);
    if (with_identifier) lfsim::test::draw_checker(img, spec);
    frames.push_back(lfsim::test::add_noise(img, 2.0, 200 + static_cast<std::uint64_t>(n)));
  }
  return frames;
}

const std::vector<cv::Mat>& frames(int width) {
  static const std::vector<cv::Mat> vga = make_frames(640, 480);
  static const std::vector<cv::Mat> qvga = make_frames(320, 240);
  static const std::vector<cv::Mat> empty = make_frames(640, 480, false);
  return width == 640 ? vga : width == 320 ? qvga : empty;
}

// Identifier-free photo composites, made once (loading the photographs takes a second).
const std::vector<cv::Mat>& photo_negatives() {
  static const std::vector<cv::Mat> set = [] {
    constexpr std::size_t kFrames = 32;
    constexpr std::uint64_t kSeed = 1;
    const lfsim::sim::dataset::PhotoCorpus corpus(lfsim::sim::dataset::default_photo_dirs());
    std::vector<cv::Mat> out;
    for (std::uint64_t i = 0; out.size() < kFrames; ++i) {
      lfsim::sim::dataset::PhotoSample s = corpus.make(kSeed, i);
      if (!s.has_identifier) out.push_back(std::move(s.bgr8));
    }
    return out;
  }();
  return set;
}

using DetectFn = std::function<lfsim::vision::Detection(const cv::Mat&)>;

void run(benchmark::State& state, const DetectFn& fn, int width, int height) {
  const auto& set = width < 0 ? photo_negatives() : frames(width);
  (void)height;  // part of the name; the set is chosen by width (-1: photo negatives)
  std::size_t n = 0;
  long found = 0, iters = 0;
  for (auto _ : state) {
    const lfsim::vision::Detection d = fn(set[n]);
    benchmark::DoNotOptimize(d);
    found += d.found;
    ++iters;
    n = (n + 1) % set.size();
  }
  state.counters["found"] = iters ? static_cast<double>(found) / static_cast<double>(iters) : 0.0;
}

const int registered = [] {
  lfsim::vision::DetectorConfig paper;
  paper.mode = lfsim::vision::DetectMode::paper;
  const lfsim::vision::DetectorConfig refined;
  const std::pair<std::string, DetectFn> modes[] = {
      {"paper", [paper](const cv::Mat& m) { return lfsim::vision::detect_identifier(m, paper); }},
      {"refined", [refined](const cv::Mat& m) { return lfsim::vision::detect_identifier(m, refined); }},
      {"opencv_baseline", [](const cv::Mat& m) { return lfsim::vision::detect_opencv_baseline(m); }},
  };
  for (const auto& [w, h] : {std::pair{640, 480}, std::pair{320, 240}})
    for (const auto& [name, fn] : modes) {
      const std::string bm = "BM_Detect/" + name + "/" + std::to_string(w) + "x" + std::to_string(h);
      benchmark::RegisterBenchmark(bm.c_str(), [fn = fn, w = w, h = h](benchmark::State& st) {
        run(st, fn, w, h);
      })->Unit(benchmark::kMicrosecond);
    }
  // The same clutter without the identifier: refined's worst case (its dense second pass
  // runs on every frame). Width 0 selects that set.
  for (const auto& [name, fn] : modes) {
    const std::string bm = "BM_DetectNoIdentifier/" + name + "/640x480";
    benchmark::RegisterBenchmark(bm.c_str(), [fn = fn](benchmark::State& st) { run(st, fn, 0, 480); })
        ->Unit(benchmark::kMicrosecond);
  }
  // Photographs without the identifier (counter `found`: the false-positive rate).
  for (const auto& [name, fn] : modes) {
    const std::string bm = "BM_Detect/" + name + "/photo_negative";
    benchmark::RegisterBenchmark(bm.c_str(), [fn = fn](benchmark::State& st) { run(st, fn, -1, 480); })
        ->Unit(benchmark::kMicrosecond);
  }
  return 0;
}();

}  // namespace
