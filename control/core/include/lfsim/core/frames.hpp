// Frame conventions for all of lfsim (docs/frames.md says the same with figures).
//
// World frame W: the simulator's plane, x and y in metres, z up; angles counter-clockwise
//   from +x, radians.
// Robot pose (x, y, theta): the robot's body centre in W and its heading; the robot
//   drives forward along (cos theta, sin theta).
// Follower frame F (the paper's world frame): origin at the centre of the follower's
//   front edge, X to the right seen from above, Y forward, Z up.
// Camera frame C (OpenCV): x right, y down, z forward along the optical axis.
// Image: u = column (right), v = row (down), (0,0) the centre of the top-left pixel.
//
// The "relative position of the leader" is the identifier centre in F.
#pragma once

#include "lfsim/core/angles.hpp"

#include <Eigen/Core>

#include <cmath>

namespace lfsim {

// A planar pose in the world frame W.
struct Pose2 {
  double x = 0.0;      // m
  double y = 0.0;      // m
  double theta = 0.0;  // rad, heading from +x, counter-clockwise
};

// A planar twist in the robot's own frame.
struct Twist2 {
  double v = 0.0;      // m/s, forward
  double omega = 0.0;  // rad/s, counter-clockwise
};

// Wraps an angle to (-pi, pi].
inline double wrap_angle(double a) {
  a = std::remainder(a, 2.0 * kPi);
  return a <= -kPi ? a + 2.0 * kPi : a;
}

// Bearing of a point in F, rad: atan2(-X, Y), positive to the left, 0 straight ahead.
inline double bearing_of(const Eigen::Vector2d& p_follower) {
  return std::atan2(-p_follower.x(), p_follower.y());
}

// Maps a point given in W to the follower frame F of a follower whose body centre
// is at `follower` and whose front edge lies `front_offset_m` ahead of that centre.
inline Eigen::Vector2d world_to_follower(const Pose2& follower, double front_offset_m,
                                         const Eigen::Vector2d& p_world) {
  const Eigen::Vector2d fwd(std::cos(follower.theta), std::sin(follower.theta));
  const Eigen::Vector2d right(fwd.y(), -fwd.x());
  const Eigen::Vector2d d = p_world - Eigen::Vector2d(follower.x, follower.y) - front_offset_m * fwd;
  return {d.dot(right), d.dot(fwd)};  // (X right, Y forward)
}

// Inverse of world_to_follower.
inline Eigen::Vector2d follower_to_world(const Pose2& follower, double front_offset_m,
                                         const Eigen::Vector2d& p_follower) {
  const Eigen::Vector2d fwd(std::cos(follower.theta), std::sin(follower.theta));
  const Eigen::Vector2d right(fwd.y(), -fwd.x());
  return Eigen::Vector2d(follower.x, follower.y) + front_offset_m * fwd +
         p_follower.x() * right + p_follower.y() * fwd;
}

}  // namespace lfsim
