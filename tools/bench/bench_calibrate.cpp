// Calibration timings: lfsim::vision::calibrate (normalised LS + LM on the plane error)
// beside cv::findHomography (method 0: least squares on all points, then LM on the
// reprojection error), on the same points. Table: docs/performance.md, "Calibration".
#include "lfsim/vision/calibration.hpp"
#include "lfsim/core/angles.hpp"
#include "lfsim/vision/homography.hpp"

#include <benchmark/benchmark.h>
#include <opencv2/calib3d.hpp>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace {

namespace lv = lfsim::vision;

// The follower camera of the tests: 640x480, f = 500 px, 0.25 m above the floor,
// pitched 10 degrees down, identifier plane at 0.15 m; points 0.3-2 m ahead with
// 0.5 px noise, so that both refinements have work to do.
std::vector<lv::Correspondence> bench_points(int n) {
  lv::PinholeCamera cam;
  const double p = lfsim::radians(10.0);
  cam.R_camera_follower << 1, 0, 0, 0, -std::sin(p), -std::cos(p), 0, std::cos(p), -std::sin(p);
  cam.p_follower_camera = {0.0, 0.0, 0.25};
  const lv::PlaneHomography h = lv::plane_homography_from_pinhole(cam, 0.15);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> range(0.3, 2.0), bearing(-0.8, 0.8);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::vector<lv::Correspondence> pts;
  for (int i = 0; i < n; ++i) {
    const double y = range(rng), x = bearing(rng) * 0.639 * y;
    const Eigen::Vector2d uv = h.project(x, y);
    pts.push_back({x, y, uv.x() + noise(rng), uv.y() + noise(rng)});
  }
  return pts;
}

void BM_Calibrate(benchmark::State& state) {
  const auto pts = bench_points(static_cast<int>(state.range(0)));
  int iterations = 0;
  for (auto _ : state) {
    const lv::CalibrationResult r = lv::calibrate(pts);
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.lm.m);
  }
  state.counters["lm_iterations"] = iterations;
}
// Process CPU time, so that any worker threads (OpenCV's) are counted.
BENCHMARK(BM_Calibrate)->Arg(10)->Arg(1000)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();

void BM_CalibrateReprojection(benchmark::State& state) {
  const auto pts = bench_points(static_cast<int>(state.range(0)));
  lv::CalibrationOptions opts;
  opts.objective = lv::RefineObjective::kReprojectionError;
  int iterations = 0;
  for (auto _ : state) {
    const lv::CalibrationResult r = lv::calibrate(pts, opts);
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.lm.m);
  }
  state.counters["lm_iterations"] = iterations;
}
BENCHMARK(BM_CalibrateReprojection)->Arg(10)->Arg(1000)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();

// Many repeats of few points: 25 distinct correspondences repeated to range(0) rows (a
// CSV with repeated rows). The duplicate check must stay O(n log n) here.
void BM_CalibrateRepeatedRows(benchmark::State& state) {
  const auto distinct = bench_points(25);
  std::vector<lv::Correspondence> pts;
  for (std::int64_t i = 0; i < state.range(0); ++i) pts.push_back(distinct[static_cast<std::size_t>(i % 25)]);
  for (auto _ : state) {
    const lv::CalibrationResult r = lv::calibrate(pts);
    benchmark::DoNotOptimize(r.lm.m);
  }
}
BENCHMARK(BM_CalibrateRepeatedRows)->Arg(128000)->Arg(512000)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

void BM_FindHomography(benchmark::State& state) {
  const auto pts = bench_points(static_cast<int>(state.range(0)));
  std::vector<cv::Point2d> plane, image;
  for (const auto& c : pts) {
    plane.emplace_back(c.x, c.y);
    image.emplace_back(c.u, c.v);
  }
  for (auto _ : state) {
    cv::Mat H = cv::findHomography(plane, image, 0);
    benchmark::DoNotOptimize(H.data);
  }
}
BENCHMARK(BM_FindHomography)->Arg(10)->Arg(1000)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();

}  // namespace
