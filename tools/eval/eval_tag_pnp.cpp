// The two measurement sources of a fiducial tag side by side (docs/fiducials.md, "The tag's
// pose by PnP"): `vision` (the tag's centre on the plane homography calibrated in the sim)
// and `pnp` (the tag's pose from its four corners, the intrinsics and the camera mounting),
// for an AprilTag (tag36h11 id 0) and an ArUco marker (DICT_4X4_50 id 0) on the plate.
//
//  1. The closed loop: the scene run with each kind and source (lfsim run's run), its
//     detection rate, position and range RMSE (measured against true, in F) and follow
//     range RMSE.
//  2. Distance: the leader straight ahead at ranges from 0.4 m in 0.2 m steps, each drawn
//     and captured `--frames` times through the scene's CMOS camera; both sources measure
//     the same image. Per range: frames measured, RMS position error and mean range error.
//
//   lfsim_eval_tag_pnp [SCENE] [--max-range M] [--frames N] [--duration S]
#include "lfsim/control/pnp_source.hpp"
#include "lfsim/control/vision_source.hpp"
#include "lfsim/harness/calibrate_sim.hpp"
#include "lfsim/harness/following_run.hpp"
#include "lfsim/harness/scene_detector.hpp"
#include "lfsim/sim/camera/cmos.hpp"
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/sim/scene.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

namespace {

using namespace lfsim;

void closed_loop(const sim::Scene& base, double duration) {
  std::printf("| identifier | source | detection rate | position RMSE (m) | range RMSE (m) | follow range RMSE (m) |\n");
  std::printf("|---|---|---|---|---|---|\n");
  for (const char* kind : {"apriltag", "aruco"}) {
    for (const char* source : {"vision", "pnp"}) {
      sim::Scene scene = base;
      scene.leader.identifier.kind = kind;
      scene.controller.source = source;
      if (duration > 0) scene.duration_s = duration;
      sim::validate(scene);
      const control::Metrics m = harness::run_following(scene).result.metrics;
      std::printf("| %s | %s | %.3f | %.4f | %.4f | %.4f |\n", kind, source, m.detection_rate, m.position_error_m_rmse,
                  m.range_error_m_rmse, m.follow_range_error_m_rmse);
      std::fflush(stdout);
    }
  }
}

struct Tally {
  int measured = 0;
  double sum2 = 0.0, range_sum = 0.0;
  void add(const Eigen::Vector2d& p, const Eigen::Vector2d& truth) {
    ++measured;
    sum2 += (p - truth).squaredNorm();
    range_sum += p.norm() - truth.norm();
  }
};

void distance(const sim::Scene& base, double max_range, int frames) {
  std::printf("| identifier | range (m) | vision measured | vision position RMS (m) | vision mean range error (m) "
              "| pnp measured | pnp position RMS (m) | pnp mean range error (m) |\n");
  std::printf("|---|---|---|---|---|---|---|---|\n");
  for (const char* kind : {"apriltag", "aruco"}) {
    sim::Scene scene = base;
    scene.leader.identifier.kind = kind;
    sim::Renderer renderer(scene);
    sim::CmosCamera camera(scene.cmos, scene.seed);
    control::VisionSource vision(harness::make_scene_detector(scene), harness::calibrate_in_sim(scene).calibration.lm);
    const std::unique_ptr<control::PnpSource> pnp = harness::make_scene_pnp_source(scene);
    std::uint64_t frame = 0;
    for (double r = 0.4; r <= max_range + 1e-9; r += 0.2) {
      Tally tv, tp;
      const Eigen::Vector2d truth(0.0, r);
      for (int k = 0; k < frames; ++k) {
        sim::RenderState st;
        st.follower = scene.follower.start;
        st.leader = harness::leader_pose_for(scene, st.follower, truth);
        const sim::RenderOutput& out = renderer.render(st);
        control::CameraFrame f;
        f.image = camera.capture(out.radiance, 0.0, frame++);
        if (const auto m = vision.measure(f)) tv.add(m->p_follower, truth);
        if (const auto m = pnp->measure(f)) tp.add(m->p_follower, truth);
      }
      if (tv.measured == 0 && tp.measured == 0) break;
      auto cells = [&](const Tally& t) {
        char buf[96];
        if (t.measured == 0)
          std::snprintf(buf, sizeof buf, "0/%d | - | -", frames);
        else
          std::snprintf(buf, sizeof buf, "%d/%d | %.4f | %+.4f", t.measured, frames, std::sqrt(t.sum2 / t.measured),
                        t.range_sum / t.measured);
        return std::string(buf);
      };
      std::printf("| %s | %.1f | %s | %s |\n", kind, r, cells(tv).c_str(), cells(tp).c_str());
      std::fflush(stdout);
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  std::string scene_file = std::string(LFSIM_SCENES_DIR) + "/straight.yaml";
  double max_range = 3.0, duration = 0.0;
  int frames = 4;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--max-range") == 0 && i + 1 < argc) {
      max_range = std::atof(argv[++i]);
    } else if (std::strcmp(argv[i], "--frames") == 0 && i + 1 < argc) {
      frames = std::atoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--duration") == 0 && i + 1 < argc) {
      duration = std::atof(argv[++i]);
    } else if (argv[i][0] != '-') {
      scene_file = argv[i];
    } else {
      std::fprintf(stderr, "usage: lfsim_eval_tag_pnp [SCENE] [--max-range M] [--frames N] [--duration S]\n");
      return 2;
    }
  }
  if (!(max_range >= 0.4 && max_range <= 40.0) || frames < 1 || frames > 100 || !(duration >= 0.0 && duration <= 1e4)) {
    std::fprintf(stderr,
                 "lfsim_eval_tag_pnp: --max-range must be in [0.4, 40] m, --frames in 1..100, --duration in [0, 1e4] s\n");
    return 2;
  }
  try {
    const sim::Scene scene = sim::load_scene(scene_file);
    std::printf("scene %s, %dx%d\n\nclosed loop, %.0f s:\n\n", scene.name.c_str(), scene.camera.width, scene.camera.height,
                duration > 0 ? duration : scene.duration_s);
    closed_loop(scene, duration);
    // Room for the farthest leader, nothing else in view (as lfsim_eval_tag_range).
    sim::Scene open = scene;
    open.world.size = {2.5 * max_range + 4.0, 2.5 * max_range + 4.0};
    open.world.obstacles.clear();
    open.distractors.clear();
    std::printf("\nstraight ahead, %d frames per range:\n\n", frames);
    distance(open, max_range, frames);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "lfsim_eval_tag_pnp: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lfsim_eval_tag_pnp: %s\n", e.what());
    return 1;
  }
  return 0;
}
