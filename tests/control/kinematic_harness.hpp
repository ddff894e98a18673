// A kinematic closed loop for the control tests: a unicycle leader driven by a twist
// profile, a unicycle follower with a first-order motor lag driven by the controller,
// the oracle as the measurement source. No physics engine, no renderer.
#pragma once

#include "lfsim/control/controller.hpp"
#include "lfsim/control/measurement.hpp"
#include "lfsim/core/frames.hpp"
#include "lfsim/test/hash.hpp"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <optional>
#include <vector>

namespace lfsim::control::testing {

// Exact pose update of a unicycle with constant twist over dt.
inline lfsim::Pose2 drive(const lfsim::Pose2& p, const lfsim::Twist2& u, double dt) {
  const double phi = u.omega * dt;
  lfsim::Pose2 out = p;
  if (std::abs(phi) < 1e-9) {
    out.x += u.v * dt * std::cos(p.theta + 0.5 * phi);
    out.y += u.v * dt * std::sin(p.theta + 0.5 * phi);
  } else {
    const double r = u.v / u.omega;
    out.x += r * (std::sin(p.theta + phi) - std::sin(p.theta));
    out.y -= r * (std::cos(p.theta + phi) - std::cos(p.theta));
  }
  out.theta = lfsim::wrap_angle(p.theta + phi);
  return out;
}

struct HarnessConfig {
  double duration_s = 30.0;        // s
  double control_dt = 1.0 / 30.0;  // s, control and camera period
  int camera_every = 1;            // a camera frame every this many control steps
  int substeps = 8;                // kinematic substeps per control period
  double motor_tau_s = 0.05;       // s, first-order lag from command to twist
  double length_m = 0.30;          // m, both robots' footprint length
  lfsim::Pose2 leader_start{0.9, 0.0, 0.0};
  lfsim::Pose2 follower_start{0.0, 0.0, 0.0};
  std::function<lfsim::Twist2(double)> leader_twist = [](double) { return lfsim::Twist2{0.3, 0.0}; };
  std::function<bool(double)> occluded = [](double) { return false; };
};

struct Record {
  double t = 0.0;
  Eigen::Vector2d p_true = Eigen::Vector2d::Zero();  // identifier in F
  double range = 0.0, bearing = 0.0;                 // m, rad (true)
  lfsim::Twist2 cmd;
  FollowState state = FollowState::kWaiting;
  bool measured = false;
  FollowStatus status;
  Eigen::Vector2d v_est = Eigen::Vector2d::Zero();  // filter velocity after the step
  double vel_var = 0.0;                             // trace of its velocity covariance
};

// The identifier centre: the middle of the leader's rear edge.
inline Eigen::Vector2d identifier_world(const lfsim::Pose2& leader, double length_m) {
  return {leader.x - 0.5 * length_m * std::cos(leader.theta),
          leader.y - 0.5 * length_m * std::sin(leader.theta)};
}

inline std::vector<Record> run_loop(const HarnessConfig& h, FollowerController& controller,
                                    MeasurementSource& source) {
  std::vector<Record> out;
  lfsim::Pose2 leader = h.leader_start, follower = h.follower_start;
  lfsim::Twist2 actual{0.0, 0.0};  // follower's current twist (after the motor lag)
  lfsim::Twist2 odometry{0.0, 0.0};
  lfsim::Twist2 cmd{0.0, 0.0};
  const double front = 0.5 * h.length_m;
  const int steps = static_cast<int>(std::lround(h.duration_s / h.control_dt));
  for (int k = 0; k <= steps; ++k) {
    const double t = k * h.control_dt;
    CameraFrame frame;
    frame.t = t;
    frame.truth.leader = leader;
    frame.truth.follower = follower;
    const Eigen::Vector2d p_true =
        lfsim::world_to_follower(follower, front, identifier_world(leader, h.length_m));
    frame.truth.identifier_follower = {p_true.x(), p_true.y(), 0.0};
    frame.identifier_visible = !h.occluded(t);
    std::optional<RelativeMeasurement> m;
    if (k % h.camera_every == 0) m = source.measure(frame);
    cmd = controller.step(t, m, odometry);

    Record r;
    r.t = t;
    r.p_true = p_true;
    r.range = r.p_true.norm();
    r.bearing = bearing_of(r.p_true);
    r.cmd = cmd;
    r.state = controller.follow_status().state;
    r.measured = m.has_value();
    r.status = controller.follow_status();
    r.v_est = controller.tracker().velocity();
    r.vel_var = controller.tracker().covariance().block<2, 2>(2, 2).trace();
    out.push_back(r);

    // Advance both robots to the next control step; odometry is the follower's mean
    // twist over the interval, as wheel encoders would report it.
    const double h_dt = h.control_dt / h.substeps;
    const double alpha = h.motor_tau_s > 0.0 ? 1.0 - std::exp(-h_dt / h.motor_tau_s) : 1.0;
    odometry = {0.0, 0.0};
    for (int s = 0; s < h.substeps; ++s) {
      const double ts = t + s * h_dt;
      leader = drive(leader, h.leader_twist(ts), h_dt);
      actual.v += alpha * (cmd.v - actual.v);
      actual.omega += alpha * (cmd.omega - actual.omega);
      follower = drive(follower, actual, h_dt);
      odometry.v += actual.v / h.substeps;
      odometry.omega += actual.omega / h.substeps;
    }
  }
  return out;
}

// FNV-1a over values rounded to 1e-9, so that a last-bit difference in a libm
// function does not flip the hash but any real change does.
inline std::uint64_t hash_records(const std::vector<Record>& records) {
  lfsim::test::Fnv1a hsh{lfsim::test::kFnvOffsetBasisShort};  // the stored hashes' basis
  auto mix = [&](double x) {
    const auto q = static_cast<std::int64_t>(std::llround(x * 1e9));
    hsh.add(&q, sizeof q);
  };
  for (const Record& r : records) {
    mix(r.p_true.x());
    mix(r.p_true.y());
    mix(r.cmd.v);
    mix(r.cmd.omega);
    mix(static_cast<double>(r.state));
  }
  return hsh.h;
}

}  // namespace lfsim::control::testing
