#include "lfsim/control/simulation.hpp"

#include "lfsim/sim/camera/cmos.hpp"
#include "lfsim/sim/geometry.hpp"
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/sim/world.hpp"
#include "lfsim/vision/homography.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace lfsim::control {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Counts as "visible" for scoring when the labels say the checker is in view and at
// most half of it is hidden: a detector cannot be blamed for a mostly covered target.
constexpr double kMaxScoredOcclusion = 0.5;

constexpr double kMinMeasurementVariance = 0.005 * 0.005;  // m^2

// Horizontal image motion of the camera's own yaw over the exposure: a rotation by
// omega * T about the (nearly vertical) camera y axis shifts the image by fx * omega * T.
sim::ImageMotion yaw_motion(double fx, double omega, double exposure_s) {
  return {fx * omega * exposure_s, 0.0};
}

}  // namespace

// ---------------------------------------------------------------- VisionSource

VisionSource::VisionSource(std::unique_ptr<vision::IdentifierDetector> detector,
                           vision::PlaneHomography h, double pixel_sigma_px)
    : detector_(std::move(detector)), h_(h), pixel_sigma_px_(pixel_sigma_px) {
  if (!detector_) throw std::invalid_argument("VisionSource: no detector");
}

std::string VisionSource::name() const { return "vision/" + detector_->name(); }

std::optional<RelativeMeasurement> VisionSource::measure(const CameraFrame& frame) {
  last_pixel_.reset();
  const vision::Detection d = detector_->detect(frame.image);
  if (!d.found) return std::nullopt;
  last_pixel_ = Eigen::Vector2d(d.u, d.v);
  const vision::PlaneMeasurement pm = vision::measure(h_, d.u, d.v, pixel_sigma_px_);
  if (!pm.ok) return std::nullopt;
  RelativeMeasurement m;
  m.t = frame.t;
  m.p_follower = pm.p_follower;
  // A floor of (5 mm)^2 keeps the covariance positive definite where the Jacobian
  // degenerates (and covers what the pixel noise model leaves out: the homography's
  // own error).
  m.covariance = pm.covariance + Eigen::Matrix2d::Identity() * kMinMeasurementVariance;
  return m;
}

// ---------------------------------------------------------------- geometry

sim::Pose2 leader_pose_for(const sim::Scene& scene, const sim::Pose2& follower,
                           const Eigen::Vector2d& p_follower) {
  const double front = sim::half_length(scene.follower);
  const Eigen::Vector2d id_world = sim::follower_to_world(follower, front, p_follower);
  // The identifier's offset from the leader's centre, in the leader's own frame.
  const Eigen::Vector3d c0 = sim::identifier_centre_world(sim::Pose2{}, scene.leader);
  const double c = std::cos(follower.theta), s = std::sin(follower.theta);
  const Eigen::Vector2d offset(c * c0.x() - s * c0.y(), s * c0.x() + c * c0.y());
  const Eigen::Vector2d centre = id_world - offset;
  return {centre.x(), centre.y(), follower.theta};
}

// ---------------------------------------------------------------- calibration

CalibrateSimResult calibrate_in_sim(const sim::Scene& scene, const CalibrateSimOptions& options) {
  if (options.points < 4) throw std::invalid_argument("calibrate-sim: --points must be >= 4");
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
  auto detector = vision::make_detector(options.detector);
  const sim::Pose2 follower = scene.follower.start;

  CalibrateSimResult out;
  out.width = in.width;
  out.height = in.height;
  out.plane_height_m = scene.leader.identifier.centre_height_m;

  // The true homography: F plane point -> camera -> pinhole pixel.
  const Eigen::Isometry3d T_wc = sim::camera_pose_world(follower, scene.follower);
  const Eigen::Isometry3d T_wf = sim::follower_frame_world(follower, scene.follower);
  const Eigen::Isometry3d T_cf = T_wc.inverse() * T_wf;
  vision::PinholeCamera pin;
  pin.fx = in.fx, pin.fy = in.fy, pin.cx = in.cx, pin.cy = in.cy;
  pin.R_camera_follower = T_cf.linear();
  pin.p_follower_camera = T_cf.inverse().translation();
  out.true_homography = vision::plane_homography_from_pinhole(pin, out.plane_height_m);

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
    cp.true_u = r.labels.centre_px ? r.labels.centre_px->x() : kNaN;
    cp.true_v = r.labels.centre_px ? r.labels.centre_px->y() : kNaN;
    cp.found = d.found;
    cp.u = d.found ? d.u : kNaN;
    cp.v = d.found ? d.v : kNaN;
    if (d.found) found.push_back({p.x(), p.y(), d.u, d.v});
    out.points.push_back(cp);
  }
  if (found.size() < 4)
    throw std::runtime_error("calibrate-sim: the identifier was detected in only " +
                             std::to_string(found.size()) + " of " + std::to_string(targets.size()) +
                             " calibration shots (need 4)");
  out.calibration = vision::calibrate(found);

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

// ---------------------------------------------------------------- Simulation

struct Simulation::Impl {
  sim::Scene scene;
  std::unique_ptr<vision::IdentifierDetector> detector;
  std::optional<vision::PlaneHomography> calibration;
  std::unique_ptr<MeasurementSource> source;
  std::unique_ptr<Controller> controller;
};

Simulation::Simulation(sim::Scene scene) : impl_(std::make_unique<Impl>()) {
  impl_->scene = std::move(scene);
}
Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

void Simulation::set_detector(std::unique_ptr<vision::IdentifierDetector> detector) {
  impl_->detector = std::move(detector);
  impl_->source.reset();
}
void Simulation::set_calibration(const vision::PlaneHomography& h) { impl_->calibration = h; }
void Simulation::set_source(std::unique_ptr<MeasurementSource> source) { impl_->source = std::move(source); }
void Simulation::set_controller(std::unique_ptr<Controller> controller) {
  impl_->controller = std::move(controller);
}
const sim::Scene& Simulation::scene() const { return impl_->scene; }

RunResult Simulation::run(const RunOptions& options) {
  Impl& s = *impl_;
  const sim::Scene& scene = s.scene;
  const auto wall0 = Clock::now();
  RunResult result;

  if (!s.source) {
    if (scene.controller.source == "oracle") {
      OracleConfig oc;
      oc.seed = scene.seed + 17;
      s.source = std::make_unique<OracleSource>(oc);
    } else {
      if (!s.calibration) s.calibration = calibrate_in_sim(scene).calibration.lm;
      auto detector = s.detector ? std::move(s.detector) : vision::make_detector("refined");
      s.source = std::make_unique<VisionSource>(std::move(detector), *s.calibration);
    }
  }
  if (!s.controller) s.controller = std::make_unique<FollowerController>(scene.controller, scene.follower);
  s.source->reset();
  s.controller->reset();
  auto* follow = dynamic_cast<FollowerController*>(s.controller.get());

  sim::World world(scene);
  sim::Renderer renderer(scene);
  sim::CmosCamera camera(scene.cmos, scene.seed);
  const double fx = renderer.intrinsics().fx;
  if (follow != nullptr && follow->field_of_view() == 0.0 && scene.follower.camera.yaw_deg == 0.0) {
    // A forward-looking camera: the nearer image edge bounds the bearings it sees.
    const sim::Intrinsics& in = renderer.intrinsics();
    follow->set_field_of_view(std::atan(std::min(in.cx + 0.5, in.width - 0.5 - in.cx) / in.fx));
  }
  const bool drive_follower = scene.controller.type == "follow";

  const double duration = options.duration_s > 0.0 ? options.duration_s : scene.duration_s;
  const double frame_period = 1.0 / scene.camera.rate_hz;
  const double control_period = 1.0 / scene.controller.rate_hz;
  const double half_step = 0.5 * world.dt();
  // Event times are k * period, compared with half a physics step of slack so that
  // rounding in k * dt never skips or doubles an event.
  std::uint64_t frame = 0, control_tick = 0;
  std::optional<RelativeMeasurement> pending;
  sim::Twist2 command{};
  std::size_t observed = 0;
  cv::Mat last_image;
  sim::FrameLabels last_labels;

  while (true) {
    const double t = world.time();
    if (t > duration - half_step) break;

    if (t >= static_cast<double>(frame) * frame_period - half_step) {
      const sim::GroundTruth truth = world.truth();
      sim::RenderState state{t, truth.leader, truth.follower};
      auto t0 = Clock::now();
      const sim::RenderOutput& rendered = renderer.render(state);
      result.times.render += seconds_since(t0);

      t0 = Clock::now();
      const cv::Mat image = camera.capture(rendered.radiance, t, frame,
                                           yaw_motion(fx, truth.follower_twist.omega, scene.camera.exposure_s));
      result.times.camera += seconds_since(t0);

      sim::FrameLabels labels = rendered.labels;
      labels.frame = static_cast<std::int64_t>(frame);
      labels.camera_effects = camera.last_parameters();

      CameraFrame cf;
      cf.t = t;
      cf.image = image;
      cf.truth.leader = truth.leader;
      cf.truth.follower = truth.follower;
      cf.truth.p_follower = truth.identifier_follower.head<2>();
      cf.truth.visible = labels.visible && labels.occluded_fraction <= kMaxScoredOcclusion;

      t0 = Clock::now();
      pending = s.source->measure(cf);
      result.times.vision += seconds_since(t0);

      FrameRecord rec;
      rec.t = t;
      rec.visible = cf.truth.visible;
      rec.occluded_fraction = labels.occluded_fraction;
      rec.true_u = labels.centre_px && labels.visible ? labels.centre_px->x() : kNaN;
      rec.true_v = labels.centre_px && labels.visible ? labels.centre_px->y() : kNaN;
      // A source that reports no pixel (the oracle) has "found" the leader when it
      // measured it.
      const std::optional<Eigen::Vector2d> px = s.source->last_pixel();
      rec.found = px.has_value() || pending.has_value();
      rec.det_u = px ? px->x() : kNaN;
      rec.det_v = px ? px->y() : kNaN;
      rec.true_x = cf.truth.p_follower.x();
      rec.true_y = cf.truth.p_follower.y();
      rec.measured = pending.has_value();
      rec.meas_x = pending ? pending->p_follower.x() : kNaN;
      rec.meas_y = pending ? pending->p_follower.y() : kNaN;
      rec.leader = truth.leader;
      rec.follower = truth.follower;
      result.frames.push_back(rec);
      last_image = image;
      last_labels = std::move(labels);
      ++frame;
    }

    if (t >= static_cast<double>(control_tick) * control_period - half_step) {
      auto t0 = Clock::now();
      if (drive_follower) {
        command = s.controller->step(t, pending, world.twist(sim::RobotId::follower));
        world.set_command(sim::RobotId::follower, command);
      }
      pending.reset();
      result.times.control += seconds_since(t0);
      ++control_tick;
      if (!result.frames.empty()) {
        FrameRecord& rec = result.frames.back();
        rec.cmd_v = command.v;
        rec.cmd_omega = command.omega;
        if (follow) {
          const FollowStatus& st = follow->status();
          rec.controller_state = to_string(st.state);
          const Eigen::Vector2d est = follow->tracker().position();
          rec.est_x = est.x();
          rec.est_y = est.y();
        }
      }
    }

    // Observers and stop conditions see a frame once its command is known.
    if (result.frames.size() > observed) {
      observed = result.frames.size();
      if (options.on_frame) options.on_frame(FrameView{result.frames.back(), last_image, last_labels});
      if (options.stop_when && options.stop_when(result.frames.back())) break;
    }

    const auto t0 = Clock::now();
    world.step();
    result.times.physics += seconds_since(t0);
  }

  MetricsOptions mo;
  mo.desired_range_m = scene.controller.desired_range_m;
  mo.lost_after_s = scene.controller.lost_after_s;
  mo.frame_period_s = frame_period;
  result.metrics = compute_metrics(result.frames, mo, seconds_since(wall0),
                                   world.collision_counts().total());
  return result;
}

}  // namespace lfsim::control
