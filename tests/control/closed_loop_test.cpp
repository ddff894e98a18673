// The follower controller in a kinematic closed loop on the oracle (kinematic_harness.hpp):
// convergence on a straight line and a circle, limits, stop-and-go without collision,
// losing the leader (coast, then search toward the side last seen) and re-acquiring it.
#include "lfsim/control/controller.hpp"
#include "lfsim/core/angles.hpp"
#include "lfsim/control/measurement.hpp"

#include "control/kinematic_harness.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace lfsim::control {
namespace {

using testing::HarnessConfig;
using testing::Record;


// A camera-like oracle: 1 cm noise plus 1 cm per metre, a 60 deg field of view, 4 m.
OracleConfig camera_like_oracle() {
  OracleConfig o;
  o.noise_std_m = 0.01;
  o.noise_per_m = 0.01;
  o.half_fov_deg = 30.0;
  o.max_range_m = 4.0;
  o.seed = 11;
  return o;
}

struct Steady {
  double mean_range_err = 0.0, rms_range_err = 0.0;
  double mean_bearing_err = 0.0, rms_bearing_err = 0.0;  // rad
};

Steady steady_state(const std::vector<Record>& rec, const control::ControllerConfig& cfg,
                    double from_s) {
  Steady s;
  int n = 0;
  for (const Record& r : rec) {
    if (r.t < from_s) continue;
    const double er = r.range - cfg.desired_range_m;
    const double eb = lfsim::wrap_angle(r.bearing - radians(cfg.desired_bearing_deg));
    s.mean_range_err += er;
    s.rms_range_err += er * er;
    s.mean_bearing_err += eb;
    s.rms_bearing_err += eb * eb;
    ++n;
  }
  s.mean_range_err /= n;
  s.mean_bearing_err /= n;
  s.rms_range_err = std::sqrt(s.rms_range_err / n);
  s.rms_bearing_err = std::sqrt(s.rms_bearing_err / n);
  return s;
}

// Every command within the configured limits, every step.
void expect_within_limits(const std::vector<Record>& rec, const control::ControllerConfig& cfg,
                          double dt) {
  constexpr double kEps = 1e-12;
  lfsim::Twist2 prev{0.0, 0.0};
  for (const Record& r : rec) {
    ASSERT_LE(r.cmd.v, cfg.max_v + kEps) << "t = " << r.t;
    ASSERT_GE(r.cmd.v, -cfg.max_reverse_v - kEps) << "t = " << r.t;
    ASSERT_LE(std::abs(r.cmd.omega), cfg.max_omega + kEps) << "t = " << r.t;
    ASSERT_LE(std::abs(r.cmd.v - prev.v), cfg.max_accel * dt + kEps) << "t = " << r.t;
    ASSERT_LE(std::abs(r.cmd.omega - prev.omega), cfg.max_angular_accel * dt + kEps)
        << "t = " << r.t;
    if (r.state != FollowState::kTracking) {
      ASSERT_GE(r.cmd.v, -kEps) << "blind reverse, t = " << r.t;
    }
    prev = r.cmd;
  }
}

double min_range(const std::vector<Record>& rec) {
  double m = 1e9;
  for (const Record& r : rec) m = std::min(m, r.range);
  return m;
}

int count_state(const std::vector<Record>& rec, FollowState s) {
  return static_cast<int>(
      std::count_if(rec.begin(), rec.end(), [&](const Record& r) { return r.state == s; }));
}

// One steady-state case: a leader on a fixed path, the camera-like oracle, the default
// controller; the steady state is averaged from `steady_from_s` to the end.
struct SteadyCase {
  std::string name;
  lfsim::Pose2 leader_start;
  lfsim::Twist2 leader_twist;
  double duration_s = 30.0;
  double steady_from_s = 20.0;
  double mean_range_tol_m = 0.0, rms_range_tol_m = 0.0;
  double mean_bearing_tol_deg = 0.0, rms_bearing_tol_deg = 0.0;
};

class ConvergesBehindALeader : public ::testing::TestWithParam<SteadyCase> {};

TEST_P(ConvergesBehindALeader, SteadyStateAndLimits) {
  const SteadyCase& c = GetParam();
  const control::ControllerConfig cfg;
  FollowerController ctl(cfg, 0.15);
  OracleSource oracle(camera_like_oracle());
  HarnessConfig h;
  h.duration_s = c.duration_s;
  h.leader_start = c.leader_start;
  h.leader_twist = [twist = c.leader_twist](double) { return twist; };
  const std::vector<Record> rec = testing::run_loop(h, ctl, oracle);
  const Steady s = steady_state(rec, cfg, c.steady_from_s);
  EXPECT_NEAR(s.mean_range_err, 0.0, c.mean_range_tol_m);
  EXPECT_LT(s.rms_range_err, c.rms_range_tol_m);
  EXPECT_NEAR(degrees(s.mean_bearing_err), 0.0, c.mean_bearing_tol_deg);
  EXPECT_LT(degrees(s.rms_bearing_err), c.rms_bearing_tol_deg);
  expect_within_limits(rec, cfg, h.control_dt);
  EXPECT_EQ(count_state(rec, FollowState::kTracking), static_cast<int>(rec.size()));
  RecordProperty("mean_range_err_mm", std::to_string(s.mean_range_err * 1e3));
  RecordProperty("rms_range_err_mm", std::to_string(s.rms_range_err * 1e3));
  RecordProperty("mean_bearing_err_deg", std::to_string(degrees(s.mean_bearing_err)));
  RecordProperty("rms_bearing_err_deg", std::to_string(degrees(s.rms_bearing_err)));
}

INSTANTIATE_TEST_SUITE_P(
    ClosedLoop, ConvergesBehindALeader,
    ::testing::Values(
        // Starts 1.0 m away, 11 deg to the left; steady state over the last 10 s of 30.
        // The oracle's 1.6 cm noise at 0.6 m filtered by the tracker leaves a few mm of
        // range jitter; the mean must be near zero (no lag on a straight line).
        SteadyCase{"StraightLine", {1.3, 0.2, 0.0}, {0.3, 0.0}, 30.0, 20.0, 0.005, 0.015, 0.5, 1.5},
        // 0.3 m/s on a 1 m radius circle, the last 15 s of 40. The constant-velocity
        // filter lags a turning leader (measured: -10.6 mm mean range error with this
        // noise, -5.5 mm without noise, -0.7 mm noise-free with sigma_a = 20): the range
        // tolerance allows for that lag.
        SteadyCase{"Circle", {0.9, 0.0, 0.0}, {0.3, 0.3}, 40.0, 25.0, 0.015, 0.02, 1.5, 2.5}),
    [](const ::testing::TestParamInfo<SteadyCase>& param) { return param.param.name; });

TEST(ClosedLoop, CameraSlowerThanControlStaysTracking) {
  // Camera at 10 Hz, control at 30 Hz: two steps in three run on the prediction alone.
  // Gaps of 0.1 s must stay within miss_tolerance_s (raised to 0.15 s: the gap must
  // exceed the camera period), so no coasting and no spurious re-acquisitions.
  control::ControllerConfig cfg;
  cfg.miss_tolerance_s = 0.15;
  FollowerController ctl(cfg, 0.15);
  OracleSource oracle(camera_like_oracle());
  HarnessConfig h;
  h.camera_every = 3;
  h.leader_start = {1.3, 0.2, 0.0};
  h.leader_twist = [](double t) { return lfsim::Twist2{0.3, 0.3 * std::sin(0.3 * t)}; };
  const std::vector<Record> rec = testing::run_loop(h, ctl, oracle);
  EXPECT_EQ(count_state(rec, FollowState::kTracking), static_cast<int>(rec.size()));
  EXPECT_EQ(rec.back().status.reacquisitions, 0);
  const Steady s = steady_state(rec, cfg, 20.0);
  EXPECT_LT(s.rms_range_err, 0.02);
  EXPECT_LT(degrees(s.rms_bearing_err), 3.0);
  expect_within_limits(rec, cfg, h.control_dt);
  RecordProperty("rms_range_err_mm", std::to_string(s.rms_range_err * 1e3));
}

TEST(ClosedLoop, StopAndGoLeaderCausesNoCollision) {
  // The leader drives 0.4 m/s for 3 s, stops dead for 2 s, repeatedly. The follower
  // must never close in below kMinRangeM (the stop range, 0.3 m, plus margin).
  constexpr double kMinRangeM = 0.4;
  const control::ControllerConfig cfg;
  FollowerController ctl(cfg, 0.15);
  OracleSource oracle(camera_like_oracle());
  HarnessConfig h;
  h.leader_twist = [](double t) {
    return std::fmod(t, 5.0) < 3.0 ? lfsim::Twist2{0.4, 0.0} : lfsim::Twist2{0.0, 0.0};
  };
  const std::vector<Record> rec = testing::run_loop(h, ctl, oracle);
  const double closest = min_range(rec);
  EXPECT_GT(closest, kMinRangeM);
  // Each stop settles back to the desired range.
  for (const double t_end_of_stop : {9.9, 14.9, 19.9, 24.9, 29.9}) {
    const auto it =
        std::find_if(rec.begin(), rec.end(), [&](const Record& r) { return r.t >= t_end_of_stop; });
    ASSERT_NE(it, rec.end());
    EXPECT_NEAR(it->range, cfg.desired_range_m, 0.03) << "t = " << it->t;
  }
  expect_within_limits(rec, cfg, h.control_dt);
  RecordProperty("min_range_mm", std::to_string(closest * 1e3));
}

TEST(ClosedLoop, LostLeaderCoastsThenSearchesTowardTheLastSeenSideAndReacquires) {
  for (const int side : {-1, +1}) {
    SCOPED_TRACE(side < 0 ? "leader turns right" : "leader turns left");
    const control::ControllerConfig cfg;
    FollowerController ctl(cfg, 0.15);
    OracleSource oracle(camera_like_oracle());
    HarnessConfig h;
    constexpr double kHideS = 9.2, kShowS = 10.8;
    // Straight, then a turn to `side` during which the view is cut: the leader leaves
    // the predicted straight-ahead path toward `side`.
    h.leader_twist = [side](double t) {
      if (t < 8.0) return lfsim::Twist2{0.3, 0.0};
      if (t < 11.0) return lfsim::Twist2{0.3, side * 0.8};
      return lfsim::Twist2{0.3, 0.0};
    };
    h.occluded = [&](double t) { return t >= kHideS && t < kShowS; };
    const std::vector<Record> rec = testing::run_loop(h, ctl, oracle);
    expect_within_limits(rec, cfg, h.control_dt);

    // The last measurement comes just before the cut.
    const auto last_seen = std::find_if(
        rec.rbegin(), rec.rend(), [&](const Record& r) { return r.t < kHideS && r.measured; });
    ASSERT_NE(last_seen, rec.rend());

    // Tracking through the miss tolerance, then coasting until coast_s, then searching.
    const double t_last = last_seen->t;
    for (const Record& r : rec) {
      if (r.t <= t_last || r.t >= kShowS) continue;
      SCOPED_TRACE("t = " + std::to_string(r.t));
      const double lost = r.t - t_last;
      const double dt_tol = 1e-9;
      if (lost <= cfg.miss_tolerance_s + dt_tol) {
        EXPECT_EQ(r.state, FollowState::kTracking);
      } else if (lost <= cfg.coast_s + dt_tol) {
        EXPECT_EQ(r.state, FollowState::kCoasting);
      } else {
        EXPECT_EQ(r.state, FollowState::kSearching);
        EXPECT_EQ(r.status.search_direction, side);
        EXPECT_GE(side * r.cmd.omega, 0.0);  // never turns away from the last-seen side
        EXPECT_GE(r.cmd.v, 0.0);
      }
      EXPECT_NEAR(r.status.time_lost_s, lost, 1e-9);
    }
    // After the ramp (v from ~0.3 m/s at max_accel, omega at max_angular_accel: under
    // 0.25 s) the search is a pure turn.
    const auto search_start = std::find_if(
        rec.begin(), rec.end(), [](const Record& r) { return r.state == FollowState::kSearching; });
    ASSERT_NE(search_start, rec.end());
    const auto searching_late = std::find_if(
        search_start, rec.end(), [&](const Record& r) { return r.t >= search_start->t + 0.25; });
    ASSERT_NE(searching_late, rec.end());
    ASSERT_EQ(searching_late->state, FollowState::kSearching);
    EXPECT_NEAR(searching_late->cmd.omega, side * cfg.search_omega, 1e-12);
    EXPECT_NEAR(searching_late->cmd.v, 0.0, 1e-12);

    // Re-acquired once, the track restarted from the new measurement.
    const auto reacq = std::find_if(rec.begin(), rec.end(), [&](const Record& r) {
      return r.t >= kShowS && r.state == FollowState::kTracking;
    });
    ASSERT_NE(reacq, rec.end());
    const auto before = std::prev(reacq);
    EXPECT_EQ(before->state, FollowState::kSearching);
    EXPECT_EQ(reacq->status.reacquisitions, 1);
    EXPECT_DOUBLE_EQ(reacq->status.time_lost_s, 0.0);
    EXPECT_EQ(reacq->v_est, Eigen::Vector2d::Zero());
    EXPECT_DOUBLE_EQ(reacq->vel_var, 2.0 * cfg.init_velocity_std * cfg.init_velocity_std);
    EXPECT_LT(reacq->t, kShowS + 0.1);  // the search has the leader in view when it reappears
    EXPECT_EQ(rec.back().status.reacquisitions, 1);
    EXPECT_FALSE(rec.back().status.leader_lost);
    EXPECT_GT(rec.back().status.max_time_lost_s, kShowS - kHideS - 1e-9);
    // And following again by the end.
    EXPECT_NEAR(rec.back().range, cfg.desired_range_m, 0.05);
    RecordProperty(side < 0 ? "reacquired_right_s" : "reacquired_left_s", std::to_string(reacq->t));
  }
}

// With the camera's field of view known, a leader whose identifier vanished well inside
// the view is taken to have turned away on the spot: its back, and the identifier on it,
// swings against the turn, so the search goes against the swing (docs/control.md).
TEST(ClosedLoop, TurnedAwayInsideTheViewIsSearchedTowardTheTurn) {
  for (const int side : {-1, +1}) {
    SCOPED_TRACE(side < 0 ? "leader turns right" : "leader turns left");
    const control::ControllerConfig cfg;
    FollowerController ctl(cfg, 0.15);
    ctl.set_field_of_view(radians(30.0));
    OracleSource oracle(camera_like_oracle());
    HarnessConfig h;
    h.duration_s = 20.0;
    // A quarter turn on the spot at 8 s, 0.5 m off to that side, a quarter turn back:
    // the identifier is edge-on (hidden) from half-way through the first turn until
    // the leader faces away again.
    h.leader_twist = [side](double t) {
      if (t < 8.0) return lfsim::Twist2{0.3, 0.0};
      if (t < 8.6) return lfsim::Twist2{0.0, side * 2.618};
      if (t < 9.6) return lfsim::Twist2{0.5, 0.0};
      if (t < 10.2) return lfsim::Twist2{0.0, -side * 2.618};
      return lfsim::Twist2{0.0, 0.0};
    };
    h.occluded = [](double t) { return t >= 8.3 && t < 10.2; };
    const std::vector<Record> rec = testing::run_loop(h, ctl, oracle);
    expect_within_limits(rec, cfg, h.control_dt);
    int searching = 0;
    for (const Record& r : rec) {
      if (r.state != FollowState::kSearching) continue;
      ++searching;
      EXPECT_EQ(r.status.search_direction, side) << "t = " << r.t;
    }
    EXPECT_GT(searching, 15);  // it did search (at least half a second)
    EXPECT_EQ(rec.back().status.reacquisitions, 1);
    EXPECT_EQ(rec.back().state, FollowState::kTracking);
    EXPECT_LT(rec.back().status.max_time_lost_s, 4.5);
    EXPECT_NEAR(rec.back().range, cfg.desired_range_m, 0.05);
  }
}

// The same guess is wrong for a leader hidden while it drives a curve (the identifier
// swings toward the turn): the first sweep goes the wrong way; after search_sweep_deg
// the search turns back and finds it.
TEST(ClosedLoop, WrongFirstGuessTurnsBackAfterTheSweep) {
  const control::ControllerConfig cfg;
  FollowerController ctl(cfg, 0.15);
  ctl.set_field_of_view(radians(30.0));
  OracleSource oracle(camera_like_oracle());
  HarnessConfig h;
  h.duration_s = 25.0;
  h.leader_twist = [](double t) {
    if (t < 8.0) return lfsim::Twist2{0.3, 0.0};
    if (t < 11.0) return lfsim::Twist2{0.3, -0.8};  // a right turn, hidden half-way
    if (t < 12.0) return lfsim::Twist2{0.3, 0.0};
    return lfsim::Twist2{0.0, 0.0};
  };
  h.occluded = [](double t) { return t >= 9.2 && t < 10.8; };
  const std::vector<Record> rec = testing::run_loop(h, ctl, oracle);
  expect_within_limits(rec, cfg, h.control_dt);
  std::vector<int> directions;
  double turned = 0.0;
  for (std::size_t i = 1; i < rec.size(); ++i) {
    const Record& r = rec[i];
    if (r.state != FollowState::kSearching) continue;
    if (directions.empty() || directions.back() != r.status.search_direction)
      directions.push_back(r.status.search_direction);
    if (directions.size() == 1) turned += r.cmd.omega * h.control_dt;
  }
  ASSERT_EQ(directions.size(), 2u) << "one sweep each way; first " << directions.at(0) << ", turned " << turned;
  EXPECT_EQ(directions[0], +1);  // against the right swing: wrong here
  EXPECT_NEAR(std::abs(turned), radians(cfg.search_sweep_deg), 0.1);
  EXPECT_EQ(rec.back().status.reacquisitions, 1);
  EXPECT_EQ(rec.back().state, FollowState::kTracking);
  EXPECT_NEAR(rec.back().range, cfg.desired_range_m, 0.05);
}

TEST(ClosedLoop, LeaderThatStopsUnseenIsNotRunInto) {
  // The leader drives 0.5 m/s and stops dead the moment the view is cut. Coasting on
  // the prediction drives on as if it had not; the worst-case range (the leader stopped
  // where last seen) with braking distance must halt the follower outside the stop
  // range. Tolerance: the 50 ms motor lag at 0.5 m/s carries it 2.5 cm further, and
  // one 33 ms control step at up to 0.5 m/s another 1.7 cm.
  constexpr double kLagAndStepM = 0.045;
  const control::ControllerConfig cfg;
  FollowerController ctl(cfg, 0.15);
  OracleSource oracle(camera_like_oracle());
  HarnessConfig h;
  h.duration_s = 14.0;
  constexpr double kStopS = 8.0;
  h.leader_twist = [](double t) {
    return t < kStopS ? lfsim::Twist2{0.5, 0.0} : lfsim::Twist2{0.0, 0.0};
  };
  h.occluded = [](double t) { return t >= kStopS; };
  const std::vector<Record> rec = testing::run_loop(h, ctl, oracle);
  expect_within_limits(rec, cfg, h.control_dt);
  const double closest = min_range(rec);
  EXPECT_GT(closest, cfg.stop_range_m - kLagAndStepM);
  EXPECT_EQ(rec.back().state, FollowState::kSearching);
  RecordProperty("min_range_mm", std::to_string(closest * 1e3));
}

TEST(ClosedLoop, LeaderHiddenForGoodIsReportedLostAfterLostAfterS) {
  const control::ControllerConfig cfg;
  FollowerController ctl(cfg, 0.15);
  OracleSource oracle(camera_like_oracle());
  HarnessConfig h;
  h.duration_s = 15.0;
  constexpr double kHideS = 5.0;
  h.occluded = [](double t) { return t >= kHideS; };
  const std::vector<Record> rec = testing::run_loop(h, ctl, oracle);
  for (const Record& r : rec) {
    const double lost = r.status.time_lost_s;
    EXPECT_EQ(r.status.leader_lost, lost > cfg.lost_after_s) << "t = " << r.t;
  }
  EXPECT_TRUE(rec.back().status.leader_lost);
  EXPECT_EQ(rec.back().state, FollowState::kSearching);
  EXPECT_EQ(rec.back().status.reacquisitions, 0);
}

TEST(ClosedLoop, SameSeedSameBytes) {
  // Repeated runs agree exactly; the stored hash pins the behaviour across changes
  // (values are rounded to 1e-9 before hashing, see hash_records).
  const control::ControllerConfig cfg;
  HarnessConfig h;
  h.duration_s = 10.0;
  h.leader_twist = [](double t) { return lfsim::Twist2{0.3, 0.4 * std::sin(0.5 * t)}; };
  auto run = [&] {
    FollowerController ctl(cfg, 0.15);
    OracleSource oracle(camera_like_oracle());
    return testing::run_loop(h, ctl, oracle);
  };
  // Update kStoredHash only for an intended change of behaviour, and say so.
  constexpr std::uint64_t kStoredHash = 7897420409649480237ull;
  const std::vector<Record> rec = run();
  const std::uint64_t a = testing::hash_records(rec);
  EXPECT_EQ(a, testing::hash_records(run()));
  EXPECT_EQ(a, kStoredHash);
  // The hashed run, checked without the hash: every command within the controller's
  // limits, and the leader tracked throughout (it never leaves the oracle's view).
  expect_within_limits(rec, cfg, h.control_dt);
  EXPECT_EQ(count_state(rec, FollowState::kTracking), static_cast<int>(rec.size()));
  RecordProperty("hash", std::to_string(a));
}

}  // namespace
}  // namespace lfsim::control
