#include "lfsim/control/controller.hpp"
#include "lfsim/core/angles.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace lfsim::control {
namespace {


// The control law's matrix has determinant (Y + d): it is singular with the leader
// abeam the pivot. Closer than this to that line the law rotates in place instead.
constexpr double kMinAheadOfPivotM = 0.05;

// Below this bearing rate (rad/s) the identifier is taken as not swinging: the filter's
// velocity noise on a still leader at 0.6 m is a few hundredths of a rad/s.
constexpr double kMinSwingRadPerS = 0.1;
// An identifier that leaves the view across its edge is lost within a few frames of
// reaching it: extrapolated this far (s) from the last update, it is beyond the edge.
constexpr double kExitHorizonS = 0.25;

}  // namespace

const char* to_string(FollowState state) {
  switch (state) {
    case FollowState::kWaiting:
      return "waiting";
    case FollowState::kTracking:
      return "tracking";
    case FollowState::kCoasting:
      return "coasting";
    case FollowState::kSearching:
      return "searching";
  }
  return "?";
}

void validate(const ControllerConfig& c) { core::check_section(controller_table(), c, "controller"); }

TrackerConfig tracker_config(const ControllerConfig& c, double pivot_to_front_m) {
  TrackerConfig t;
  t.sigma_a = c.sigma_a;
  t.pivot_to_front_m = pivot_to_front_m;
  t.odom_sigma_v = c.odom_sigma_v;
  t.odom_sigma_omega = c.odom_sigma_omega;
  t.init_velocity_std = c.init_velocity_std;
  t.gate_probability = c.gate_probability;
  t.max_gate_rejections = c.max_gate_rejections;
  return t;
}

FollowerController::FollowerController(const ControllerConfig& config, double pivot_to_front_m)
    : config_((validate(config), config)),
      pivot_to_front_m_(pivot_to_front_m),
      tracker_(tracker_config(config, pivot_to_front_m)) {}


void FollowerController::reset() {
  tracker_ = RelativeTracker(tracker_config(config_, pivot_to_front_m_));
  status_ = FollowStatus{};
  started_ = false;
  t_prev_ = 0.0;
  last_seen_bearing_ = 0.0;
  last_seen_swing_ = 0.0;
  last_seen_p_.setZero();
  last_seen_v_.setZero();
  last_seen_static_.setZero();
  search_turned_ = 0.0;
  search_reversed_ = false;
}

ControllerStatus FollowerController::status() const {
  return {to_string(status_.state), tracker_.position()};
}

void FollowerController::set_field_of_view(double half_fov_rad) {
  if (!std::isfinite(half_fov_rad) || half_fov_rad < 0.0 || half_fov_rad >= kPi) {
    throw std::invalid_argument("FollowerController::set_field_of_view: " + std::to_string(half_fov_rad) +
                                " rad (allowed 0 <= half angle < pi)");
  }
  half_fov_rad_ = half_fov_rad;
}

// The side to search (+1 left, -1 right). Extrapolated over kExitHorizonS from the last
// accepted update, a leader that was leaving the view is beyond its edge: search that
// way. One that vanished well inside the view turned its identifier away (or something
// hid it); a leader turning on the spot swings its back, and the identifier on it,
// against the turn, so search against the last swing. Without a field of view, or
// with no swing, the side of the extrapolated position; straight ahead counts as left.
int FollowerController::search_side() const {
  const auto side = [](double x) { return x < 0.0 ? -1 : 1; };
  if (half_fov_rad_ <= 0.0) return side(last_seen_bearing_);
  const double exit_bearing = bearing_of(last_seen_p_ + kExitHorizonS * last_seen_v_);
  if (std::abs(exit_bearing) >= half_fov_rad_) return side(exit_bearing);
  if (std::abs(last_seen_swing_) > kMinSwingRadPerS) return -side(last_seen_swing_);
  return side(last_seen_bearing_);
}

// Separation-bearing feedback linearisation (Desai, Ostrowski and Kumar, "Modeling and
// control of formations of nonholonomic mobile robots", IEEE T-RA 2001, adapted to F).
// With the leader at p = (X, Y), range r, bearing b = atan2(-X, Y), moving over the
// ground at V, and the follower's pivot d behind F's origin:
//   r' = (p.V + omega d X - v Y) / r
//   b' = (pperp.V - v X) / r^2 - omega (r^2 + d Y) / r^2,   pperp = (-Y, X).
// Setting r' = -k_range e_r and b' = -k_bearing e_b gives two linear equations in
// (v, omega); with both rows scaled by r the matrix's determinant is Y + d.
lfsim::Twist2 FollowerController::control_law(const Eigen::Vector2d& p,
                                            const Eigen::Vector2d& V_in) const {
  const double X = p.x(), Y = p.y();
  const double r = p.norm();
  const double d = pivot_to_front_m_;
  const double e_r = r - config_.desired_range_m;
  const double e_b = lfsim::wrap_angle(bearing_of(p) - radians(config_.desired_bearing_deg));
  if (r < 1e-6 || Y + d < kMinAheadOfPivotM) {
    // Beside or behind the pivot: no forward motion helps; turn toward it.
    return {0.0, config_.k_bearing * e_b};
  }
  const Eigen::Vector2d V = config_.feedforward * V_in;
  const double rdot = -config_.k_range * e_r;
  const double bdot = -config_.k_bearing * e_b;
  // Rows scaled by r: [-Y, dX; -X, -(r^2 + dY)] / r * (v, omega) = (a, b).
  const double a = rdot - p.dot(V) / r;
  const double b = r * bdot - (-Y * V.x() + X * V.y()) / r;
  const double den = r * (Y + d);
  lfsim::Twist2 out;
  out.v = (-(r * r + d * Y) * a - d * X * b) / den;
  out.omega = (X * a - Y * b) / den;
  return out;
}

lfsim::Twist2 FollowerController::limit(lfsim::Twist2 target, double dt, bool allow_reverse) const {
  // Scale v and omega together so that saturation keeps the path's curvature.
  const double s = std::max(
      {1.0, std::abs(target.v) / config_.max_v, std::abs(target.omega) / config_.max_omega});
  target.v /= s;
  target.omega /= s;
  target.v = std::max(target.v, allow_reverse ? -config_.max_reverse_v : 0.0);
  const lfsim::Twist2& prev = status_.command;
  const double dv = config_.max_accel * dt;
  const double dw = config_.max_angular_accel * dt;
  target.v = std::clamp(target.v, prev.v - dv, prev.v + dv);
  target.omega = std::clamp(target.omega, prev.omega - dw, prev.omega + dw);
  return target;
}

lfsim::Twist2 FollowerController::step(double t, const std::optional<RelativeMeasurement>& meas,
                                     const lfsim::Twist2& odometry) {
  if (!std::isfinite(t)) throw std::invalid_argument("FollowerController::step: t is not finite");
  double dt = 1.0 / config_.rate_hz;
  if (started_) {
    if (t < t_prev_) {
      throw std::invalid_argument("FollowerController::step: time goes backwards (t = " +
                                  std::to_string(t) + " s < " + std::to_string(t_prev_) + " s)");
    }
    dt = t - t_prev_;
  } else {
    // Rate limits start from what the follower is doing now, within the limits.
    status_.command = {std::clamp(odometry.v, -config_.max_reverse_v, config_.max_v),
                       std::clamp(odometry.omega, -config_.max_omega, config_.max_omega)};
  }
  started_ = true;
  t_prev_ = t;

  const FollowState before = status_.state;
  tracker_.predict(t, odometry);
  if (tracker_.initialized() && dt > 0.0) {
    // Where the leader would be had it stopped dead when last seen: moved by the ego-motion only.
    Vector4d x;
    x << last_seen_static_, 0.0, 0.0;
    last_seen_static_ = predict_state(x, odometry, dt, pivot_to_front_m_).head<2>();
  }
  bool fresh = false;
  if (meas) {
    if (before == FollowState::kSearching) {
      // The prediction is stale after a search: restart the track on what is seen now.
      tracker_.initialize(t, meas->p_follower, meas->covariance);
      fresh = true;
    } else {
      const UpdateResult u = tracker_.update(meas->p_follower, meas->covariance);
      fresh = u.outcome != UpdateOutcome::kRejected;
    }
    if (fresh) {
      last_seen_static_ = tracker_.position();
      // Where the leader was heading when last seen: the filter's position extrapolated
      // over coast_s with its velocity, in that moment's frame. The bearing alone misleads
      // in turns: the identifier on the leader's back first swings the other way.
      const Eigen::Vector2d p = tracker_.position(), V = tracker_.velocity();
      last_seen_p_ = p;
      last_seen_v_ = V;
      last_seen_bearing_ = bearing_of(p + config_.coast_s * V);
      // d/dt atan2(-X, Y) = (X Y' - Y X') / r^2
      last_seen_swing_ = (p.x() * V.y() - p.y() * V.x()) / std::max(p.squaredNorm(), 1e-6);
    }
  }

  FollowState state = before;
  if (!tracker_.initialized()) {
    state = FollowState::kWaiting;
  } else {
    const double lost = tracker_.time_since_update();
    if (fresh || lost <= config_.miss_tolerance_s) {
      state = FollowState::kTracking;
    } else if (lost <= config_.coast_s && before != FollowState::kSearching) {
      state = FollowState::kCoasting;
    } else {
      if (before != FollowState::kSearching) {
        status_.search_direction = search_side();
        search_turned_ = 0.0;
        search_reversed_ = false;
      } else if (!search_reversed_) {
        // The side was a guess (search_side): after search_sweep_deg in vain, the other way.
        search_turned_ += odometry.omega * dt;
        if (status_.search_direction * search_turned_ >= radians(config_.search_sweep_deg)) {
          status_.search_direction = -status_.search_direction;
          search_reversed_ = true;
        }
      }
      state = FollowState::kSearching;
    }
  }
  if (state == FollowState::kTracking &&
      (before == FollowState::kCoasting || before == FollowState::kSearching)) {
    ++status_.reacquisitions;
  }

  lfsim::Twist2 target{0.0, 0.0};
  bool allow_reverse = false;
  switch (state) {
    case FollowState::kWaiting:
      break;
    case FollowState::kTracking:
    case FollowState::kCoasting: {
      target = control_law(tracker_.position(), tracker_.velocity());
      // Reverse only on a fresh view of the leader: the camera cannot see behind.
      allow_reverse = state == FollowState::kTracking;
      // Blind, assume the worst: a leader that stopped when last seen (the prediction
      // assumes it drove on) must not be approached inside the stop range either.
      const double range = state == FollowState::kTracking
                               ? tracker_.position().norm()
                               : std::min(tracker_.position().norm(), last_seen_static_.norm());
      // Braking takes v^2 / (2 max_accel): stop early enough to end outside the range.
      const double v_now = std::max(status_.command.v, 0.0);
      const double braking = v_now * v_now / (2.0 * config_.max_accel);
      if (range - braking < config_.stop_range_m) target.v = std::min(target.v, 0.0);
      break;
    }
    case FollowState::kSearching:
      target.omega = status_.search_direction * config_.search_omega;
      break;
  }
  const lfsim::Twist2 cmd = limit(target, dt, allow_reverse);

  status_.state = state;
  status_.command = cmd;
  if (tracker_.initialized()) {
    status_.time_lost_s = tracker_.time_since_update();
    status_.max_time_lost_s = std::max(status_.max_time_lost_s, status_.time_lost_s);
    status_.range_m = tracker_.position().norm();
    status_.bearing_rad = bearing_of(tracker_.position());
  }
  status_.leader_lost = status_.time_lost_s > config_.lost_after_s;
  return cmd;
}

}  // namespace lfsim::control
