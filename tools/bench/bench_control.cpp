// Cost of the control stage per step: filter predict + update, and the whole follower
// controller step (filter, state machine, control law, limits). Compare with the
// camera period (33 ms at 30 Hz).
#include "lfsim/control/controller.hpp"
#include "lfsim/control/tracker.hpp"

#include <benchmark/benchmark.h>

#include <cmath>

namespace {

using lfsim::control::FollowerController;
using lfsim::control::RelativeMeasurement;
using lfsim::control::RelativeTracker;

// A leader circling slowly in front of the follower, so that every update is accepted.
Eigen::Vector2d leader_at(int k) {
  const double a = 0.01 * k;
  return {0.2 * std::sin(a), 0.7 + 0.1 * std::cos(a)};
}

void BM_Tracker_Step(benchmark::State& state) {
  RelativeTracker tracker;
  const Eigen::Matrix2d R = Eigen::Matrix2d::Identity() * 1e-4;
  int k = 0;
  for (auto _ : state) {
    tracker.predict(k / 30.0, {0.3, 0.1});
    benchmark::DoNotOptimize(tracker.update(leader_at(k), R));
    ++k;
  }
  state.counters["rejected"] = tracker.rejected();
}
BENCHMARK(BM_Tracker_Step);

void BM_Controller_Step(benchmark::State& state) {
  const lfsim::control::ControllerConfig cfg;
  FollowerController ctl(cfg, 0.15);
  RelativeMeasurement m;
  m.covariance = Eigen::Matrix2d::Identity() * 1e-4;
  int k = 0;
  for (auto _ : state) {
    m.t = k / 30.0;
    m.p_follower = leader_at(k);
    benchmark::DoNotOptimize(ctl.step(m.t, m, {0.3, 0.1}));
    ++k;
  }
}
BENCHMARK(BM_Controller_Step);

}  // namespace
