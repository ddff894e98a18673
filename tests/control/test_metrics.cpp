#include "lfsim/control/metrics.hpp"
#include "lfsim/core/angles.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>

namespace lfsim::control {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPeriod = 0.1;  // s, a 10 Hz camera keeps the arithmetic readable

// A frame with the leader straight ahead at `range` and a detection `err_px` to the right.
FrameRecord frame(int i, bool found, double range = 0.6, double err_px = 0.0) {
  FrameRecord f;
  f.t = i * kPeriod;
  f.visible = true;
  f.true_u = 320.0, f.true_v = 240.0;
  f.found = found;
  f.det_u = found ? 320.0 + err_px : kNaN;
  f.det_v = found ? 240.0 : kNaN;
  f.true_x = 0.0, f.true_y = range;
  f.measured = found;
  f.meas_x = found ? 0.0 : kNaN;
  f.meas_y = found ? range + 0.01 : kNaN;  // 1 cm range error on every measurement
  return f;
}

MetricsOptions options() {
  MetricsOptions o;
  o.frame_period_s = kPeriod;
  o.settle_s = 0.0;
  o.reacquire_min_s = 0.3;
  o.lost_after_s = 0.5;
  return o;
}

TEST(Metrics, BearingConventions) {
  EXPECT_NEAR(bearing_of({-1.0, 1.0}), kPi / 4, 1e-12);  // X < 0 is left: positive bearing
  EXPECT_NEAR(bearing_of({1.0, 1.0}), -kPi / 4, 1e-12);
}

TEST(Metrics, ErrorsDetectionRateAndLosses) {
  std::vector<FrameRecord> frames;
  for (int i = 0; i < 10; ++i) frames.push_back(frame(i, true, 0.7, 1.0));
  for (int i = 10; i < 15; ++i) frames.push_back(frame(i, false, 0.7));  // 0.5 s loss
  for (int i = 15; i < 20; ++i) frames.push_back(frame(i, true, 0.7, 3.0));
  const Metrics m = compute_metrics(frames, options(), 0.5, 2);
  EXPECT_EQ(m.frames, 20);
  EXPECT_NEAR(m.sim_seconds, 2.0, 1e-12);
  EXPECT_NEAR(m.realtime_factor, 4.0, 1e-12);
  EXPECT_NEAR(m.detection_rate, 15.0 / 20.0, 1e-12);
  EXPECT_NEAR(m.centre_error_px_median, 1.0, 1e-12);  // 10 errors of 1 px, 5 of 3 px
  EXPECT_NEAR(m.position_error_m_rmse, 0.01, 1e-9);
  EXPECT_NEAR(m.range_error_m_rmse, 0.01, 1e-9);
  EXPECT_NEAR(m.bearing_error_deg_rmse, 0.0, 1e-9);
  EXPECT_NEAR(m.follow_range_error_m_rmse, 0.1, 1e-9);
  EXPECT_NEAR(m.max_lost_seconds, 0.5, 1e-9);
  EXPECT_EQ(m.reacquisitions, 1);
  EXPECT_EQ(m.collisions, 2);
  EXPECT_FALSE(m.leader_lost);
}

TEST(Metrics, ShortDropoutIsNotAReacquisitionAndFirstSightIsNot) {
  std::vector<FrameRecord> frames;
  for (int i = 0; i < 5; ++i) frames.push_back(frame(i, false));  // not yet seen
  for (int i = 5; i < 10; ++i) frames.push_back(frame(i, true));
  frames.push_back(frame(10, false));  // 0.1 s dropout
  for (int i = 11; i < 15; ++i) frames.push_back(frame(i, true));
  const Metrics m = compute_metrics(frames, options(), 1.0, 0);
  EXPECT_EQ(m.reacquisitions, 0);
  EXPECT_NEAR(m.max_lost_seconds, 0.5, 1e-9);
}

TEST(Metrics, LeaderLostWhenTheRunEndsUnseen) {
  std::vector<FrameRecord> frames;
  for (int i = 0; i < 5; ++i) frames.push_back(frame(i, true));
  for (int i = 5; i < 12; ++i) frames.push_back(frame(i, false));  // 0.7 s > 0.5 s
  EXPECT_TRUE(compute_metrics(frames, options(), 1.0, 0).leader_lost);
  frames.resize(9);  // 0.4 s unseen at the end
  EXPECT_FALSE(compute_metrics(frames, options(), 1.0, 0).leader_lost);
}

TEST(Metrics, FalseDetectionsAndJsonHasEveryKey) {
  std::vector<FrameRecord> frames{frame(0, true)};
  frames[0].visible = false;
  frames[0].true_u = frames[0].true_v = kNaN;
  const Metrics m = compute_metrics(frames, options(), 0.0, 0);
  EXPECT_EQ(m.false_detections, 1);
  EXPECT_EQ(m.detection_rate, 0.0);
  const nlohmann::json j = to_json(m);
  for (const char* key : {"frames", "sim_seconds", "wall_seconds", "realtime_factor", "detection_rate",
                          "centre_error_px_median", "position_error_m_rmse", "range_error_m_rmse",
                          "bearing_error_deg_rmse", "follow_range_error_m_rmse", "max_lost_seconds",
                          "reacquisitions", "collisions", "leader_lost"}) {
    SCOPED_TRACE(key);
    EXPECT_TRUE(j.contains(key));
  }
}

}  // namespace
}  // namespace lfsim::control
