// Motion sources: each primitive behaves as documented, in the world with its motors.
#include "lfsim/sim/motion.hpp"
#include "lfsim/core/angles.hpp"
#include "lfsim/sim/world.hpp"

#include "sim_test_util.hpp"
#include "lfsim/test/files.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

namespace lfsim::sim {
namespace {

using ::testing::HasSubstr;
using test::error_of;
using test::scene_from;

Scene with_motion(const std::string& motion, const std::string& size = "[12, 12]") {
  return scene_from("world: {size: " + size + "}\n"
                    "leader: {start: {x: 0, y: 0, theta_deg: 90}}\n"
                    "follower: {start: {x: 0, y: -0.9, theta_deg: 90}}\n"
                    "leader_motion: " + motion + "\ncontroller: {type: parked}\n");
}

// After one period (two lobes) the leader is back at its start pose. Starting from rest
// it trails the ideal path by up to v tau + v^2 / (2 a_max) = 1.5 + 2.25 cm along the
// track (measured: 2.5 cm along, 0.8 mm across, 0.9 deg of heading).
TEST(Motion, FigureEightReturnsNearTheStart) {
  const Scene s = with_motion("{type: figure-eight, v: 0.3, radius_m: 0.8, start_delay_s: 1.0}");
  World w(s);
  const double period = figure_eight_period(s.leader_motion);
  EXPECT_NEAR(period, 4.0 * kPi * 0.8 / 0.3, 1e-12);
  w.advance_to(1.0 + 0.5 * period);
  const Pose2 half = w.pose(RobotId::leader);
  EXPECT_NEAR(half.x, 0.0, 0.05);  // back at the crossing after the first lobe
  w.advance_to(1.0 + period);
  const Pose2 p = w.pose(RobotId::leader);
  constexpr double kPosTol = 0.05;  // m, the start-up lag above plus margin
  EXPECT_NEAR(p.x, 0.0, kPosTol);
  EXPECT_NEAR(p.y, 0.0, kPosTol);
  EXPECT_NEAR(wrap_angle(p.theta - kPi / 2), 0.0, 3.0 * kPi / 180.0);
  EXPECT_EQ(w.collision_counts().total(), 0);
}

TEST(Motion, StopAndGoStops) {
  World w(with_motion("{type: stop-and-go, v: 0.3, go_s: 3, stop_s: 2}"));
  w.advance_to(2.5);
  EXPECT_NEAR(w.twist(RobotId::leader).v, 0.3, 0.003);
  w.advance_to(4.5);  // 1.5 s into the stop
  EXPECT_NEAR(w.twist(RobotId::leader).v, 0.0, 1e-4);
  const double y = w.pose(RobotId::leader).y;
  w.advance_to(4.9);
  EXPECT_NEAR(w.pose(RobotId::leader).y, y, 1e-4);
  w.advance_to(7.0);  // going again
  EXPECT_NEAR(w.twist(RobotId::leader).v, 0.3, 0.003);
}

TEST(Motion, StartDelayHoldsStill) {
  World w(with_motion("{type: straight, v: 0.3, start_delay_s: 2}"));
  w.advance_to(1.9);
  EXPECT_EQ(w.pose(RobotId::leader).y, 0.0);
  w.advance_to(4.0);
  EXPECT_GT(w.pose(RobotId::leader).y, 0.5);
}

TEST(Motion, ArcFromRadius) {
  MotionConfig c;
  c.type = "arc";
  c.v = 0.3;
  c.omega = 0.0;
  c.radius_m = 0.6;
  auto src = make_motion_source(c, 1, WorldConfig{});
  const Twist2 t = src->command(0.0, {}, {});
  EXPECT_DOUBLE_EQ(t.omega, 0.5);
  c.type = "none";
  EXPECT_EQ(make_motion_source(c, 1, WorldConfig{}), nullptr);
}

std::vector<Twist2> random_walk_commands(std::uint64_t seed) {
  MotionConfig c;
  c.type = "random-walk";
  c.change_every_s = 0.5;
  auto src = make_motion_source(c, seed, WorldConfig{});
  std::vector<Twist2> out;
  for (int k = 0; k < 100; ++k) out.push_back(src->command(0.1 * k, {}, {}));
  return out;
}

TEST(Motion, RandomWalkIsDeterministicPerSeed) {
  const auto a = random_walk_commands(7), b = random_walk_commands(7), c = random_walk_commands(8);
  int differ = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].omega, b[i].omega);
    differ += a[i].omega != c[i].omega;
  }
  EXPECT_GT(differ, 50);
  // Targets change every 0.5 s and hold in between.
  EXPECT_EQ(a[0].omega, a[4].omega);
  EXPECT_NE(a[4].omega, a[5].omega);
}

// The walk turns back from the walls: over two minutes in a 4 x 4 m arena it never
// touches one.
TEST(Motion, RandomWalkStaysInTheArena) {
  World w(scene_from("world: {size: [4, 4]}\nseed: 3\n"
                     "leader: {start: {x: 0, y: 0, theta_deg: 0}}\n"
                     "follower: {start: {x: 1.7, y: 1.7, theta_deg: 0}}\n"
                     "leader_motion: {type: random-walk, v: 0.3, turn_rate_std: 0.8}\n"
                     "controller: {type: parked}\n"));
  w.advance_to(120.0);
  EXPECT_EQ(w.collision_counts().robot_wall, 0);
}

TEST(Motion, WaypointsAreVisitedAndTheLastIsHeld) {
  World w(with_motion("{type: waypoints, reach_m: 0.1, waypoints: [{x: 0, y: 1, speed: 0.3}, "
                      "{x: 1, y: 2, speed: 0.3}, {x: 2, y: 1, speed: 0.2}]}"));
  std::array<double, 3> closest{1e9, 1e9, 1e9};
  const std::array<Eigen::Vector2d, 3> wp{Eigen::Vector2d(0, 1), Eigen::Vector2d(1, 2), Eigen::Vector2d(2, 1)};
  for (int k = 0; k < 240 * 30; ++k) {
    w.step();
    const Pose2 p = w.pose(RobotId::leader);
    for (std::size_t i = 0; i < 3; ++i) closest[i] = std::min(closest[i], (Eigen::Vector2d(p.x, p.y) - wp[i]).norm());
  }
  for (double d : closest) EXPECT_LT(d, 0.1 + 0.01);
  EXPECT_NEAR(w.twist(RobotId::leader).v, 0.0, 1e-3);
}

// Operator files of the tests below, in one scratch folder removed at exit.
std::string write_file(const std::string& name, const std::string& text) {
  static const lfsim::test::ScratchDir dir("lfsim-motion");
  lfsim::test::write_text(dir / name, text);
  return (dir / name).string();
}

TEST(Motion, OperatorReplayInterpolates) {
  MotionConfig c;
  c.type = "operator";
  c.operator_samples = load_operator_csv(write_file("op_ok.csv", "# comment\nt,v,omega\n0,0,0\n1,0.2,0.4\n2,0.2,-0.4\n"));
  ASSERT_EQ(c.operator_samples.size(), 3u);
  auto lin = make_motion_source(c, 1, WorldConfig{});
  EXPECT_NEAR(lin->command(0.5, {}, {}).v, 0.1, 1e-12);
  EXPECT_NEAR(lin->command(1.5, {}, {}).omega, 0.0, 1e-12);
  EXPECT_EQ(lin->command(2.5, {}, {}).v, 0.0);  // after the recording
  c.operator_interp = "hold";
  auto hold = make_motion_source(c, 1, WorldConfig{});
  EXPECT_EQ(hold->command(0.5, {}, {}).v, 0.0);
  EXPECT_EQ(hold->command(1.5, {}, {}).omega, 0.4);
}

TEST(Motion, OperatorCsvErrorsNameFileAndLine) {
  struct Case {
    const char* name;
    const char* text;
    const char* expect;
  };
  const Case cases[] = {
      {"header", "time,v,omega\n0,0,0\n", ":1: expected the header 't,v,omega'"},
      {"fields", "t,v,omega\n0,0,0\n1,0.1\n", ":3: expected 3 fields"},
      {"number", "t,v,omega\n0,0,0\n1,fast,0\n", ":3: field v 'fast' is not a finite number"},
      {"order", "t,v,omega\n0,0,0\n1,0,0\n1,0,0\n", ":4: time 1 does not increase"},
      {"negative", "t,v,omega\n-1,0,0\n", ":2: time -1 is negative"},
      {"range", "t,v,omega\n0,9,0\n", ":2: command out of range"},
      {"empty", "", ":1: empty operator file"},
      {"nosamples", "t,v,omega\n", "no samples after the header"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string path = write_file(std::string("op_") + c.name + ".csv", c.text);
    const std::string msg = error_of([&] { load_operator_csv(path); });
    EXPECT_THAT(msg, HasSubstr(path));
    EXPECT_THAT(msg, HasSubstr(c.expect));
  }
  EXPECT_THAT(error_of([] { load_operator_csv("/nonexistent/op.csv"); }), HasSubstr("cannot open operator file"));
}

}  // namespace
}  // namespace lfsim::sim

namespace lfsim::sim {
namespace {

// The operator scene replays its recording: the leader's path matches the unicycle
// integral of the CSV commands. The motor lag (tau = 0.05 s) and the acceleration limit
// delay the robot by about tau against the ideal unicycle; measured 1.3 cm at most.
TEST(Motion, OperatorSceneFollowsTheRecording) {
  const Scene s = load_scene(test::scene_path("operator.yaml"));
  World w(s);
  auto src = make_motion_source(s.leader_motion, s.seed, s.world);
  Pose2 ref = s.leader.start;
  const double dt = w.dt();
  double max_err = 0.0;
  while (w.time() < 40.0) {
    const Twist2 c = src->command(w.time(), ref, {});
    w.step();
    ref.x += c.v * std::cos(ref.theta) * dt;
    ref.y += c.v * std::sin(ref.theta) * dt;
    ref.theta += c.omega * dt;
    const Pose2 p = w.pose(RobotId::leader);
    max_err = std::max(max_err, std::hypot(p.x - ref.x, p.y - ref.y));
  }
  constexpr double kPathTol = 0.03;  // m, twice the measured lag error
  EXPECT_LT(max_err, kPathTol);
  EXPECT_GT(std::hypot(ref.x - s.leader.start.x, ref.y - s.leader.start.y), 1.0);  // it went somewhere
}

}  // namespace
}  // namespace lfsim::sim
