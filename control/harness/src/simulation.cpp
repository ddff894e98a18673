#include "lfsim/harness/simulation.hpp"

#include "lfsim/control/pnp_source.hpp"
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
#include <string>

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

// One run in progress: the world, the renderer, the camera and the loop's counters. The
// loop runs at the physics step; each iteration at time t is (1) the camera frame when
// one is due, (2) the control tick when one is due, (3) observers and the stop condition,
// (4) one physics step. A stepped run pauses between (1) and (2) of the iteration that
// took a frame, so the caller sees the frame before its control tick.
struct Simulation::Episode {
  Episode(const sim::Scene& s, const RunOptions& o) : scene(s), options(o), world(s), renderer(s), camera(s.cmos, s.seed) {}

  const sim::Scene& scene;
  RunOptions options;
  Clock::time_point wall0 = Clock::now();
  sim::World world;
  sim::Renderer renderer;
  sim::CmosCamera camera;
  RunResult result;
  Observation observation;
  double fx = 0, duration = 0, frame_period = 0, control_period = 0, half_step = 0;
  bool one_frame = false, drive_follower = false, measure = false, images_before = false;
  // Event times are k * period, compared with half a physics step of slack so that
  // rounding in k * dt never skips or doubles an event.
  std::uint64_t frame = 0, control_tick = 0;
  std::optional<RelativeMeasurement> pending;
  lfsim::Twist2 command{};
  std::size_t observed = 0;
  bool mid_iteration = false;  // stage (1) of the current iteration done, (2)-(4) to come
  bool took_image = false;     // the current iteration's frame was rendered (not skipped)
  bool over = false;
};

struct Simulation::Impl {
  sim::Scene scene;
  std::unique_ptr<vision::IdentifierDetector> detector;
  std::optional<vision::PlaneHomography> calibration;
  std::unique_ptr<MeasurementSource> source;
  std::unique_ptr<Controller> controller;
  std::unique_ptr<Episode> episode;

  void start(const RunOptions& options);
  void take_frame(Episode& e, double t);
  void finish_iteration(Episode& e, const std::optional<lfsim::Twist2>& external);
  // Runs iterations until one has taken a frame (true) or the run is over (false).
  bool next_frame(const std::optional<lfsim::Twist2>& external);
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

void Simulation::Impl::start(const RunOptions& options) {
  episode.reset();  // its GL context goes before the next one is made
  // A run for one frame skips what cannot reach it (RunOptions::only_frame).
  const bool one_frame = options.only_frame >= 0;
  const bool drive_follower = scene.controller.type == "follow";
  const bool measure = !(one_frame && !drive_follower);

  if (measure && !source) {
    if (scene.controller.source == "oracle") {
      OracleConfig oc;
      oc.seed = scene.seed + 17;
      source = std::make_unique<OracleSource>(oc);
    } else if (scene.controller.source == "pnp") {
      // No calibration: the tag's size, the intrinsics and the mounting stand in for it.
      source = detector ? std::make_unique<PnpSource>(std::move(detector), scene_pnp_config(scene))
                        : make_scene_pnp_source(scene);
    } else {
      if (!calibration) calibration = calibrate_in_sim(scene).calibration.lm;
      auto d = detector ? std::move(detector) : make_scene_detector(scene);
      source = std::make_unique<VisionSource>(std::move(d), *calibration);
    }
  }
  if (!controller) controller = std::make_unique<FollowerController>(scene.controller, sim::half_length(scene.follower));
  if (measure) source->reset();
  controller->reset();

  episode = std::make_unique<Episode>(scene, options);
  Episode& e = *episode;
  e.one_frame = one_frame;
  e.drive_follower = drive_follower;
  e.measure = measure;
  e.result.render_backend = e.renderer.backend();
  e.result.render_platform = e.renderer.platform();
  e.fx = e.renderer.intrinsics().fx;
  if (controller->field_of_view() == 0.0 && scene.follower.camera.yaw_deg == 0.0) {
    // A forward-looking camera: the nearer image edge bounds the bearings it sees.
    const sim::Intrinsics& in = e.renderer.intrinsics();
    controller->set_field_of_view(std::atan(std::min(in.cx + 0.5, in.width - 0.5 - in.cx) / in.fx));
  }
  e.images_before = !one_frame || measure || e.camera.has_temporal_state();
  e.duration = options.duration_s > 0.0 ? options.duration_s : scene.duration_s;
  e.frame_period = 1.0 / scene.camera.rate_hz;
  e.control_period = 1.0 / scene.controller.rate_hz;
  e.half_step = 0.5 * e.world.dt();
}

void Simulation::Impl::take_frame(Episode& e, double t) {
  const lfsim::GroundTruth truth = e.world.truth();
  FrameRecord rec;
  rec.t = t;
  rec.true_x = truth.identifier_follower.x();
  rec.true_y = truth.identifier_follower.y();
  rec.leader = truth.leader;
  rec.follower = truth.follower;
  rec.true_u = rec.true_v = rec.det_u = rec.det_v = rec.meas_x = rec.meas_y = kNaN;
  e.took_image = e.images_before || static_cast<std::int64_t>(e.frame) == e.options.only_frame;
  if (e.took_image) {
    Observation& obs = e.observation;
    sim::RenderState state{t, truth.leader, truth.follower};
    auto t0 = Clock::now();
    const sim::RenderOutput& rendered = e.renderer.render(state);
    e.result.times.render += seconds_since(t0);

    t0 = Clock::now();
    obs.image = e.camera.capture(rendered.radiance, t, e.frame,
                                 yaw_motion(e.fx, truth.follower_twist.omega, scene.camera.exposure_s));
    e.result.times.camera += seconds_since(t0);

    obs.labels = rendered.labels;
    obs.labels.frame = static_cast<std::int64_t>(e.frame);
    obs.labels.camera_effects = e.camera.last_parameters();
    const sim::FrameLabels& labels = obs.labels;

    CameraFrame cf;
    cf.t = t;
    cf.image = obs.image;
    cf.truth = truth;
    cf.identifier_visible = labels.visible && labels.occluded_fraction <= kMaxScoredOcclusion;

    rec.visible = cf.identifier_visible;
    rec.occluded_fraction = labels.occluded_fraction;
    rec.true_u = labels.centre_px && labels.visible ? labels.centre_px->x() : kNaN;
    rec.true_v = labels.centre_px && labels.visible ? labels.centre_px->y() : kNaN;
    obs.detected_px.reset();
    if (e.measure) {
      t0 = Clock::now();
      e.pending = source->measure(cf);
      e.result.times.vision += seconds_since(t0);
      // A source that reports no pixel (the oracle) has "found" the leader when it
      // measured it.
      obs.detected_px = source->last_pixel();
      rec.found = obs.detected_px.has_value() || e.pending.has_value();
      rec.det_u = obs.detected_px ? obs.detected_px->x() : kNaN;
      rec.det_v = obs.detected_px ? obs.detected_px->y() : kNaN;
      rec.measured = e.pending.has_value();
      rec.meas_x = e.pending ? e.pending->p_follower.x() : kNaN;
      rec.meas_y = e.pending ? e.pending->p_follower.y() : kNaN;
    }
    obs.frame = static_cast<std::int64_t>(e.frame);
    obs.t = t;
    obs.truth = truth;
    obs.measurement = e.pending;
  }
  e.result.frames.push_back(rec);
  ++e.frame;
}

void Simulation::Impl::finish_iteration(Episode& e, const std::optional<lfsim::Twist2>& external) {
  const double t = e.world.time();
  if (t >= static_cast<double>(e.control_tick) * e.control_period - e.half_step) {
    auto t0 = Clock::now();
    if (external) {
      e.command = *external;
      e.world.set_command(sim::RobotId::follower, e.command);
    } else if (e.drive_follower) {
      e.command = controller->step(t, e.pending, e.world.twist(sim::RobotId::follower));
      e.world.set_command(sim::RobotId::follower, e.command);
    }
    e.pending.reset();
    e.result.times.control += seconds_since(t0);
    ++e.control_tick;
    if (!e.result.frames.empty()) {
      FrameRecord& rec = e.result.frames.back();
      rec.cmd_v = e.command.v;
      rec.cmd_omega = e.command.omega;
      if (external) {
        rec.controller_state = "external";
        rec.est_x = rec.est_y = kNaN;
      } else {
        const ControllerStatus st = controller->status();
        rec.controller_state = st.state;
        rec.est_x = st.estimate ? st.estimate->x() : kNaN;
        rec.est_y = st.estimate ? st.estimate->y() : kNaN;
      }
    }
  }

  // Observers and stop conditions see a frame once its command is known.
  if (e.result.frames.size() > e.observed) {
    e.observed = e.result.frames.size();
    const bool wanted = !e.one_frame || static_cast<std::int64_t>(e.observed - 1) == e.options.only_frame;
    if (e.options.on_frame && wanted)
      e.options.on_frame(FrameView{e.result.frames.back(), e.observation.image, e.observation.labels});
    if (e.options.stop_when && e.options.stop_when(e.result.frames.back())) {
      e.over = true;
      return;
    }
  }

  const auto t0 = Clock::now();
  e.world.step();
  e.result.times.physics += seconds_since(t0);
}

bool Simulation::Impl::next_frame(const std::optional<lfsim::Twist2>& external) {
  Episode& e = *episode;
  while (!e.over) {
    if (e.mid_iteration) {
      e.mid_iteration = false;
      finish_iteration(e, external);
      continue;
    }
    const double t = e.world.time();
    if (t > e.duration - e.half_step) {
      e.over = true;
      break;
    }
    e.mid_iteration = true;
    if (t >= static_cast<double>(e.frame) * e.frame_period - e.half_step) {
      take_frame(e, t);
      return true;
    }
  }
  return false;
}

RunResult Simulation::run(const RunOptions& options) {
  impl_->start(options);
  while (impl_->next_frame(std::nullopt)) {
  }
  return result();
}

const Observation* Simulation::reset(const RunOptions& options) {
  if (options.only_frame >= 0) throw std::invalid_argument("Simulation::reset: only_frame is for run() alone");
  impl_->start(options);
  return impl_->next_frame(std::nullopt) ? &impl_->episode->observation : nullptr;
}

const Observation* Simulation::step() {
  if (done()) return nullptr;
  return impl_->next_frame(std::nullopt) ? &impl_->episode->observation : nullptr;
}

const Observation* Simulation::step(const lfsim::Twist2& command) {
  if (!std::isfinite(command.v) || !std::isfinite(command.omega))
    throw std::invalid_argument("Simulation::step: command (" + std::to_string(command.v) + ", " +
                                std::to_string(command.omega) + "): v and omega must be finite");
  if (done()) return nullptr;
  return impl_->next_frame(command) ? &impl_->episode->observation : nullptr;
}

bool Simulation::done() const { return !impl_->episode || impl_->episode->over; }

RunResult Simulation::result() const {
  if (!impl_->episode) throw std::logic_error("Simulation::result: no run started (call reset() or run())");
  const Episode& e = *impl_->episode;
  RunResult result = e.result;
  MetricsOptions mo;
  mo.desired_range_m = e.scene.controller.desired_range_m;
  mo.lost_after_s = e.scene.controller.lost_after_s;
  mo.frame_period_s = e.frame_period;
  result.metrics = compute_metrics(result.frames, mo, seconds_since(e.wall0), e.world.collision_counts().total());
  return result;
}

}  // namespace lfsim::harness
