// The identifier's saddle point in the rendered default scene against its label, at one
// sample per pixel, with the procedural patterns box-filtered (camera.pattern_filter:
// box) and point-sampled (none). The states are those of 8 frames of the closed-loop run
// of the built-in scene (frames 60, 180, ..., 900: t = 2, 6, ..., 30 s), each drawn by
// both renderers; the saddle is found by cv::cornerSubPix on the radiance's red minus
// green (blurred by a 1 px Gaussian, which does not move a saddle and removes the bias
// of cornerSubPix's gradient weights on a sharp step), started 1.5 px off the label.
// Prints the error of each frame and the median and maximum per filter
// (docs/rendering.md, "Pattern filter").
//
//   lfsim_eval_render_edges [--frames N]
#include "lfsim/harness/simulation.hpp"
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/sim/scene.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

namespace {

using namespace lfsim;

// `block_px`: the shortest edge of the checker's grid in the image, so that the search
// window stays within the four blocks on a foreshortened plate.
cv::Point2f saddle(const cv::Mat& radiance, const Eigen::Vector2d& guess, double block_px) {
  std::vector<cv::Mat> ch;
  cv::split(radiance, ch);
  cv::Mat d = ch[0] - ch[1], img;
  cv::GaussianBlur(d, img, cv::Size(0, 0), 1.0);
  std::vector<cv::Point2f> pts{cv::Point2f(static_cast<float>(guess.x()), static_cast<float>(guess.y()))};
  const int win = std::max(2, static_cast<int>(0.6 * block_px));
  cv::cornerSubPix(img, pts, cv::Size(win, win), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
  return pts[0];
}

double shortest_edge(const std::array<Eigen::Vector2d, 9>& g) {
  double m = 1e30;
  for (std::size_t r = 0; r < 3; ++r) {
    for (std::size_t c = 0; c < 3; ++c) {
      if (c < 2) m = std::min(m, (g[3 * r + c + 1] - g[3 * r + c]).norm());
      if (r < 2) m = std::min(m, (g[3 * r + c + 3] - g[3 * r + c]).norm());
    }
  }
  return m;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 8;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--frames") == 0 && i + 1 < argc) {
      frames = std::atoi(argv[++i]);
    } else {
      std::fprintf(stderr, "usage: lfsim_eval_render_edges [--frames N]\n");
      return 2;
    }
  }
  if (frames < 1 || frames > 8) {
    std::fprintf(stderr, "lfsim_eval_render_edges: --frames must be 1..8\n");
    return 2;
  }
  const sim::Scene scene = sim::default_scene();
  // The states of the wanted frames, from one closed-loop run of the scene as shipped.
  std::vector<sim::RenderState> states;
  const std::int64_t step = 120, first = 60, last = first + step * (frames - 1);
  harness::Simulation simulation(scene);
  harness::RunOptions run;
  run.duration_s = (static_cast<double>(last) + 0.5) / scene.camera.rate_hz;
  std::int64_t f = -1;  // the frame index: on_frame sees every camera frame in order
  run.on_frame = [&](const harness::FrameView& v) {
    ++f;
    if (f >= first && (f - first) % step == 0) states.push_back({v.labels.t, v.labels.leader, v.labels.follower});
  };
  simulation.run(run);

  std::printf("saddle error (px) at one sample per pixel, default scene %dx%d\n", scene.camera.width,
              scene.camera.height);
  std::printf("%6s %8s %8s %10s %10s\n", "frame", "t_s", "block_px", "box", "none");
  std::vector<double> err[2];
  const char* const filters[2] = {"box", "none"};
  sim::Scene variant[2] = {scene, scene};
  for (int k = 0; k < 2; ++k) variant[k].camera.pattern_filter = filters[k];
  sim::Renderer box(variant[0]), none(variant[1]);
  sim::Renderer* r[2] = {&box, &none};
  for (std::size_t i = 0; i < states.size(); ++i) {
    double e[2] = {0, 0}, block = 0;
    for (int k = 0; k < 2; ++k) {
      const sim::RenderOutput& out = r[k]->render(states[i]);
      if (!out.labels.visible || !out.labels.centre_px || !out.labels.grid_px) {
        std::fprintf(stderr, "lfsim_eval_render_edges: the identifier is not visible at t = %g s\n", states[i].t);
        return 1;
      }
      const Eigen::Vector2d c = *out.labels.centre_px;
      const cv::Point2f p = saddle(out.radiance, c + Eigen::Vector2d(1.5, -1.0), shortest_edge(*out.labels.grid_px));
      e[k] = std::hypot(p.x - c.x(), p.y - c.y());
      err[k].push_back(e[k]);
      block = out.labels.block_px;
    }
    std::printf("%6lld %8.3f %8.1f %10.4f %10.4f\n", static_cast<long long>(first + step * static_cast<std::int64_t>(i)),
                states[i].t, block, e[0], e[1]);
  }
  for (int k = 0; k < 2; ++k) {
    std::printf("%-5s median %.4f px  max %.4f px  (%zu frames)\n", filters[k], median(err[k]),
                *std::max_element(err[k].begin(), err[k].end()), err[k].size());
  }
  return 0;
}
