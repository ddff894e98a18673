// The simulated world: a planar Box2D world (top-down, SI units) with two
// differential-drive robots, walls and obstacles, stepped at a fixed physics step.
//
// Robot model. A rigid body with the robot's footprint and mass; two driven wheels on
// an axle through the body centre, wheel_base_m apart. Each wheel carries the normal
// force N = m g / 2 and passes traction to the floor at its contact point:
//   - laterally it removes the sideways velocity of that point (no skid) and
//   - longitudinally it drives the point's ground speed towards the motor's rim speed,
// both through one friction circle |F| <= mu N, so a wheel skids only past the limit.
// These are solved as velocity constraints by sequential impulses before each Box2D
// step; Box2D then resolves contacts with walls, obstacles and the other robot.
//
// Motor model, per wheel: the commanded rim speed is clamped to +-max_wheel_speed; the
// motor speed follows it with a first-order lag tau (exact discretisation,
// s += (target - s)(1 - exp(-dt/tau))), and each step's change is clamped to
// max_wheel_accel * dt.
//
// Frames: see lfsim/core/frames.hpp. Box2D is private to the implementation.
#pragma once

#include "lfsim/core/frames.hpp"
#include "lfsim/core/ground_truth.hpp"
#include "lfsim/sim/motion.hpp"
#include "lfsim/sim/scene.hpp"

#include <Eigen/Geometry>

#include <cstdint>
#include <memory>
#include <vector>

namespace lfsim::sim {

enum class RobotId { leader = 0, follower = 1 };

enum class CollisionKind { robot_wall, robot_obstacle, robot_robot };
const char* to_string(CollisionKind k);

// One contact that began (Box2D BeginContact between touching shapes).
struct CollisionEvent {
  double t = 0.0;       // s, time of the physics step in which it began
  CollisionKind kind = CollisionKind::robot_wall;
  RobotId robot = RobotId::leader;  // the robot involved (leader for robot-robot)
  int obstacle = -1;    // index into WorldConfig::obstacles for robot_obstacle, else -1
};

struct CollisionCounts {
  int robot_wall = 0;
  int robot_obstacle = 0;
  int robot_robot = 0;
  int total() const { return robot_wall + robot_obstacle + robot_robot; }
};

// Rim speeds of a robot's two wheels, m/s (positive = forward).
struct WheelSpeeds {
  double left = 0.0;
  double right = 0.0;
};

class World {
 public:
  // Builds the arena, obstacles and both robots of `scene`; attaches the leader's
  // motion source (scene.leader_motion, seeded with scene.seed) and, when
  // scene.controller.type == "script", the follower's (controller.script, seed + 1).
  // Otherwise the follower is driven only by set_command / set_wheel_speeds.
  explicit World(const Scene& scene);
  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Advances one physics step of dt(): motion sources give commands, motors follow,
  // wheel traction acts, Box2D steps and reports contacts.
  void step();
  // Steps until time() >= t - dt()/2 (so advance_to(k * dt) lands on step k exactly).
  void advance_to(double t);

  double time() const;            // s, steps() * dt()
  std::uint64_t steps() const;
  double dt() const;              // s, the fixed physics step

  // External commands; they replace the robot's motion source, if it had one.
  // A twist becomes rim speeds v -+ omega b / 2, scaled down together (keeping the
  // curvature) when one exceeds max_wheel_speed.
  void set_command(RobotId robot, const Twist2& command);
  void set_wheel_speeds(RobotId robot, const WheelSpeeds& rim_speeds);
  // Replaces (or with nullptr removes) a robot's motion source.
  void set_motion_source(RobotId robot, std::unique_ptr<MotionSource> source);
  // Places a robot at rest at `pose` (motors stopped), e.g. for calibration shots.
  void teleport(RobotId robot, const Pose2& pose);

  Pose2 pose(RobotId robot) const;
  Twist2 twist(RobotId robot) const;          // body frame: v forward, omega
  WheelSpeeds motor_speeds(RobotId robot) const;   // current motor rim speeds
  WheelSpeeds commanded_speeds(RobotId robot) const;  // after clamping to the speed limit
  GroundTruth truth() const;

  // The identifier centre, in W and in F (the quantity the vision estimates).
  Eigen::Vector3d identifier_world() const;
  Eigen::Vector3d identifier_follower() const;
  // The leader's identifier plate: origin at the checker centre, x to the right as
  // seen from behind (the leader's right), y up, z the plate normal pointing backwards
  // out of the leader (towards a follower behind it).
  Eigen::Isometry3d T_world_identifier() const;
  // The follower camera in the OpenCV convention (x right, y down, z forward along the
  // optical axis), from the CameraMount: at F's (lateral_m, forward_m, height_m),
  // yawed left by yaw_deg and pitched down by tilt_deg.
  Eigen::Isometry3d T_world_camera() const;
  Eigen::Isometry3d T_follower_camera() const;

  const std::vector<CollisionEvent>& collisions() const;
  CollisionCounts collision_counts() const;

  const Scene& scene() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The camera mount as a pose in F (OpenCV camera axes), independent of any world.
Eigen::Isometry3d camera_in_follower(const CameraMount& mount);

}  // namespace lfsim::sim
