#include "lfsim/harness/calibrate_sim.hpp"

#include "lfsim/core/angles.hpp"
#include "lfsim/core/splitmix.hpp"
#include "lfsim/harness/scene_detector.hpp"
#include "lfsim/sim/camera/cmos.hpp"
#include "lfsim/sim/geometry.hpp"
#include "lfsim/sim/render/pinhole.hpp"
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/vision/detector.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace lfsim::harness {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

lfsim::Pose2 leader_pose_for(const sim::Scene& scene, const lfsim::Pose2& follower,
                           const Eigen::Vector2d& p_follower) {
  const double front = sim::half_length(scene.follower);
  const Eigen::Vector2d id_world = lfsim::follower_to_world(follower, front, p_follower);
  // The identifier's offset from the leader's centre, in the leader's own frame.
  const Eigen::Vector3d c0 = sim::identifier_centre_world(lfsim::Pose2{}, scene.leader);
  const double c = std::cos(follower.theta), s = std::sin(follower.theta);
  const Eigen::Vector2d offset(c * c0.x() - s * c0.y(), s * c0.x() + c * c0.y());
  const Eigen::Vector2d centre = id_world - offset;
  return {centre.x(), centre.y(), follower.theta};
}

CalibrateSimResult calibrate_in_sim(const sim::Scene& scene, const CalibrateSimOptions& options) {
  if (options.points < 4) throw std::invalid_argument("calibrate-sim: --points must be >= 4");
  if (!(std::isfinite(options.position_noise_m) && options.position_noise_m >= 0.0 && options.position_noise_m <= 0.1))
    throw std::invalid_argument("calibrate-sim: position noise must be 0 .. 0.1 m");
  if (!(std::isfinite(options.sigma_px) && options.sigma_px > 0.0 && options.sigma_px <= 10.0))
    throw std::invalid_argument("calibrate-sim: the stated pixel sigma must be > 0 and <= 10 px");
  if (!(options.min_range_m > 0.0 && options.max_range_m > options.min_range_m))
    throw std::invalid_argument("calibrate-sim: need 0 < min_range_m < max_range_m");

  // Ten shots cost nothing beside a run, so they are rendered with pixel-area
  // integration (4x MSAA), as a real sensor integrates: without it edges snap to whole
  // pixels and the fit inherits that quantisation.
  sim::Scene shots = scene;
  shots.camera.msaa_samples = std::max(shots.camera.msaa_samples, options.msaa_samples);
  sim::Renderer renderer(shots);
  const sim::Intrinsics& in = renderer.intrinsics();
  sim::CmosCamera camera(scene.cmos, scene.seed);
  auto detector = make_scene_detector(scene, options.detector);
  const lfsim::Pose2 follower = scene.follower.start;

  CalibrateSimResult out;
  out.width = in.width;
  out.height = in.height;
  out.plane_height_m = scene.leader.identifier.centre_height_m;

  // The true homography: F plane point -> camera -> pinhole pixel.
  const Eigen::Isometry3d T_wc = sim::camera_pose_world(follower, scene.follower);
  const Eigen::Isometry3d T_wf = sim::follower_frame_world(follower, scene.follower);
  const Eigen::Isometry3d T_cf = T_wc.inverse() * T_wf;
  try {
    out.true_homography = vision::plane_homography_from_pinhole(sim::pinhole_camera(in, T_cf), out.plane_height_m);
  } catch (const std::invalid_argument& e) {
    // The mount and the identifier's height decide it: name the keys, not the camera model.
    throw std::invalid_argument(std::string("follower.camera (height_m, tilt_deg, forward_m, lateral_m, yaw_deg) with "
                                            "leader.identifier.centre_height_m: ") + e.what());
  }

  // Positions: rows of increasing range, each row spread across the field of view at
  // that range (the paper's ten shots "in front of the follower").
  const double half_fov = std::atan((in.width / 2.0) / in.fx) * options.fov_margin;
  const int rows = std::max(2, static_cast<int>(std::lround(std::sqrt(options.points / 1.5))));
  std::vector<Eigen::Vector2d> targets;
  for (int r = 0, placed = 0; r < rows; ++r) {
    const int remaining_rows = rows - r;
    const int in_row = (options.points - placed + remaining_rows - 1) / remaining_rows;
    const double range = options.min_range_m +
                         (options.max_range_m - options.min_range_m) * (rows == 1 ? 0.0 : r / (rows - 1.0));
    for (int k = 0; k < in_row; ++k) {
      // Staggered bearings so no three points line up across rows.
      const double f = in_row == 1 ? 0.5 : (k + 0.25 * (r % 2)) / (in_row - 1.0 + 0.25);
      const double bearing = half_fov * (2.0 * f - 1.0);
      targets.emplace_back(-range * std::sin(bearing), range * std::cos(bearing));
    }
    placed += in_row;
  }

  // The recorded positions' noise: standard normal draws (Box-Muller) keyed by the
  // scene's seed and a counter, so they change nothing else and are the same everywhere.
  const std::uint64_t noise_key = lfsim::splitmix64(scene.seed ^ 0x706f736e6f697365ULL);
  std::uint64_t draws = 0;
  const auto position_noise = [&] {
    const double u1 = lfsim::unit_interval(lfsim::splitmix64(noise_key + draws++));
    const double u2 = lfsim::unit_interval(lfsim::splitmix64(noise_key + draws++));
    return std::sqrt(-2.0 * std::log1p(-u1)) * std::cos(2.0 * lfsim::kPi * u2);
  };
  std::vector<vision::Correspondence> found;
  std::uint64_t frame = 0;
  for (const Eigen::Vector2d& p : targets) {
    sim::RenderState state;
    state.t = 0.0;
    state.follower = follower;
    state.leader = leader_pose_for(scene, follower, p);
    const sim::RenderOutput& r = renderer.render(state);
    const cv::Mat image = camera.capture(r.radiance, 0.0, frame++);
    const vision::Detection d = detector->detect(image);
    CalibrationPoint cp;
    cp.x = p.x(), cp.y = p.y();
    cp.recorded_x = p.x() + options.position_noise_m * position_noise();
    cp.recorded_y = p.y() + options.position_noise_m * position_noise();
    cp.true_u = r.labels.centre_px ? r.labels.centre_px->x() : kNaN;
    cp.true_v = r.labels.centre_px ? r.labels.centre_px->y() : kNaN;
    cp.found = d.found;
    cp.u = d.found ? d.u : kNaN;
    cp.v = d.found ? d.v : kNaN;
    if (d.found) found.push_back({cp.recorded_x, cp.recorded_y, d.u, d.v});
    out.points.push_back(cp);
  }
  if (found.size() < 4)
    throw std::runtime_error("calibrate-sim: the identifier was detected in only " +
                             std::to_string(found.size()) + " of " + std::to_string(targets.size()) +
                             " calibration shots (need 4)");
  vision::CalibrationOptions fit;
  fit.objective = options.objective;
  fit.sigma = {options.sigma_px, options.position_noise_m};
  out.calibration = vision::calibrate(found, fit);

  for (CalibrationPoint& cp : out.points) {
    cp.meas_ls_x = cp.meas_ls_y = cp.meas_lm_x = cp.meas_lm_y = kNaN;
    if (!cp.found) continue;
    const vision::PlaneMeasurement a = vision::measure(out.calibration.ls, cp.u, cp.v);
    const vision::PlaneMeasurement b = vision::measure(out.calibration.lm, cp.u, cp.v);
    if (a.ok) cp.meas_ls_x = a.p_follower.x(), cp.meas_ls_y = a.p_follower.y();
    if (b.ok) cp.meas_lm_x = b.p_follower.x(), cp.meas_lm_y = b.p_follower.y();
  }

  // Fitted against true homography over a grid of the calibrated area.
  double max_px = 0.0, sq_world = 0.0;
  int n = 0;
  for (int i = 0; i <= 10; ++i) {
    for (int j = 0; j <= 10; ++j) {
      const double range = options.min_range_m + (options.max_range_m - options.min_range_m) * i / 10.0;
      const double bearing = half_fov * (2.0 * j / 10.0 - 1.0);
      const double x = -range * std::sin(bearing), y = range * std::cos(bearing);
      const Eigen::Vector2d uv_true = out.true_homography.project(x, y);
      max_px = std::max(max_px, (out.calibration.lm.project(x, y) - uv_true).norm());
      const vision::PlaneMeasurement pm = vision::measure(out.calibration.lm, uv_true.x(), uv_true.y());
      if (pm.ok) {
        sq_world += (pm.p_follower - Eigen::Vector2d(x, y)).squaredNorm();
        ++n;
      }
    }
  }
  out.true_max_px = max_px;
  out.true_rms_world_m = n ? std::sqrt(sq_world / n) : kNaN;
  return out;
}

}  // namespace lfsim::harness
