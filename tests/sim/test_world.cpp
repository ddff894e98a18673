// The world's physics against the analytic models it should reproduce.
#include "lfsim/sim/world.hpp"
#include "lfsim/core/angles.hpp"

#include "sim_test_util.hpp"

#include <Eigen/Dense>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

namespace lfsim::sim {
namespace {

using test::scene_from;

// A large empty arena, leader at the origin heading +x, follower parked far away.
std::string open_arena(const std::string& extra_leader = "", const std::string& motion = "{type: none}") {
  return "world: {size: [20, 20], walls: false}\n"
         "leader: {start: {x: 0, y: 0, theta_deg: 0}" + extra_leader + "}\n"
         "follower: {start: {x: -8, y: -8, theta_deg: 90}}\n"
         "leader_motion: " + motion + "\n"
         "controller: {type: parked}\n";
}

// Least-squares circle through points (Kasa fit): x^2 + y^2 = 2 a x + 2 b y + c.
struct Circle {
  double cx, cy, r;
};
Circle fit_circle(const std::vector<Eigen::Vector2d>& pts) {
  Eigen::MatrixXd A(static_cast<Eigen::Index>(pts.size()), 3);
  Eigen::VectorXd rhs(static_cast<Eigen::Index>(pts.size()));
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto k = static_cast<Eigen::Index>(i);
    A.row(k) << 2 * pts[i].x(), 2 * pts[i].y(), 1.0;
    rhs(k) = pts[i].squaredNorm();
  }
  const Eigen::Vector3d s = A.colPivHouseholderQr().solve(rhs);
  return {s(0), s(1), std::sqrt(s(2) + s(0) * s(0) + s(1) * s(1))};
}

// Constant (v, omega) must give the unicycle's circle of radius v / omega at speed v.
TEST(World, ConstantTwistMatchesUnicycleArc) {
  constexpr double kV = 0.3, kOmega = 0.5;
  constexpr double kRelTol = 0.01;  // 1 %: the motor lag and Box2D's integration
  World w(scene_from(open_arena("", "{type: twist, v: 0.3, omega: 0.5}")));
  w.advance_to(1.0);  // past the motor lag
  std::vector<Eigen::Vector2d> pts;
  double speed_sum = 0, omega_sum = 0;
  int n = 0;
  for (int k = 0; k < 240 * 12; ++k) {
    w.step();
    const Pose2 p = w.pose(RobotId::leader);
    pts.emplace_back(p.x, p.y);
    const Twist2 tw = w.twist(RobotId::leader);
    speed_sum += tw.v;
    omega_sum += tw.omega;
    ++n;
  }
  const Circle c = fit_circle(pts);
  EXPECT_NEAR(c.r, kV / kOmega, kRelTol * kV / kOmega);
  EXPECT_NEAR(speed_sum / n, kV, kRelTol * kV);
  EXPECT_NEAR(omega_sum / n, kOmega, kRelTol * kOmega);
  // Started at the origin heading +x turning left: centre near (0, 0.6). While the
  // acceleration limit binds, both rims speed up at the same rate, so the robot first
  // runs straight for about 2 cm and the centre moves forward by as much.
  EXPECT_NEAR(c.cx, 0.02, 0.01);
  EXPECT_NEAR(c.cy, 0.6, 0.01);
}

TEST(World, StraightLineDistance) {
  World w(scene_from(open_arena("", "{type: straight, v: 0.4}")));
  w.advance_to(1.0);
  const Pose2 a = w.pose(RobotId::leader);
  w.advance_to(6.0);
  const Pose2 b = w.pose(RobotId::leader);
  EXPECT_NEAR(b.x - a.x, 0.4 * 5.0, 0.01 * 2.0);
  EXPECT_NEAR(b.y, 0.0, 1e-4);
  EXPECT_NEAR(b.theta, 0.0, 1e-4);
}

// First-order lag with exact discretisation: after t = tau the motor is at
// 1 - 1/e = 63.2 % of a step, to rounding.
TEST(World, MotorLagStepResponse) {
  World w(scene_from(open_arena(", motor_tau_s: 0.05, max_wheel_accel: 1000, friction: 3")));
  w.set_wheel_speeds(RobotId::leader, {0.5, 0.5});
  const int steps_to_tau = static_cast<int>(std::lround(0.05 / w.dt()));
  for (int k = 0; k < steps_to_tau; ++k) w.step();
  EXPECT_NEAR(w.motor_speeds(RobotId::leader).left, 0.5 * (1.0 - std::exp(-1.0)), 1e-9);
  EXPECT_NEAR(w.motor_speeds(RobotId::leader).right,
              0.5 * (1.0 - std::exp(-1.0)), 1e-9);
  // With ample traction the body follows the rims within a step's lag.
  EXPECT_NEAR(w.twist(RobotId::leader).v, 0.5 * (1.0 - std::exp(-1.0)), 0.02);
  w.advance_to(1.0);
  EXPECT_NEAR(w.twist(RobotId::leader).v, 0.5, 1e-3);
}

TEST(World, AccelerationAndSpeedLimits) {
  World w(scene_from(open_arena(", motor_tau_s: 0, max_wheel_accel: 2.0, max_wheel_speed: 0.8")));
  w.set_wheel_speeds(RobotId::leader, {5.0, 5.0});  // clamped to 0.8
  EXPECT_DOUBLE_EQ(w.commanded_speeds(RobotId::leader).left, 0.8);
  w.advance_to(0.2);
  EXPECT_NEAR(w.motor_speeds(RobotId::leader).left, 2.0 * 0.2, 1e-9);
  w.advance_to(2.0);
  EXPECT_DOUBLE_EQ(w.motor_speeds(RobotId::leader).right, 0.8);
  EXPECT_NEAR(w.twist(RobotId::leader).v, 0.8, 1e-3);
}

// A twist beyond the wheel limit is scaled down as a whole, keeping its curvature.
TEST(World, SaturatedTwistKeepsCurvature) {
  World w(scene_from(open_arena(", max_wheel_speed: 0.5, wheel_base_m: 0.2")));
  w.set_command(RobotId::leader, {1.0, 2.0});  // rims 0.8 and 1.2 -> 0.333, 0.5
  const WheelSpeeds s = w.commanded_speeds(RobotId::leader);
  EXPECT_DOUBLE_EQ(s.right, 0.5);
  const double v = 0.5 * (s.left + s.right), omega = (s.right - s.left) / 0.2;
  EXPECT_NEAR(omega / v, 2.0, 1e-12);
}

TEST(World, DrivenIntoAWallStopsAndReportsTheCollision) {
  World w(scene_from("world: {size: [3, 3], walls: true}\n"
                     "leader: {start: {x: 0, y: 0, theta_deg: 0}}\n"
                     "follower: {start: {x: -1, y: -1, theta_deg: 90}}\n"
                     "leader_motion: {type: straight, v: 0.5}\n"
                     "controller: {type: parked}\n"));
  w.advance_to(6.0);
  // Front face at x = 1.5 - 0.15 (Box2D keeps a polygon skin of about 1 cm).
  const Pose2 p = w.pose(RobotId::leader);
  EXPECT_LT(p.x, 1.5 - 0.15 + 0.005);
  EXPECT_GT(p.x, 1.5 - 0.15 - 0.03);
  EXPECT_NEAR(w.twist(RobotId::leader).v, 0.0, 1e-3);
  ASSERT_EQ(w.collision_counts().robot_wall, 1);
  EXPECT_EQ(w.collision_counts().total(), 1);
  const CollisionEvent& e = w.collisions().front();
  EXPECT_EQ(e.kind, CollisionKind::robot_wall);
  EXPECT_EQ(e.robot, RobotId::leader);
  // 1.35 m at 0.5 m/s, less the skin, plus the motor lag.
  EXPECT_NEAR(e.t, 1.35 / 0.5, 0.15);
}

TEST(World, ObstacleAndRobotContactsAreClassified) {
  World w(scene_from("world:\n  size: [10, 10]\n  obstacles:\n"
                     "    - {shape: circle, pose: {x: 1.0, y: 0}, radius: 0.2}\n"
                     "leader: {start: {x: 0, y: 0, theta_deg: 0}}\n"
                     "follower: {start: {x: 0, y: -1.0, theta_deg: 90}}\n"
                     "leader_motion: {type: straight, v: 0.4}\n"
                     "controller: {type: parked}\n"));
  w.advance_to(3.0);
  ASSERT_EQ(w.collision_counts().robot_obstacle, 1);
  EXPECT_EQ(w.collisions().front().obstacle, 0);
  // Back the leader into the parked follower.
  w.teleport(RobotId::leader, {0.0, -0.3, kPi / 2});
  w.set_command(RobotId::leader, {-0.3, 0.0});
  w.advance_to(5.0);
  EXPECT_EQ(w.collision_counts().robot_robot, 1);
  EXPECT_EQ(w.collisions().back().kind, CollisionKind::robot_robot);
}

// Lateral drift per step: the displacement over one step perpendicular to the heading
// at its start (Box2D integrates the velocity the wheels leave, then rotates, so the
// post-step velocity itself is turned by omega dt against the new heading).
double max_lateral_drift(World& w, int steps) {
  double max_drift = 0.0;
  Pose2 prev = w.pose(RobotId::leader);
  for (int k = 0; k < steps; ++k) {
    w.step();
    const Pose2 p = w.pose(RobotId::leader);
    const double lateral = -std::sin(prev.theta) * (p.x - prev.x) + std::cos(prev.theta) * (p.y - prev.y);
    max_drift = std::max(max_drift, std::abs(lateral) / w.dt());
    prev = p;
  }
  return max_drift;
}

// Below the friction limit the wheels do not skid sideways through a turn
// (centripetal 0.4 m/s^2 << mu g = 7.8 m/s^2). The bound is float rounding of Box2D's
// positions (~1e-7 m per 1/240 s step).
TEST(World, NoLateralSkidBelowTheFrictionLimit) {
  World w(scene_from(open_arena("", "{type: twist, v: 0.4, omega: 1.0}")));
  EXPECT_LT(max_lateral_drift(w, 240 * 5), 1e-4);
}

// Past the limit the robot slides out: at mu = 0.01 (mu g = 0.098 m/s^2) the same turn
// needs 0.4 m/s^2 of centripetal acceleration, which the tyres cannot give.
TEST(World, SkidsPastTheFrictionLimit) {
  World w(scene_from(open_arena(", friction: 0.01", "{type: twist, v: 0.4, omega: 1.0}")));
  w.advance_to(20.0);
  EXPECT_GT(max_lateral_drift(w, 240 * 5), 0.05);
}

TEST(World, GroundTruthGeometryAtTheStart) {
  World w(default_scene());
  // Default: follower front 0.6 m behind the identifier, both heading +y.
  const Eigen::Vector3d p = w.identifier_follower();
  EXPECT_NEAR(p.x(), 0.0, 1e-6);
  EXPECT_NEAR(p.y(), 0.6, 1e-6);
  EXPECT_DOUBLE_EQ(p.z(), 0.15);
  const Eigen::Vector3d pw = w.identifier_world();
  EXPECT_NEAR(pw.y(), -0.15, 1e-6);

  const Eigen::Isometry3d Ti = w.T_world_identifier();
  EXPECT_TRUE(Ti.linear().isUnitary(1e-9));
  EXPECT_NEAR(Ti.linear().determinant(), 1.0, 1e-9);
  EXPECT_NEAR(Ti.linear().col(2).y(), -1.0, 1e-6);  // facing back, towards the follower
  EXPECT_NEAR(Ti.linear().col(0).x(), 1.0, 1e-6);   // the leader's right is +x when heading +y

  const Eigen::Isometry3d Tc = w.T_world_camera();
  EXPECT_TRUE(Tc.linear().isUnitary(1e-9));
  EXPECT_NEAR(Tc.linear().determinant(), 1.0, 1e-9);
  EXPECT_NEAR(Tc.translation().y(), -0.75, 1e-6);  // on the front edge
  EXPECT_DOUBLE_EQ(Tc.translation().z(), 0.25);
  const double tilt = 10.0 * kPi / 180.0;
  EXPECT_NEAR(Tc.linear().col(2).y(), std::cos(tilt), 1e-6);   // optical axis forward
  EXPECT_NEAR(Tc.linear().col(2).z(), -std::sin(tilt), 1e-6);  // and down
  EXPECT_NEAR(Tc.linear().col(0).x(), 1.0, 1e-6);              // image x = right
  EXPECT_LT(Tc.linear().col(1).z(), 0.0);                      // image y points down

  // The identifier lies 0.1 m below the camera, 0.6 m ahead: in the camera frame it is
  // centred horizontally, ahead (z > 0) and, with 10 deg of tilt, just below the axis.
  const Eigen::Vector3d pc = Tc.inverse() * pw;
  EXPECT_NEAR(pc.x(), 0.0, 1e-6);
  EXPECT_GT(pc.z(), 0.5);
  const double below = std::atan2(0.1, 0.6) - tilt;  // angle under the optical axis
  EXPECT_NEAR(std::atan2(pc.y(), pc.z()), below, 1e-6);
}

// The camera pose and the follower frame agree: the identifier mapped W -> C -> F is
// the identifier in F, for followers anywhere and headed anywhere.
TEST(World, CameraPoseAgreesWithTheFollowerFrame) {
  World w(default_scene({{"follower.camera.yaw_deg", "20"}, {"follower.camera.lateral_m", "0.03"}}));
  const std::array<Pose2, 3> poses{Pose2{1.0, -2.0, 0.3}, Pose2{-1.5, 0.5, -2.0}, Pose2{0.0, -1.5, 3.0}};
  for (const Pose2& p : poses) {
    SCOPED_TRACE(p.theta);
    w.teleport(RobotId::follower, p);
    const Eigen::Vector3d via_camera =
        w.T_follower_camera() * (w.T_world_camera().inverse() * w.identifier_world());
    EXPECT_LT((via_camera - w.identifier_follower()).norm(), 1e-6);
  }
}

TEST(World, CameraMountYawAndOffsets) {
  CameraMount m;
  m.yaw_deg = 90.0;
  m.tilt_deg = 0.0;
  m.lateral_m = 0.05;
  m.forward_m = -0.02;
  const Eigen::Isometry3d T = camera_in_follower(m);
  EXPECT_NEAR(T.linear().col(2).x(), -1.0, 1e-12);  // looking left (-X of F)
  EXPECT_NEAR(T.translation().x(), 0.05, 1e-12);
  EXPECT_NEAR(T.translation().y(), -0.02, 1e-12);
}

TEST(World, TeleportPlacesARobotAtRest) {
  World w(default_scene());
  w.advance_to(3.0);
  w.teleport(RobotId::leader, {0.2, 0.5, 1.0});
  const Pose2 p = w.pose(RobotId::leader);
  EXPECT_NEAR(p.x, 0.2, 1e-6);
  EXPECT_NEAR(p.theta, 1.0, 1e-6);
  EXPECT_EQ(w.motor_speeds(RobotId::leader).left, 0.0);
}

TEST(World, AdvanceToLandsOnWholeSteps) {
  World w(default_scene());
  w.advance_to(0.5);
  EXPECT_EQ(w.steps(), 120u);
  w.advance_to(0.5);
  EXPECT_EQ(w.steps(), 120u);
  w.advance_to(1.0 / 30.0 + 0.5);
  EXPECT_EQ(w.steps(), 128u);
}

TEST(World, RejectsNonFiniteCommands) {
  World w(default_scene());
  EXPECT_THROW(w.set_command(RobotId::follower, {std::nan(""), 0.0}), std::invalid_argument);
  EXPECT_THROW(w.set_wheel_speeds(RobotId::follower, {0.0, INFINITY}), std::invalid_argument);
}

std::uint64_t pose_hash(const Scene& s, int steps) {
  World w(s);
  test::Fnv1a h;
  for (int k = 0; k < steps; ++k) {
    w.step();
    for (RobotId r : {RobotId::leader, RobotId::follower}) {
      const Pose2 p = w.pose(r);
      h.add(p.x);
      h.add(p.y);
      h.add(p.theta);
    }
  }
  return h.h;
}

TEST(World, TwoRunsAreBitIdentical) {
  const Scene s = load_scene(test::scene_path("corridor.yaml"), {{"controller.type", "script"},
                                                                {"controller.script.type", "random-walk"}});
  EXPECT_EQ(pose_hash(s, 2400), pose_hash(s, 2400));
}

// Pins the physics of a reference scene: any change to the robot model, the motion
// sources or the Box2D set-up changes this hash. Update it deliberately, with the
// reason in the commit message.
TEST(World, ReferenceSceneHash) {
  const Scene s = load_scene(test::scene_path("figure-eight.yaml"),
                             {{"controller.type", "script"}, {"controller.script.type", "random-walk"}});
  constexpr std::uint64_t kReferenceHash = 0x98b4e060c76fd7e5ull;
  EXPECT_EQ(pose_hash(s, 2400), kReferenceHash) << std::hex << pose_hash(s, 2400);
}

// The hashed run, checked without the hash: a differential drive's body centre moves at
// most as fast as its faster wheel rim (v = (v_l + v_r) / 2, |v_l|, |v_r| <= max), so no
// step moves a robot farther than max_wheel_speed * dt, and every pose stays finite.
// Measured: at most 1.04 mm (leader) and 1.25 mm (follower) per step against the 3.33 mm
// the limit allows; kSlackM covers rounding and the contact solver's position correction.
TEST(World, ReferenceSceneRespectsTheWheelSpeedLimit) {
  const Scene s = load_scene(test::scene_path("figure-eight.yaml"),
                             {{"controller.type", "script"}, {"controller.script.type", "random-walk"}});
  constexpr double kSlackM = 1e-4;
  World w(s);
  Pose2 prev[2] = {w.pose(RobotId::leader), w.pose(RobotId::follower)};
  double farthest_step_m[2] = {0.0, 0.0};
  for (int k = 0; k < 2400; ++k) {
    w.step();
    for (int i = 0; i < 2; ++i) {
      const RobotId id = i == 0 ? RobotId::leader : RobotId::follower;
      const RobotConfig& robot = i == 0 ? s.leader : s.follower;
      const Pose2 p = w.pose(id);
      ASSERT_TRUE(std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.theta)) << "step " << k;
      const double step_m = std::hypot(p.x - prev[i].x, p.y - prev[i].y);
      farthest_step_m[i] = std::max(farthest_step_m[i], step_m);
      EXPECT_LE(step_m, robot.max_wheel_speed * w.dt() + kSlackM) << "step " << k << " robot " << i;
      prev[i] = p;
    }
  }
  RecordProperty("leader_farthest_step_mm", std::to_string(1e3 * farthest_step_m[0]));
  RecordProperty("follower_farthest_step_mm", std::to_string(1e3 * farthest_step_m[1]));
  RecordProperty("limit_step_mm", std::to_string(1e3 * s.leader.max_wheel_speed * w.dt()));
  EXPECT_GT(farthest_step_m[0], 0.0) << "the leader moves";
  EXPECT_GT(farthest_step_m[1], 0.0) << "the follower moves";
}

}  // namespace
}  // namespace lfsim::sim
