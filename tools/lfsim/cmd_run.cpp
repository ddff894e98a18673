// `lfsim run`: the main job, a closed-loop following run (docs/running.md).
// `lfsim calibrate-sim`: the paper's calibration, performed in the sim.
#include "command.hpp"
#include "lfsim/harness/plot.hpp"
#include "common.hpp"

#include "lfsim/harness/calibrate_sim.hpp"
#include "lfsim/harness/following_run.hpp"
#include "lfsim/harness/simulation.hpp"
#include "lfsim/sim/camera/cmos.hpp"
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/vision/calibration_file.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>

namespace lfsim::cli {
namespace {

using harness::plot_lines;
using harness::Series;

const cv::Scalar kLeaderColour{40, 40, 220};    // B, G, R
const cv::Scalar kFollowerColour{200, 110, 30};
const cv::Scalar kMeasuredColour{40, 160, 40};

cv::Mat trajectory_plot(const std::vector<control::FrameRecord>& frames) {
  Series leader{"leader (true)", {}, {}, kLeaderColour};
  Series follower{"follower (true)", {}, {}, kFollowerColour};
  Series measured{"leader (measured)", {}, {}, kMeasuredColour, true};
  for (const control::FrameRecord& f : frames) {
    leader.x.push_back(f.leader.x), leader.y.push_back(f.leader.y);
    follower.x.push_back(f.follower.x), follower.y.push_back(f.follower.y);
    if (f.measured) {
      // The measured identifier position, mapped back into W with the true follower pose.
      const Eigen::Vector2d p = lfsim::follower_to_world(f.follower, 0.0, {f.meas_x, f.meas_y}) -
                                lfsim::follower_to_world(f.follower, 0.0, {f.true_x, f.true_y}) +
                                Eigen::Vector2d(f.leader.x, f.leader.y);
      measured.x.push_back(p.x()), measured.y.push_back(p.y());
    }
  }
  return plot_lines({"Bird's-eye trajectories", "x (m)", "y (m)", 800, 800, true},
                    {measured, leader, follower});
}

cv::Mat error_plot(const std::vector<control::FrameRecord>& frames, double desired_range) {
  Series pos{"position error (m)", {}, {}, kMeasuredColour};
  Series follow{"range - desired (m)", {}, {}, kFollowerColour};
  for (const control::FrameRecord& f : frames) {
    pos.x.push_back(f.t);
    pos.y.push_back(f.measured ? std::hypot(f.meas_x - f.true_x, f.meas_y - f.true_y)
                               : std::numeric_limits<double>::quiet_NaN());
    follow.x.push_back(f.t);
    follow.y.push_back(std::hypot(f.true_x, f.true_y) - desired_range);
  }
  return plot_lines({"Errors over time", "t (s)", "m", 900, 500, false}, {pos, follow});
}

// One video frame: the camera view with the detection drawn, beside a bird's-eye view.
class VideoComposer {
 public:
  VideoComposer(const sim::Scene& scene, int height) : scene_(scene), size_(height) {
    const double half = 0.5 * std::max(scene.world.size[0], scene.world.size[1]);
    scale_ = (size_ - 20) / (2.0 * half);
  }

  cv::Mat compose(const harness::FrameView& v) {
    cv::Mat cam = v.image.clone();
    const control::FrameRecord& r = v.record;
    if (std::isfinite(r.true_u))
      cv::drawMarker(cam, {static_cast<int>(r.true_u), static_cast<int>(r.true_v)}, {255, 255, 255},
                     cv::MARKER_CROSS, 14, 1);
    if (r.found && std::isfinite(r.det_u))
      cv::rectangle(cam, cv::Rect(static_cast<int>(r.det_u) - 6, static_cast<int>(r.det_v) - 6, 12, 12),
                    {0, 255, 255}, 2);
    char text[96];
    std::snprintf(text, sizeof text, "t=%.2fs %s %s", r.t, r.found ? "found" : "not found",
                  r.controller_state.c_str());
    cv::putText(cam, text, {8, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.5, {255, 255, 255}, 1, cv::LINE_AA);
    if (cam.rows != size_) cv::resize(cam, cam, {cam.cols * size_ / cam.rows, size_});

    cv::Mat bird(size_, size_, CV_8UC3, cv::Scalar(245, 245, 245));
    trail_leader_.push_back(to_px(r.leader.x, r.leader.y));
    trail_follower_.push_back(to_px(r.follower.x, r.follower.y));
    cv::polylines(bird, trail_leader_, false, kLeaderColour, 1, cv::LINE_AA);
    cv::polylines(bird, trail_follower_, false, kFollowerColour, 1, cv::LINE_AA);
    draw_robot(bird, r.leader, scene_.leader, kLeaderColour);
    draw_robot(bird, r.follower, scene_.follower, kFollowerColour);
    cv::Mat out;
    cv::hconcat(cam, bird, out);
    return out;
  }

 private:
  cv::Point to_px(double x, double y) const {
    return {static_cast<int>(size_ / 2 + x * scale_), static_cast<int>(size_ / 2 - y * scale_)};
  }
  void draw_robot(cv::Mat& img, const lfsim::Pose2& p, const sim::RobotConfig& cfg, cv::Scalar colour) const {
    const double c = std::cos(p.theta), s = std::sin(p.theta);
    const double l = cfg.footprint[0] / 2, w = cfg.footprint[1] / 2;
    std::vector<cv::Point> poly;
    for (auto [a, b] : {std::pair{l, w}, {l, -w}, {-l, -w}, {-l, w}})
      poly.push_back(to_px(p.x + c * a - s * b, p.y + s * a + c * b));
    cv::fillConvexPoly(img, poly, colour, cv::LINE_AA);
    cv::line(img, to_px(p.x, p.y), to_px(p.x + c * l, p.y + s * l), {255, 255, 255}, 2);
  }

  const sim::Scene& scene_;
  int size_;
  double scale_;
  std::vector<cv::Point> trail_leader_, trail_follower_;
};

struct RunArgs {
  SceneArgs scene;
  std::optional<double> duration;  // s; absent = the scene's duration
  std::string out = "lfsim-out";
  bool json = false;
  bool video = false;
};

int run(const RunArgs& a) {
  const sim::Scene scene = load_scene(a.scene);
  const sim::RenderThreads threads = sim::choose_render_threads(1);
  // 0 would mean "the scene's duration" to the harness: given on the command line it is refused.
  if (a.duration && !(*a.duration > 0.0 && *a.duration <= 1e5))
    throw UsageError("--duration " + format_double(*a.duration) + ": allowed > 0 .. 1e5 s");
  ensure_directory("--out", a.out);
  const std::filesystem::path dir(a.out);
  OutputSet outputs;
  const auto in_dir = [&](const char* name) { return outputs.add("--out", (dir / name).string()); };
  const std::size_t frames_out = in_dir("frames.csv"), trajectory_out = in_dir("trajectory.png"),
                    errors_out = in_dir("errors.png"), metrics_out = in_dir("metrics.json");
  const std::size_t video_out = a.video ? in_dir("video.avi") : 0;

  harness::RunOptions options;
  options.duration_s = a.duration.value_or(0.0);
  std::unique_ptr<VideoComposer> composer;
  cv::VideoWriter video;
  const std::string video_tmp = (dir / "video.part.avi").string();
  if (a.video) {
    outputs.adopt(video_out, video_tmp);  // deleted with the rest if the run fails
    composer = std::make_unique<VideoComposer>(scene, scene.camera.height);
    options.on_frame = [&](const harness::FrameView& v) {
      const cv::Mat f = composer->compose(v);
      if (!video.isOpened() &&
          !video.open(video_tmp, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), scene.camera.rate_hz, f.size()))
        throw WorkFailed(video_tmp + ": cannot open the video writer");
      video.write(f);
    };
  }

  const harness::FollowingRun following = harness::run_following(scene, options);
  const harness::RunResult& result = following.result;
  const nlohmann::json metrics = harness::run_metrics_json(scene, following, threads);
  const sim::CameraThreads camera_threads = sim::camera_threads();

  if (a.video) video.release();
  outputs.put(frames_out, control::frames_csv(result.frames));
  outputs.put_image(trajectory_out, trajectory_plot(result.frames));
  outputs.put_image(errors_out, error_plot(result.frames, scene.controller.desired_range_m));
  outputs.put(metrics_out, metrics.dump(2) + "\n");
  outputs.commit();

  if (a.json) {
    std::cout << metrics.dump() << '\n';
  } else {
    const control::Metrics& m = result.metrics;
    std::printf("lfsim run: scene '%s', %d frames, %.1f s simulated in %.1f s (%.1fx real time)\n",
                scene.name.c_str(), m.frames, m.sim_seconds, m.wall_seconds, m.realtime_factor);
    std::printf("  detection rate %.3f, centre error median %.3f px, position error RMSE %.4f m\n",
                m.detection_rate, m.centre_error_px_median, m.position_error_m_rmse);
    std::printf("  range RMSE %.4f m, bearing RMSE %.2f deg, follow range error RMSE %.4f m\n",
                m.range_error_m_rmse, m.bearing_error_deg_rmse, m.follow_range_error_m_rmse);
    const harness::StageTimes& st = result.times;
    const std::string lp = threads.lp_num_threads.empty() ? std::string("unset") : threads.lp_num_threads;
    const std::string why = threads.chosen_by == "lfsim"  ? std::string("lfsim: ").append(threads.reason)
                            : threads.chosen_by == "user" ? std::string("set by the user")
                                                          : std::string("llvmpipe's default");
    const std::string camera_why = camera_threads.chosen_by == "lfsim"
                                       ? std::string("lfsim: ").append(camera_threads.reason)
                                   : camera_threads.chosen_by == "user" ? std::string("set by the user")
                                                                        : std::string("default");
    const std::string backend =
        result.render_platform.empty() ? result.render_backend : result.render_backend + " (" + result.render_platform + ")";
    std::printf("  render back-end %s, LP_NUM_THREADS %s (%s), camera threads %d (%s); seconds: physics %.2f, "
                "render %.2f, camera %.2f, vision %.2f, control %.2f\n",
                backend.c_str(), lp.c_str(), why.c_str(), camera_threads.count, camera_why.c_str(),
                st.physics, st.render, st.camera, st.vision, st.control);
    std::printf("  max lost %.2f s, re-acquisitions %d, collisions %d, leader lost: %s\n",
                m.max_lost_seconds, m.reacquisitions, m.collisions, m.leader_lost ? "yes" : "no");
    std::printf("  wrote %s/{metrics.json,frames.csv,trajectory.png,errors.png%s}\n", a.out.c_str(),
                a.video ? ",video.avi" : "");
  }
  return result.metrics.leader_lost ? kExitFailed : kExitOk;
}

const Register run_command(100, [](CLI::App& root) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* app = root.add_subcommand("run", "Closed-loop following run (the main job; docs/running.md)");
  add_scene_options(app, args->scene, true);
  app->add_option("--duration", args->duration, "Simulated seconds, > 0 .. 1e5 (default: the scene's duration)");
  app->add_option("--out", args->out, "Output directory (default lfsim-out)");
  app->add_flag("--json", args->json, "Print metrics.json to stdout");
  app->add_flag("--video", args->video, "Also write video.avi: camera view beside a bird's-eye view");
  return Command{app, [args] { return run(*args); }};
});

// ---------------------------------------------------------------- calibrate-sim

struct CalibrateSimArgs {
  SceneArgs scene;
  std::string out;
  int points = 10;
  double position_noise_m = 0.0;
  std::string plot;
  bool json = false;
};

cv::Mat calibration_plot(const harness::CalibrateSimResult& r) {
  Series actual{"actual", {}, {}, {30, 30, 30}, true};
  Series ls{"measured (LS)", {}, {}, {40, 40, 220}, true};
  Series lm{"measured (LS + LM)", {}, {}, {40, 160, 40}, true};
  for (const harness::CalibrationPoint& p : r.points) {
    actual.x.push_back(p.x), actual.y.push_back(p.y);
    ls.x.push_back(p.meas_ls_x), ls.y.push_back(p.meas_ls_y);
    lm.x.push_back(p.meas_lm_x), lm.y.push_back(p.meas_lm_y);
  }
  return plot_lines({"Actual and measured positions (follower frame)", "X (m)", "Y (m)", 800, 700, true},
                    {actual, ls, lm});
}

int calibrate_sim(const CalibrateSimArgs& a) {
  if (a.out.empty()) throw UsageError("--out: required (the calibration file to write)");
  OutputSet outputs;
  const std::size_t calibration_out = outputs.add("--out", a.out);
  const std::size_t plot_out = a.plot.empty() ? 0 : outputs.add_image("--plot", a.plot);
  const sim::Scene scene = load_scene(a.scene);
  sim::choose_render_threads(1);
  harness::CalibrateSimOptions opts;
  opts.points = a.points;
  if (a.points < 4 || a.points > 1000) throw UsageError("--points " + std::to_string(a.points) + ": allowed 4 .. 1000");
  if (!(a.position_noise_m >= 0.0 && a.position_noise_m <= 0.1))
    throw UsageError("--position-noise " + format_double(a.position_noise_m) + ": allowed 0 .. 0.1 m");
  opts.position_noise_m = a.position_noise_m;
  const harness::CalibrateSimResult r = harness::calibrate_in_sim(scene, opts);

  vision::CalibrationFile file = vision::make_calibration_file(r.calibration);
  file.image_width = r.width;
  file.image_height = r.height;
  file.plane_height_m = r.plane_height_m;
  outputs.put(calibration_out, vision::calibration_to_json(file), /*fsync=*/true);
  if (!a.plot.empty()) outputs.put_image(plot_out, calibration_plot(r));
  outputs.commit();

  nlohmann::json points = nlohmann::json::array();
  for (const harness::CalibrationPoint& p : r.points) {
    auto num = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
    points.push_back({{"x", p.x}, {"y", p.y}, {"recorded", {p.recorded_x, p.recorded_y}}, {"found", p.found}, {"u", num(p.u)}, {"v", num(p.v)},
                      {"true_u", num(p.true_u)}, {"true_v", num(p.true_v)},
                      {"measured_ls", {num(p.meas_ls_x), num(p.meas_ls_y)}},
                      {"measured_lm", {num(p.meas_lm_x), num(p.meas_lm_y)}}});
  }
  const nlohmann::json report = {
      {"points", points},
      {"found", r.calibration.residuals.size()},
      {"m", r.calibration.lm.m},
      {"true_m", r.true_homography.m},
      {"rms_world_ls_m", r.calibration.rms_world_ls_m},
      {"rms_world_lm_m", r.calibration.rms_world_lm_m},
      {"rms_px", r.calibration.rms_px},
      {"iterations", r.calibration.iterations},
      {"objective", "joint"},
      {"position_noise_m", a.position_noise_m},
      {"true_max_px", r.true_max_px},
      {"true_rms_world_m", r.true_rms_world_m}};
  if (a.json) {
    std::cout << report.dump() << '\n';
    return kExitOk;
  }
  std::printf("%8s %8s %6s %9s %9s %9s %9s\n", "X (m)", "Y (m)", "found", "LS X", "LS Y", "LM X", "LM Y");
  for (const harness::CalibrationPoint& p : r.points)
    std::printf("%8.3f %8.3f %6s %9.4f %9.4f %9.4f %9.4f\n", p.x, p.y, p.found ? "yes" : "no", p.meas_ls_x,
                p.meas_ls_y, p.meas_lm_x, p.meas_lm_y);
  std::printf("RMS world error: %.5f m (least squares), %.5f m (after LM, %d iterations); RMS %.3f px\n",
              r.calibration.rms_world_ls_m, r.calibration.rms_world_lm_m, r.calibration.iterations,
              r.calibration.rms_px);
  std::printf("Against the true homography of the scene's camera: max %.3f px, RMS %.5f m over the area\n",
              r.true_max_px, r.true_rms_world_m);
  std::printf("wrote %s%s%s\n", a.out.c_str(), a.plot.empty() ? "" : " and ", a.plot.c_str());
  return kExitOk;
}

const Register calibrate_sim_command(90, [](CLI::App& root) {
  auto args = std::make_shared<CalibrateSimArgs>();
  CLI::App* app = root.add_subcommand(
      "calibrate-sim", "Calibrate the plane homography in the sim, as the paper does (docs/running.md)");
  add_scene_options(app, args->scene, true);
  app->add_option("--out", args->out, "Calibration file to write (JSON)")->required();
  app->add_option("--points", args->points, "Number of leader positions (default 10)");
  app->add_option("--position-noise", args->position_noise_m,
                  "Noise of the recorded leader positions, as a tape measure gives them (m, default 0: exact); "
                  "the fit weighs it against 0.5 px of detector noise");
  app->add_option("--plot", args->plot, "Also write the actual-vs-measured plot (PNG)");
  app->add_flag("--json", args->json, "Print the report as JSON");
  return Command{app, [args] { return calibrate_sim(*args); }};
});

}  // namespace
}  // namespace lfsim::cli
