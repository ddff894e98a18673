#include "lfsim/harness/simulation.hpp"

#include "lfsim/control/vision_source.hpp"
#include "lfsim/harness/calibrate_sim.hpp"
#include "lfsim/harness/scene_detector.hpp"

#include "lfsim/sim/camera/cmos.hpp"
#include "lfsim/sim/geometry.hpp"
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/sim/world.hpp"
#include "lfsim/vision/homography.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace lfsim::harness {

using namespace control;
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Counts as "visible" for scoring when the labels say the checker is in view and at
// most half of it is hidden: a detector cannot be blamed for a mostly covered target.
constexpr double kMaxScoredOcclusion = 0.5;

// Horizontal image motion of the camera's own yaw over the exposure: a rotation by
// omega * T about the (nearly vertical) camera y axis shifts the image by fx * omega * T.
sim::ImageMotion yaw_motion(double fx, double omega, double exposure_s) {
  return {fx * omega * exposure_s, 0.0};
}

}  // namespace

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

  // A run for one frame skips what cannot reach it (RunOptions::only_frame).
  const bool one_frame = options.only_frame >= 0;
  const bool drive_follower = scene.controller.type == "follow";
  const bool measure = !(one_frame && !drive_follower);

  if (measure && !s.source) {
    if (scene.controller.source == "oracle") {
      OracleConfig oc;
      oc.seed = scene.seed + 17;
      s.source = std::make_unique<OracleSource>(oc);
    } else {
      if (!s.calibration) s.calibration = calibrate_in_sim(scene).calibration.lm;
      auto detector = s.detector ? std::move(s.detector) : make_scene_detector(scene);
      s.source = std::make_unique<VisionSource>(std::move(detector), *s.calibration);
    }
  }
  if (!s.controller) s.controller = std::make_unique<FollowerController>(scene.controller, sim::half_length(scene.follower));
  if (measure) s.source->reset();
  s.controller->reset();

  sim::World world(scene);
  sim::Renderer renderer(scene);
  result.render_backend = renderer.backend();
  sim::CmosCamera camera(scene.cmos, scene.seed);
  const double fx = renderer.intrinsics().fx;
  if (s.controller->field_of_view() == 0.0 && scene.follower.camera.yaw_deg == 0.0) {
    // A forward-looking camera: the nearer image edge bounds the bearings it sees.
    const sim::Intrinsics& in = renderer.intrinsics();
    s.controller->set_field_of_view(std::atan(std::min(in.cx + 0.5, in.width - 0.5 - in.cx) / in.fx));
  }
  const bool images_before = !one_frame || measure || camera.has_temporal_state();

  const double duration = options.duration_s > 0.0 ? options.duration_s : scene.duration_s;
  const double frame_period = 1.0 / scene.camera.rate_hz;
  const double control_period = 1.0 / scene.controller.rate_hz;
  const double half_step = 0.5 * world.dt();
  // Event times are k * period, compared with half a physics step of slack so that
  // rounding in k * dt never skips or doubles an event.
  std::uint64_t frame = 0, control_tick = 0;
  std::optional<RelativeMeasurement> pending;
  lfsim::Twist2 command{};
  std::size_t observed = 0;
  cv::Mat last_image;
  sim::FrameLabels last_labels;

  while (true) {
    const double t = world.time();
    if (t > duration - half_step) break;

    if (t >= static_cast<double>(frame) * frame_period - half_step) {
      const lfsim::GroundTruth truth = world.truth();
      FrameRecord rec;
      rec.t = t;
      rec.true_x = truth.identifier_follower.x();
      rec.true_y = truth.identifier_follower.y();
      rec.leader = truth.leader;
      rec.follower = truth.follower;
      rec.true_u = rec.true_v = rec.det_u = rec.det_v = rec.meas_x = rec.meas_y = kNaN;
      if (images_before || static_cast<std::int64_t>(frame) == options.only_frame) {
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
        cf.truth = truth;
        cf.identifier_visible = labels.visible && labels.occluded_fraction <= kMaxScoredOcclusion;

        rec.visible = cf.identifier_visible;
        rec.occluded_fraction = labels.occluded_fraction;
        rec.true_u = labels.centre_px && labels.visible ? labels.centre_px->x() : kNaN;
        rec.true_v = labels.centre_px && labels.visible ? labels.centre_px->y() : kNaN;
        if (measure) {
          t0 = Clock::now();
          pending = s.source->measure(cf);
          result.times.vision += seconds_since(t0);
          // A source that reports no pixel (the oracle) has "found" the leader when it
          // measured it.
          const std::optional<Eigen::Vector2d> px = s.source->last_pixel();
          rec.found = px.has_value() || pending.has_value();
          rec.det_u = px ? px->x() : kNaN;
          rec.det_v = px ? px->y() : kNaN;
          rec.measured = pending.has_value();
          rec.meas_x = pending ? pending->p_follower.x() : kNaN;
          rec.meas_y = pending ? pending->p_follower.y() : kNaN;
        }
        last_image = image;
        last_labels = std::move(labels);
      }
      result.frames.push_back(rec);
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
        const ControllerStatus st = s.controller->status();
        rec.controller_state = st.state;
        rec.est_x = st.estimate ? st.estimate->x() : kNaN;
        rec.est_y = st.estimate ? st.estimate->y() : kNaN;
      }
    }

    // Observers and stop conditions see a frame once its command is known.
    if (result.frames.size() > observed) {
      observed = result.frames.size();
      const bool wanted = !one_frame || static_cast<std::int64_t>(observed - 1) == options.only_frame;
      if (options.on_frame && wanted) options.on_frame(FrameView{result.frames.back(), last_image, last_labels});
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

}  // namespace lfsim::harness
