// A fiducial tag's full pose by PnP as a measurement source (docs/fiducials.md, "The tag's
// pose by PnP"): the tag detector's four corners, the tag's printed size and the camera's
// intrinsics give the tag centre in the camera frame C (vision::tag_pose); the camera's
// mounting on the follower maps it into F. It needs no floor homography and no calibration
// shots, and it does not assume the tag's height: that is its point beside VisionSource.
#pragma once

#include "lfsim/control/measurement.hpp"
#include "lfsim/vision/detector.hpp"
#include "lfsim/vision/tag_pose.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <memory>
#include <optional>
#include <string>

namespace lfsim::control {

// Where the camera sits on the follower, in F (origin at the front-edge centre, X right,
// Y forward, Z up): a robot's own calibration supplies it. The optical axis starts along +Y,
// is yawed by yaw_deg about Z (positive to the left) and then pitched down by tilt_deg; the
// camera's x axis stays horizontal (lfsim/sim/geometry.hpp draws the simulated camera so).
struct CameraMounting {
  double height_m = 0.25;  // m, optical centre above the floor (typ. 0.25)
  double tilt_deg = 10.0;  // deg, downward pitch of the optical axis, in (-90, 90) (typ. 10)
  double forward_m = 0.0;  // m, along F's Y from the front-edge centre (typ. 0)
  double lateral_m = 0.0;  // m, along F's X (typ. 0)
  double yaw_deg = 0.0;    // deg, rotation about Z, positive to the left, in [-180, 180] (typ. 0)
};

// The camera frame C in F: p_follower = T_follower_camera * p_camera.
Eigen::Isometry3d T_follower_camera(const CameraMounting& mounting);

struct PnpConfig {
  vision::TagKind kind = vision::TagKind::apriltag;  // the detector's corner order
  double tag_size_m = 0.064;   // m, side of the tag's black border square (typ. 0.064: tag36h11
                               // on the default plate)
  vision::CameraIntrinsics intrinsics{};  // px; the camera's, with its distortion
  CameraMounting mounting{};              // the camera on the follower
  vision::TagPoseOptions pose{};          // corner sigma (covariance), size and reprojection limits
};

// Throws std::invalid_argument naming the first field out of range.
void validate(const PnpConfig& config);

// Runs the tag detector, solves the tag's pose from its corners and reports the tag centre's
// (X, Y) in F. The covariance is the (X, Y) block of R_FC Sigma_C R_FC^T, Sigma_C the PnP
// covariance of the centre for pose.corner_sigma_px of corner noise (TagPose::p_covariance),
// plus a floor of (5 mm)^2 I like VisionSource's. No measurement when the detector finds no
// tag, the detection has no corners (not a tag detector), or there is no pose.
class PnpSource final : public MeasurementSource {
 public:
  PnpSource(std::unique_ptr<vision::IdentifierDetector> detector, const PnpConfig& config);
  std::optional<RelativeMeasurement> measure(const CameraFrame& frame) override;
  void reset() override {}
  std::string name() const override;
  std::optional<Eigen::Vector2d> last_pixel() const override { return last_pixel_; }

  const PnpConfig& config() const { return config_; }
  // The last frame's pose, for tools that compare it with ground truth (ok = false when none).
  const vision::TagPose& last_pose() const { return last_pose_; }

 private:
  std::unique_ptr<vision::IdentifierDetector> detector_;
  PnpConfig config_;
  Eigen::Isometry3d T_fc_;
  std::optional<Eigen::Vector2d> last_pixel_;
  vision::TagPose last_pose_;
};

}  // namespace lfsim::control
