#include "lfsim/sim/render/pinhole.hpp"

namespace lfsim::sim {

vision::PinholeCamera pinhole_camera(const Intrinsics& intrinsics, const Eigen::Isometry3d& T_camera_follower) {
  vision::PinholeCamera pin;
  pin.fx = intrinsics.fx;
  pin.fy = intrinsics.fy;
  pin.cx = intrinsics.cx;
  pin.cy = intrinsics.cy;
  pin.R_camera_follower = T_camera_follower.linear();
  pin.p_follower_camera = T_camera_follower.inverse().translation();
  return pin;
}

}  // namespace lfsim::sim
