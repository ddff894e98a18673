// Calibration as the paper does it (section IV), in the sim: `lfsim calibrate-sim`, and
// the calibration a closed-loop run makes before it starts (docs/running.md).
#pragma once

#include "lfsim/core/frames.hpp"
#include "lfsim/sim/scene.hpp"
#include "lfsim/vision/calibration.hpp"
#include "lfsim/vision/homography.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace lfsim::harness {

struct CalibrateSimOptions {
  int points = 10;            // leader positions; >= 4
  double min_range_m = 0.45;  // m, nearest identifier distance ahead of the follower front
  double max_range_m = 1.6;   // m, farthest
  double fov_margin = 0.8;    // fraction of the half field of view the positions span
  std::string detector;  // detector used for the calibration shots; "" = the scene's own
                         // (scene_detector.hpp: refined, or the tag's kind)
  int msaa_samples = 4;       // at least this many samples per pixel for the shots (1, 2, 4)
  // The error of a hand-measured leader position: Gaussian noise of this standard
  // deviation is added to each recorded x and y before the fit (seeded by the scene's
  // seed). m; 0 = the sim's exact positions; the paper's tape measure: 0.003-0.005.
  double position_noise_m = 0.0;
  // The fit: RefineObjective::kJoint states the noise it was given, sigma_px for the
  // detector's centre (px) and position_noise_m for the positions; with exact positions
  // it is the reprojection-error fit. Other objectives: vision::RefineObjective.
  vision::RefineObjective objective = vision::RefineObjective::kJoint;
  double sigma_px = 0.5;
};

struct CalibrationPoint {
  double x = 0, y = 0;     // m, actual identifier centre in F
  double recorded_x = 0, recorded_y = 0;  // m, the position given to the fit (x, y plus position_noise_m)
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
lfsim::Pose2 leader_pose_for(const sim::Scene& scene, const lfsim::Pose2& follower,
                           const Eigen::Vector2d& p_follower);

}  // namespace lfsim::harness
