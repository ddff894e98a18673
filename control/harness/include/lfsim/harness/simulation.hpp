// The closed loop and the harness users build their following tests on
// (docs/harness.md). Physics runs at its fixed step, the camera at its frame rate,
// control at its rate: each camera frame is rendered at the camera's time and passed
// through the CMOS model; the measurement source sees only the 8-bit image (the oracle
// excepted); the controller sees only the source's output.
#pragma once

#include "lfsim/control/controller.hpp"
#include "lfsim/control/measurement.hpp"
#include "lfsim/control/metrics.hpp"
#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/sim/scene.hpp"
#include "lfsim/vision/detector.hpp"
#include "lfsim/vision/homography.hpp"

#include <opencv2/core.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace lfsim::harness {

using control::Controller;
using control::FrameRecord;
using control::MeasurementSource;
using control::Metrics;

// Wall-clock time spent in each stage over a run, seconds.
struct StageTimes {
  double physics = 0, render = 0, camera = 0, vision = 0, control = 0;
  double total() const { return physics + render + camera + vision + control; }
};

// A finished run.
struct RunResult {
  Metrics metrics;
  std::vector<FrameRecord> frames;
  StageTimes times;
  std::string render_backend;  // the renderer's GL back-end: "egl" | "osmesa"
  std::string render_platform;  // EGL's platform: "device" | "surfaceless"; "" for OSMesa
};

// What the loop gives a per-frame observer (video writers, user checks).
struct FrameView {
  const FrameRecord& record;
  const cv::Mat& image;               // the camera model's 8-bit B,G,R output
  const sim::FrameLabels& labels;     // ground truth of the frame
};

struct RunOptions {
  double duration_s = 0.0;  // s, 0 = the scene's duration
  // Stops the run after the frame for which it returns true (e.g. a user's condition).
  std::function<bool(const FrameRecord&)> stop_when;
  // Called after every camera frame.
  std::function<void(const FrameView&)> on_frame;
  // >= 0: the run exists to produce this one frame (lfsim render --frame N), identical to
  // the same frame of a full run. Work that cannot reach it is skipped: with a follower
  // that does not follow (parked or scripted), no calibration and no detection; and when
  // the camera also has no memory of earlier frames (no auto-exposure), no render and no
  // camera model for the frames before it. Skipped work leaves its columns of the records
  // empty (found false, NaN), and on_frame is called for the wanted frame alone.
  std::int64_t only_frame = -1;
};

// One camera frame of a stepped run (Simulation::reset / step): what the loop saw at the
// frame's time. Valid until the next reset() or step() of its Simulation.
struct Observation {
  std::int64_t frame = 0;              // frame index, 0 = the run's first frame
  double t = 0.0;                      // s, the frame's capture time
  cv::Mat image;                       // the camera model's 8-bit B,G,R output (its buffer, not a copy)
  sim::FrameLabels labels;             // ground truth of the frame (docs/datasets.md)
  lfsim::GroundTruth truth;            // the exact state at t
  // The measurement source's output for this frame: the detected pixel (none when not
  // found, or for a source that reports none, the oracle) and the position in F.
  std::optional<Eigen::Vector2d> detected_px;
  std::optional<control::RelativeMeasurement> measurement;
};

// One closed-loop run of a scene. Measurement source and controller default to the
// shipped ones (vision with the `refined` detector on a calibration made in the sim,
// and FollowerController); either can be replaced by a user's implementation.
class Simulation {
 public:
  explicit Simulation(sim::Scene scene);
  ~Simulation();
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;

  // Plug-ins. set_detector keeps the calibration and swaps the detector of the vision
  // source; set_source replaces the whole source (e.g. an OracleSource).
  void set_detector(std::unique_ptr<vision::IdentifierDetector> detector);
  void set_calibration(const vision::PlaneHomography& h);
  void set_source(std::unique_ptr<MeasurementSource> source);
  void set_controller(std::unique_ptr<Controller> controller);

  // Runs from the scene's start. The default vision source calibrates in the sim first
  // (calibrate_in_sim with default options) unless set_calibration was called.
  // run() is reset() followed by step() until the run is over, then result(): one loop.
  RunResult run(const RunOptions& options = {});

  // The same loop, one camera frame at a time. reset() starts a run from the scene's start
  // (preparing the source and controller as run() does) and returns its first frame;
  // each step() advances to the next frame. step() drives the follower with the
  // controller; step(command) with the caller's command (v m/s, omega rad/s) instead, in
  // force from this frame's control tick on, the controller not called (frame records
  // then say controller_state "external"). Both return nullptr when the run is over (its
  // duration reached, or options.stop_when said so); options.only_frame must be -1.
  // The Observation is the Simulation's own, valid until the next reset() or step().
  const Observation* reset(const RunOptions& options = {});
  const Observation* step();
  const Observation* step(const lfsim::Twist2& command);
  bool done() const;  // true before the first reset() and once step() returned nullptr
  // The run so far: frame records (the last one's command columns filled by the next
  // step()), metrics over them, stage times. Throws std::logic_error before reset().
  RunResult result() const;

  const sim::Scene& scene() const;

 private:
  struct Impl;
  struct Episode;
  std::unique_ptr<Impl> impl_;
};

}  // namespace lfsim::harness
