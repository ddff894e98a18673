// The closed loop and the harness users build their following tests on
// (docs/harness.md). Physics runs at its fixed step, the camera at its frame rate,
// control at its rate: each camera frame is rendered at the camera's time and passed
// through the CMOS model; the measurement source sees only the 8-bit image (the oracle
// excepted); the controller sees only the source's output.
#pragma once

#include "lfsim/control/controller.hpp"
#include "lfsim/control/measurement.hpp"
#include "lfsim/control/metrics.hpp"
#include "lfsim/sim/scene.hpp"
#include "lfsim/vision/calibration.hpp"
#include "lfsim/vision/detector.hpp"
#include "lfsim/vision/homography.hpp"

#include <opencv2/core.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace lfsim::sim {
struct FrameLabels;
}

namespace lfsim::control {

// The paper's method as a measurement source: a detector finds the identifier centre,
// the calibrated plane homography maps it into F (eqs. 6-8), and the covariance comes
// from the Jacobian of that map for `pixel_sigma_px` of centre noise.
class VisionSource final : public MeasurementSource {
 public:
  VisionSource(std::unique_ptr<vision::IdentifierDetector> detector, vision::PlaneHomography h,
               double pixel_sigma_px = 0.5);
  std::optional<RelativeMeasurement> measure(const CameraFrame& frame) override;
  void reset() override {}
  std::string name() const override;
  std::optional<Eigen::Vector2d> last_pixel() const override { return last_pixel_; }

  const vision::PlaneHomography& homography() const { return h_; }

 private:
  std::unique_ptr<vision::IdentifierDetector> detector_;
  vision::PlaneHomography h_;
  double pixel_sigma_px_;
  std::optional<Eigen::Vector2d> last_pixel_;
};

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
  RunResult run(const RunOptions& options = {});

  const sim::Scene& scene() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// ---- Calibration as the paper does it, in the sim (lfsim calibrate-sim) ----

struct CalibrateSimOptions {
  int points = 10;            // leader positions; >= 4
  double min_range_m = 0.45;  // m, nearest identifier distance ahead of the follower front
  double max_range_m = 1.6;   // m, farthest
  double fov_margin = 0.8;    // fraction of the half field of view the positions span
  std::string detector = "refined";  // detector used for the calibration shots
  int msaa_samples = 4;       // at least this many samples per pixel for the shots (1, 2, 4)
};

struct CalibrationPoint {
  double x = 0, y = 0;     // m, actual identifier centre in F
  bool found = false;      // detected in its shot
  double u = 0, v = 0;     // px, detected centre
  double true_u = 0, true_v = 0;  // px, labelled centre
  double meas_ls_x = 0, meas_ls_y = 0;  // m, measured with the LS homography
  double meas_lm_x = 0, meas_lm_y = 0;  // m, measured with the LM homography
};

struct CalibrateSimResult {
  std::vector<CalibrationPoint> points;
  vision::CalibrationResult calibration;  // fitted on the points that were found
  vision::PlaneHomography true_homography;  // from the scene's camera and identifier height
  double true_max_px = 0;      // px, max |H_fit - H_true| over the calibration area
  double true_rms_world_m = 0; // m, RMS plane error of H_fit over a grid of the area
  int width = 0, height = 0;   // px
  double plane_height_m = 0;   // m
};

// Places the leader at `options.points` positions in front of the parked follower,
// renders each through the scene's camera and CMOS model at t = 0, detects, and fits the
// homography. Throws std::runtime_error when fewer than 4 shots are detected.
CalibrateSimResult calibrate_in_sim(const sim::Scene& scene, const CalibrateSimOptions& options = {});

// The leader pose that puts the identifier centre at `p_follower` in F, the leader
// heading the same way as the follower (plate facing the camera).
sim::Pose2 leader_pose_for(const sim::Scene& scene, const sim::Pose2& follower,
                           const Eigen::Vector2d& p_follower);

}  // namespace lfsim::control
