// A fiducial tag's full pose from its four detected corners (perspective-n-point), the
// measurement that needs no floor homography: only the camera's intrinsics and the tag's
// printed size (docs/fiducials.md, "The tag's pose by PnP").
//
// Conventions (frames: control/core/include/lfsim/core/frames.hpp):
//  - Camera frame C (OpenCV): x right, y down, z forward along the optical axis.
//  - Tag frame T: origin at the centre of the black border square, x to the right and y up
//    as the tag is printed, z = x cross y out of the printed face (toward a camera that
//    sees the tag). The corners are (+-s/2, +-s/2, 0) with s the black square's side.
//  - Corners come in the kind's own order (TagCorners, fiducial.hpp). OpenCV 4.6's
//    SOLVEPNP_IPPE_SQUARE wants top-left, top-right, bottom-right, bottom-left, i.e.
//    (-s/2, s/2), (s/2, s/2), (s/2, -s/2), (-s/2, -s/2): aruco's order as it is, apriltag's
//    (bottom-left, bottom-right, top-right, top-left) reversed (tag_corners_ippe_order).
//  - Pixels: (0, 0) is the centre of the top-left pixel (detector.hpp), OpenCV's convention.
#pragma once

#include "lfsim/vision/fiducial.hpp"

#include <Eigen/Core>

#include <array>
#include <string>

namespace lfsim::vision {

// A camera's intrinsics as OpenCV models them (distorted pixels from normalised points by
// the Brown model, the coefficients cv::projectPoints takes).
struct CameraIntrinsics {
  double fx = 500.0;  // px, focal length along u; typical 300-1500
  double fy = 500.0;  // px, focal length along v
  double cx = 319.5;  // px, principal point (the image centre of a 640x480 image)
  double cy = 239.5;  // px
  std::array<double, 5> dist{0, 0, 0, 0, 0};  // 1; k1 k2 p1 p2 k3 (OpenCV order); 0 = none
};

// Throws std::invalid_argument naming the first field that is not finite or not positive.
void validate(const CameraIntrinsics& camera);

struct TagPoseOptions {
  double corner_sigma_px = 0.5;  // px; std of the detector's corner noise, per axis, for the
                                 // covariance (typ. 0.5; rendered tags' corners sit 0.35 to 0.9 px
                                 // from the labels, mostly as a bias, docs/fiducials.md)
  double min_side_px = 4.0;      // px; a quad with a side shorter than this has no pose (its
                                 // corners cannot be told apart from one another; typ. 4)
  double max_reprojection_rms_px = 3.0;  // px; a solution whose corners reproject farther than
                                         // this on average is refused (typ. 3: four corners and
                                         // six unknowns leave two degrees of freedom, so a
                                         // consistent quad reprojects to a fraction of a pixel)
};

// Throws std::invalid_argument naming the first field out of range.
void validate(const TagPoseOptions& options);

// Why tag_pose() gave no pose. Exposed so callers and tests compare with these strings.
inline constexpr const char* kNoPoseNonFinite = "a corner is not finite";
inline constexpr const char* kNoPoseDegenerate = "the corners do not form a convex quad in the kind's order";
inline constexpr const char* kNoPoseSmall = "a side of the quad is shorter than min_side_px";
inline constexpr const char* kNoPoseSolver = "solvePnP found no pose in front of the camera";
inline constexpr const char* kNoPoseReprojection = "the pose reprojects farther than max_reprojection_rms_px";

struct TagPose {
  bool ok = false;
  std::string reason;  // one of the kNoPose* strings; empty when ok
  // The tag frame T in C: p_camera = R_camera_tag p_tag + p_camera_tag.
  Eigen::Matrix3d R_camera_tag = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_camera_tag = Eigen::Vector3d::Zero();  // m, the black square's centre in C
  double reprojection_rms_px = 0.0;  // px, RMS over the 4 corners of |projected - detected|
  // Covariance of p_camera_tag, m^2, for independent corner noise of corner_sigma_px per
  // axis: the translation block of sigma^2 (J^T J)^-1, J the 8 x 6 Jacobian of the
  // projected corners with respect to (rvec, tvec) at the solution (Gauss-Newton, first order).
  Eigen::Matrix3d p_covariance = Eigen::Matrix3d::Zero();
};

// The IPPE_SQUARE order (top-left, top-right, bottom-right, bottom-left as printed) of
// `corners` given in `kind`'s order.
TagCorners tag_corners_ippe_order(const TagCorners& corners, TagKind kind);

// The pose of a tag whose black border square has side `tag_size_m` (m, > 0), seen at
// `corners` (px, distorted, kind's order): cv::solvePnPGeneric with SOLVEPNP_IPPE_SQUARE gives
// the two poses of the planar ambiguity and SOLVEPNP_SQPNP a third candidate (IPPE fails on a
// tag facing the camera squarely off its axis); each is refined by cv::solvePnPRefineLM (IPPE
// solves the homography of the four points, not the least-squares reprojection problem; the
// refinement makes the covariance above the estimate's own); the one that reprojects best is kept.
// No pose (ok = false and the reason) for corners that are not finite, not a convex quad in
// the kind's order (a mirrored or self-crossing quad), with a side below min_side_px, or whose
// solution lies behind the camera or reprojects badly. Throws std::invalid_argument for a
// non-positive or non-finite tag_size_m, bad intrinsics or bad options.
TagPose tag_pose(const TagCorners& corners, TagKind kind, double tag_size_m, const CameraIntrinsics& camera,
                 const TagPoseOptions& options = {});

}  // namespace lfsim::vision
