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
// BM_Detect/apriltag|aruco/640x480: the same floors, clutter and noise with a fiducial tag
// (tag36h11 id 0, DICT_4X4_50 id 0, lfsim/vision/fiducial.hpp) in place of the checker,
// 12 to 120 px across its quiet zone, turned and under mild perspective; each detector with
// its library's defaults (apriltag: quad_decimate 2, one thread).
#include "lfsim/sim/dataset/photo_corpus.hpp"
#include "lfsim/test/synth_checker.hpp"

#include "lfsim/vision/detector.hpp"

#include <benchmark/benchmark.h>
#include <opencv2/imgproc.hpp>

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

// `bitmap` (a tag, quiet zone included) drawn `side_px` across, centred at `centre`, turned
// by angle_deg, its right side 8 % shorter (mild perspective); edges area-weighted.
void draw_tag(cv::Mat& img, const cv::Mat& bitmap, cv::Point2d centre, double side_px, double angle_deg) {
  constexpr int kUp = 8;  // nearest-neighbour upsampling keeps the cells' edges sharp under warping
  cv::Mat big;
  cv::resize(bitmap, big, {}, kUp, kUp, cv::INTER_NEAREST);
  const float n = static_cast<float>(big.cols);
  const std::vector<cv::Point2f> src{{-0.5f, -0.5f}, {n - 0.5f, -0.5f}, {n - 0.5f, n - 0.5f}, {-0.5f, n - 0.5f}};
  const double a = angle_deg * CV_PI / 180.0, h = 0.5 * side_px;
  const double corners[4][2] = {{-h, -h}, {h, -0.92 * h}, {h, 0.92 * h}, {-h, h}};
  std::vector<cv::Point2f> dst;
  for (const auto& c : corners)
    dst.emplace_back(static_cast<float>(centre.x + std::cos(a) * c[0] - std::sin(a) * c[1]),
                     static_cast<float>(centre.y + std::sin(a) * c[0] + std::cos(a) * c[1]));
  const cv::Mat H = cv::getPerspectiveTransform(src, dst);
  cv::Mat grey, cover;
  cv::warpPerspective(big, grey, H, img.size(), cv::INTER_AREA, cv::BORDER_CONSTANT, 0);
  cv::warpPerspective(cv::Mat(big.size(), CV_8UC1, cv::Scalar(255)), cover, H, img.size(), cv::INTER_AREA,
                      cv::BORDER_CONSTANT, 0);
  for (int v = 0; v < img.rows; ++v) {
    for (int u = 0; u < img.cols; ++u) {
      const double m = cover.at<unsigned char>(v, u) / 255.0;
      if (m <= 0.0) continue;
      cv::Vec3b& p = img.at<cv::Vec3b>(v, u);
      for (int k = 0; k < 3; ++k)
        p[k] = cv::saturate_cast<unsigned char>((1.0 - m) * p[k] + m * grey.at<unsigned char>(v, u));
    }
  }
}

// The checker frames' floors and clutter with a tag of `kind` instead (640 x 480).
std::vector<cv::Mat> make_tag_frames(lfsim::vision::TagKind kind) {
  const cv::Mat bitmap = lfsim::vision::tag_bitmap(kind, lfsim::vision::default_tag_family(kind), 0);
  const double sides[] = {120, 96, 72, 48, 36, 24, 18, 12};
  std::vector<cv::Mat> out;
  const std::vector<cv::Mat> floors = make_frames(640, 480, false);
  for (int n = 0; n < 8; ++n) {
    cv::Mat img = floors[static_cast<std::size_t>(n)].clone();
    draw_tag(img, bitmap, {200 + 35.0 * n + 0.3, 150 + 20.0 * n + 0.6}, sides[n], -14.0 + 4.0 * n);
    out.push_back(lfsim::test::add_noise(img, 2.0, 300 + static_cast<std::uint64_t>(n)));
  }
  return out;
}

const std::vector<cv::Mat>& tag_frames(lfsim::vision::TagKind kind) {
  static const std::vector<cv::Mat> april = make_tag_frames(lfsim::vision::TagKind::apriltag);
  static const std::vector<cv::Mat> aruco = make_tag_frames(lfsim::vision::TagKind::aruco);
  return kind == lfsim::vision::TagKind::apriltag ? april : aruco;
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
  for (const std::string kind : {"apriltag", "aruco"}) {
    const std::string bm = "BM_Detect/" + kind + "/640x480";
    benchmark::RegisterBenchmark(bm.c_str(), [kind](benchmark::State& st) {
      const auto det = lfsim::vision::make_detector(kind);
      const std::vector<cv::Mat>& set = tag_frames(lfsim::vision::tag_kind(kind));
      std::size_t n = 0;
      long found = 0, iters = 0;
      for (auto _ : st) {
        const lfsim::vision::Detection d = det->detect(set[n]);
        benchmark::DoNotOptimize(d);
        found += d.found;
        ++iters;
        n = (n + 1) % set.size();
      }
      st.counters["found"] = iters ? static_cast<double>(found) / static_cast<double>(iters) : 0.0;
    })->Unit(benchmark::kMicrosecond);
  }
  return 0;
}();

}  // namespace
