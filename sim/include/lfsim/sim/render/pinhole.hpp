// The renderer's camera as the vision library models it (vision::PinholeCamera): the one
// conversion between the two, so that no caller copies fields by hand.
#pragma once

#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/vision/homography.hpp"

#include <Eigen/Geometry>

namespace lfsim::sim {

// fx, fy, cx, cy from `intrinsics`; the pose from `T_camera_follower` (maps F points into
// the OpenCV camera frame C). A PinholeCamera has no lens distortion: the coefficients of
// `intrinsics.dist` are left out, as the plane homography of the paper leaves them out.
vision::PinholeCamera pinhole_camera(const Intrinsics& intrinsics, const Eigen::Isometry3d& T_camera_follower);

}  // namespace lfsim::sim
