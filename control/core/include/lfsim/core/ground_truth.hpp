// The exact state of the world at one instant, as the simulator knows it. The simulator
// fills it (sim::World::truth()); the harness hands it to measurement sources with each
// camera frame, where only the oracle may read it, and scores everything against it.
#pragma once

#include "lfsim/core/frames.hpp"

#include <Eigen/Core>

namespace lfsim {

struct GroundTruth {
  double t = 0.0;                       // s
  Pose2 leader, follower;               // body centres in W
  Twist2 leader_twist, follower_twist;  // measured body twist (v forward, omega), robot frame
  Eigen::Vector2d leader_velocity_world{0, 0}, follower_velocity_world{0, 0};  // m/s in W
  Eigen::Vector3d identifier_world{0, 0, 0};     // m, identifier centre in W (z up)
  Eigen::Vector3d identifier_follower{0, 0, 0};  // m, the same point in F (X right, Y fwd, Z up)

  // The identifier centre in F's ground plane (X, Y): the quantity the vision estimates.
  Eigen::Vector2d p_follower() const { return identifier_follower.head<2>(); }
};

}  // namespace lfsim
