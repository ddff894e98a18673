// FollowerController in isolation: the control law against finite differences of the
// true geometry, saturation, rate limits, reverse policy, configuration errors.
#include "lfsim/control/controller.hpp"
#include "lfsim/core/angles.hpp"

#include "control/kinematic_harness.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

namespace lfsim::control {
namespace {

constexpr double kFront = 0.15;

control::ControllerConfig default_config() {
  return control::ControllerConfig{};
}

RelativeMeasurement at(double t, const Eigen::Vector2d& p) {
  RelativeMeasurement m;
  m.t = t;
  m.p_follower = p;
  m.covariance = Eigen::Matrix2d::Identity() * 1e-4;
  return m;
}

TEST(ControlLaw, ImposesExponentialRangeAndBearingDecay) {
  // Apply the law's (v, omega) to the true geometry for +-h and difference the range
  // and bearing: r' = -k_range e_r and b' = -k_bearing e_b must hold exactly.
  // Central differences with h = 1e-6 are exact to ~1e-9 at these magnitudes.
  constexpr double kH = 1e-6;
  constexpr double kTol = 1e-7;
  control::ControllerConfig cfg = default_config();
  cfg.desired_bearing_deg = 10.0;
  const FollowerController ctl(cfg, kFront);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> ux(-0.6, 0.6), uy(0.2, 2.0), uv(-0.5, 0.5);
  const lfsim::Pose2 f0{0.3, -0.1, 0.7};
  for (int i = 0; i < 50; ++i) {
    SCOPED_TRACE("case " + std::to_string(i));
    // Each vector's second component drawn first (argument order is unspecified; this is
    // the order these cases were measured in).
    const double py = uy(rng), px = ux(rng);
    const double vy = uv(rng), vx = uv(rng);
    const Eigen::Vector2d p(px, py);
    const Eigen::Vector2d V(vx, vy);  // leader ground velocity in F's axes
    const lfsim::Twist2 u = ctl.control_law(p, V);
    const Eigen::Vector2d L0 = lfsim::follower_to_world(f0, kFront, p);
    const Eigen::Vector2d V_w = lfsim::follower_to_world(f0, 0.0, V) - Eigen::Vector2d(f0.x, f0.y);
    auto geometry = [&](double h) {
      const lfsim::Pose2 f = testing::drive(f0, u, h);
      return lfsim::world_to_follower(f, kFront, L0 + h * V_w);
    };
    const Eigen::Vector2d pp = geometry(kH), pm = geometry(-kH);
    const double rdot = (pp.norm() - pm.norm()) / (2 * kH);
    const double bdot = lfsim::wrap_angle(bearing_of(pp) - bearing_of(pm)) / (2 * kH);
    const double e_r = p.norm() - cfg.desired_range_m;
    const double e_b = lfsim::wrap_angle(bearing_of(p) - cfg.desired_bearing_deg * kPi / 180.0);
    EXPECT_NEAR(rdot, -cfg.k_range * e_r, kTol);
    EXPECT_NEAR(bdot, -cfg.k_bearing * e_b, kTol);
  }
}

TEST(ControlLaw, AtTheGoalWithAStaticLeaderCommandsNothing) {
  const FollowerController ctl(default_config(), kFront);
  const lfsim::Twist2 u = ctl.control_law({0.0, 0.6}, {0.0, 0.0});
  EXPECT_NEAR(u.v, 0.0, 1e-15);
  EXPECT_NEAR(u.omega, 0.0, 1e-15);
  // A leader straight ahead moving forward: pure feed-forward.
  const lfsim::Twist2 ff = ctl.control_law({0.0, 0.6}, {0.0, 0.3});
  EXPECT_NEAR(ff.v, 0.3, 1e-15);
  EXPECT_NEAR(ff.omega, 0.0, 1e-15);
}

TEST(FollowerController, WaitsStillUntilTheLeaderIsSeen) {
  FollowerController ctl(default_config(), kFront);
  for (int k = 0; k < 10; ++k) {
    const lfsim::Twist2 u = ctl.step(k / 30.0, std::nullopt, {0.0, 0.0});
    EXPECT_EQ(u.v, 0.0);
    EXPECT_EQ(u.omega, 0.0);
    EXPECT_EQ(ctl.follow_status().state, FollowState::kWaiting);
  }
  ctl.step(10 / 30.0, at(10 / 30.0, {0.0, 0.8}), {0.0, 0.0});
  EXPECT_EQ(ctl.follow_status().state, FollowState::kTracking);
  EXPECT_EQ(ctl.follow_status().reacquisitions, 0);
}

TEST(FollowerController, SaturatesAndRateLimits) {
  const control::ControllerConfig cfg = default_config();
  FollowerController ctl(cfg, kFront);
  const double dt = 1.0 / 30.0;
  lfsim::Twist2 prev{0.0, 0.0};
  double vmax_seen = 0.0;
  for (int k = 0; k < 60; ++k) {
    // Far and to the left: both v and omega want to saturate.
    const lfsim::Twist2 u = ctl.step(k * dt, at(k * dt, {-1.5, 3.0}), prev);
    ASSERT_LE(std::abs(u.v), cfg.max_v + 1e-12);
    ASSERT_LE(std::abs(u.omega), cfg.max_omega + 1e-12);
    ASSERT_LE(std::abs(u.v - prev.v), cfg.max_accel * dt + 1e-12);
    ASSERT_LE(std::abs(u.omega - prev.omega), cfg.max_angular_accel * dt + 1e-12);
    vmax_seen = std::max(vmax_seen, u.v);
    prev = u;
  }
  EXPECT_GT(vmax_seen, 0.5 * cfg.max_v);  // the limits bind, not a dead controller
  // Saturation keeps the curvature of the unsaturated law.
  const lfsim::Twist2 raw = ctl.control_law(ctl.tracker().position(), ctl.tracker().velocity());
  EXPECT_NEAR(prev.omega / prev.v, raw.omega / raw.v, 1e-9);
}

TEST(FollowerController, ReversesSlowlyOnlyWhileTracking) {
  control::ControllerConfig cfg = default_config();
  cfg.max_accel = 100.0;  // take the rate limit out of this test
  cfg.max_angular_accel = 100.0;
  FollowerController ctl(cfg, kFront);
  const double dt = 1.0 / 30.0;
  lfsim::Twist2 u;
  for (int k = 0; k < 30; ++k) u = ctl.step(k * dt, at(k * dt, {0.0, 0.35}), {0.0, 0.0});
  EXPECT_EQ(ctl.follow_status().state, FollowState::kTracking);
  EXPECT_NEAR(u.v, -cfg.max_reverse_v, 1e-12);  // too close: back off, capped
  // Measurements stop: coasting must not drive backwards blind.
  double t = 30 * dt;
  for (int k = 0; k < 10; ++k, t += dt) u = ctl.step(t, std::nullopt, {0.0, 0.0});
  EXPECT_EQ(ctl.follow_status().state, FollowState::kCoasting);
  EXPECT_GE(u.v, 0.0);
}

TEST(FollowerController, NoForwardMotionInsideStopRange) {
  // A leader pulling away at 0.3 m/s from very close, with a weak range gain: the
  // feed-forward of its velocity alone would drive forward; inside stop_range_m the
  // controller must not, and once outside it must (so the test has teeth).
  control::ControllerConfig cfg = default_config();
  cfg.max_accel = 100.0;
  cfg.k_range = 0.05;
  FollowerController ctl(cfg, kFront);
  const double dt = 1.0 / 30.0;
  lfsim::Twist2 u;
  for (int k = 0; k < 40; ++k) {
    const double y = 0.05 + 0.3 * k * dt;
    u = ctl.step(k * dt, at(k * dt, {0.0, y}), {0.0, 0.0});
    if (ctl.tracker().position().norm() < cfg.stop_range_m) {
      ASSERT_LE(u.v, 0.0) << "step " << k;
    }
  }
  EXPECT_GT(ctl.tracker().position().norm(), cfg.stop_range_m);
  EXPECT_GT(u.v, 0.1);
}

TEST(FollowerController, BadConfigNamesTheKey) {
  struct Case {
    const char* key;
    void (*set)(control::ControllerConfig&);
  };
  const Case cases[] = {
      {"controller.k_range", [](control::ControllerConfig& c) { c.k_range = -1.0; }},
      {"controller.max_reverse_v", [](control::ControllerConfig& c) { c.max_reverse_v = 5.0; }},
      {"controller.stop_range_m", [](control::ControllerConfig& c) { c.stop_range_m = 0.9; }},
      {"controller.gate_probability", [](control::ControllerConfig& c) { c.gate_probability = 1.5; }},
      {"controller.sigma_a", [](control::ControllerConfig& c) { c.sigma_a = NAN; }},
      {"controller.search_omega", [](control::ControllerConfig& c) { c.search_omega = 9.0; }},
      {"controller.search_sweep_deg", [](control::ControllerConfig& c) { c.search_sweep_deg = 0.5; }},
      // Once accepted by the scene parser but not here, or the other way round.
      {"controller.k_range", [](control::ControllerConfig& c) { c.k_range = 0.0; }},
      {"controller.desired_bearing_deg", [](control::ControllerConfig& c) { c.desired_bearing_deg = 90.0; }},
      {"controller.miss_tolerance_s", [](control::ControllerConfig& c) { c.miss_tolerance_s = 0.0; }},
      {"controller.coast_s", [](control::ControllerConfig& c) { c.coast_s = 0.05; }},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.key);
    control::ControllerConfig cfg = default_config();
    c.set(cfg);
    try {
      FollowerController ctl(cfg, kFront);
      ADD_FAILURE() << "expected a throw";
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(c.key, 0), 0u) << e.what();
    }
  }
}

TEST(FollowerController, TimeGoingBackwardsThrows) {
  FollowerController ctl(default_config(), kFront);
  ctl.step(1.0, std::nullopt, {0.0, 0.0});
  EXPECT_THROW(ctl.step(0.5, std::nullopt, {0.0, 0.0}), std::invalid_argument);
}

}  // namespace
}  // namespace lfsim::control
