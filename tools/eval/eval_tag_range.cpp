// How far each identifier is found at the scene's resolution: the checker (paper and
// refined detectors), an AprilTag (tag36h11 id 0) and an ArUco marker (DICT_4X4_50 id 0),
// all of the checker plate's outer size, straight ahead of the follower at ranges from
// 0.4 m out in 0.2 m steps, each range drawn and captured through the scene's CMOS camera
// `--frames` times (its noise differs per frame). Prints, per identifier and detector, the
// farthest range up to which every frame was found within 2 px of the labelled centre,
// the first range with a miss, and the median centre error over the found frames up to
// the first miss (docs/fiducials.md).
//
//   lfsim_eval_tag_range [SCENE] [--max-range M] [--frames N]
#include "lfsim/harness/calibrate_sim.hpp"
#include "lfsim/harness/scene_detector.hpp"
#include "lfsim/sim/camera/cmos.hpp"
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/sim/scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

namespace {

using namespace lfsim;

constexpr double kCorrectPx = 2.0;  // px; a detection farther than this from the label is a miss

struct Row {
  std::string identifier, detector;
  double reliable_m = 0, first_miss_m = 0, median_err_px = 0;
};

Row sweep(const sim::Scene& base, const std::string& kind, const std::string& detector, double max_range, int frames) {
  sim::Scene scene = base;
  scene.leader.identifier.kind = kind;
  sim::Renderer renderer(scene);
  sim::CmosCamera camera(scene.cmos, scene.seed);
  const auto det = harness::make_scene_detector(scene, detector);
  Row row{kind, detector, 0, 0, 0};
  std::vector<double> errors;
  std::uint64_t frame = 0;
  bool missed = false;
  for (double r = 0.4; r <= max_range + 1e-9 && !missed; r += 0.2) {
    for (int k = 0; k < frames; ++k) {
      sim::RenderState st;
      st.follower = scene.follower.start;
      st.leader = harness::leader_pose_for(scene, st.follower, Eigen::Vector2d(0.0, r));
      const sim::RenderOutput& out = renderer.render(st);
      const cv::Mat image = camera.capture(out.radiance, 0.0, frame++);
      const vision::Detection d = det->detect(image);
      const bool ok = d.found && out.labels.centre_px &&
                      std::hypot(d.u - out.labels.centre_px->x(), d.v - out.labels.centre_px->y()) <= kCorrectPx;
      if (!ok) {
        missed = true;
        row.first_miss_m = r;
        break;
      }
      errors.push_back(std::hypot(d.u - out.labels.centre_px->x(), d.v - out.labels.centre_px->y()));
    }
    if (!missed) row.reliable_m = r;
  }
  if (!errors.empty()) {
    std::nth_element(errors.begin(), errors.begin() + static_cast<std::ptrdiff_t>(errors.size() / 2), errors.end());
    row.median_err_px = errors[errors.size() / 2];
  }
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene_file = std::string(LFSIM_SCENES_DIR) + "/straight.yaml";
  double max_range = 12.0;
  int frames = 3;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--max-range") == 0 && i + 1 < argc) {
      max_range = std::atof(argv[++i]);
    } else if (std::strcmp(argv[i], "--frames") == 0 && i + 1 < argc) {
      frames = std::atoi(argv[++i]);
    } else if (argv[i][0] != '-') {
      scene_file = argv[i];
    } else {
      std::fprintf(stderr, "usage: lfsim_eval_tag_range [SCENE] [--max-range M] [--frames N]\n");
      return 2;
    }
  }
  if (!(max_range > 0.4 && max_range <= 40.0) || frames < 1 || frames > 100) {
    std::fprintf(stderr, "lfsim_eval_tag_range: --max-range must be in (0.4, 40] m and --frames in 1..100\n");
    return 2;
  }
  try {
    sim::Scene scene = sim::load_scene(scene_file);
    // Room for the farthest leader, and a far plane that still separates the plate from the body.
    scene.world.size = {2.5 * max_range + 4.0, 2.5 * max_range + 4.0};
    scene.world.obstacles.clear();
    scene.distractors.clear();
    std::printf("scene %s, %dx%d, %d frames per range\n", scene.name.c_str(), scene.camera.width,
                scene.camera.height, frames);
    std::printf("| identifier | detector | found every frame up to (m) | first miss (m) | median centre error (px) |\n");
    std::printf("|---|---|---|---|---|\n");
    const std::pair<const char*, const char*> cases[] = {
        {"checker", "paper"}, {"checker", "refined"}, {"apriltag", "apriltag"}, {"aruco", "aruco"}};
    for (const auto& [kind, det] : cases) {
      const Row r = sweep(scene, kind, det, max_range, frames);
      char miss[32];
      if (r.first_miss_m > 0)
        std::snprintf(miss, sizeof miss, "%.1f", r.first_miss_m);
      else
        std::snprintf(miss, sizeof miss, "> %.1f", max_range);
      std::printf("| %s | %s | %.1f | %s | %.3f |\n", r.identifier.c_str(), r.detector.c_str(), r.reliable_m, miss,
                  r.median_err_px);
      std::fflush(stdout);
    }
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "lfsim_eval_tag_range: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfsim_eval_tag_range: %s\n", e.what());
    return 1;
  }
  return 0;
}
