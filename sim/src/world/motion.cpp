// Leader (and scripted follower) motion sources.
#include "lfsim/sim/motion.hpp"
#include "lfsim/core/angles.hpp"

#include "lfsim/io/input_file.hpp"
#include <algorithm>
#include <charconv>
#include <cmath>
#include <fstream>
#include <random>
#include <stdexcept>

namespace lfsim::sim {
namespace {

class ConstantTwist final : public MotionSource {
 public:
  ConstantTwist(Twist2 tw, double delay) : tw_(tw), delay_(delay) {}
  Twist2 command(double t, const Pose2&, const Twist2&) override { return t < delay_ ? Twist2{} : tw_; }

 private:
  Twist2 tw_;
  double delay_;
};

// Two full circles of radius R, counter-clockwise then clockwise, at speed v: the
// robot passes its start pose, with its start heading, once per period 4 pi R / v.
class FigureEight final : public MotionSource {
 public:
  FigureEight(double v, double radius, double delay) : v_(v), r_(radius), delay_(delay) {}
  Twist2 command(double t, const Pose2&, const Twist2&) override {
    if (t < delay_ || v_ == 0.0) return {};
    const double lobe = 2.0 * kPi * r_ / std::abs(v_);
    const auto k = static_cast<long long>(std::floor((t - delay_) / lobe));
    return {v_, (k % 2 == 0 ? 1.0 : -1.0) * v_ / r_};
  }

 private:
  double v_, r_, delay_;
};

class StopAndGo final : public MotionSource {
 public:
  StopAndGo(Twist2 tw, double go, double stop, double delay) : tw_(tw), go_(go), stop_(stop), delay_(delay) {}
  Twist2 command(double t, const Pose2&, const Twist2&) override {
    if (t < delay_) return {};
    const double phase = std::fmod(t - delay_, go_ + stop_);
    return phase < go_ ? tw_ : Twist2{};
  }

 private:
  Twist2 tw_;
  double go_, stop_, delay_;
};

// Constant speed; the turn rate is a zero-order hold of N(0, std^2) targets drawn
// every change_every_s (clipped at 3 std) from a generator seeded with the scene seed.
// Within `margin` of the arena boundary the walk steers back towards the centre.
// The normal draws use std::mt19937_64 (whose output sequence the standard fixes)
// and an explicit Box-Muller transform, so they are the same on every platform.
class RandomWalk final : public MotionSource {
 public:
  RandomWalk(const MotionConfig& c, std::uint64_t seed, const WorldConfig& arena)
      : v_(c.v), std_(c.turn_rate_std), every_(c.change_every_s), delay_(c.start_delay_s), rng_(seed) {
    hx_ = 0.5 * arena.size[0];
    hy_ = 0.5 * arena.size[1];
    margin_ = std::min(1.0, 0.25 * std::min(arena.size[0], arena.size[1]));
  }
  Twist2 command(double t, const Pose2& pose, const Twist2&) override {
    if (t < delay_) return {};
    const auto k = static_cast<long long>(std::floor((t - delay_) / every_));
    while (drawn_ <= k) {
      target_ = std::clamp(std_ * normal(), -3.0 * std_, 3.0 * std_);
      ++drawn_;
    }
    const bool near_wall = std::abs(pose.x) > hx_ - margin_ || std::abs(pose.y) > hy_ - margin_;
    if (near_wall) {
      const double to_centre = std::atan2(-pose.y, -pose.x);
      const double err = wrap_angle(to_centre - pose.theta);
      if (std::abs(err) > 0.5 * kPi / 3.0) return {v_, std::clamp(3.0 * err, -2.0, 2.0)};
    }
    return {v_, target_};
  }

 private:
  double uniform() {  // in (0, 1)
    return (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53;
  }
  double normal() {
    const double u1 = uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
  }
  double v_, std_, every_, delay_;
  double hx_ = 0, hy_ = 0, margin_ = 0;
  std::mt19937_64 rng_;
  long long drawn_ = 0;
  double target_ = 0.0;
};

// Pure pursuit towards each waypoint in turn: curvature kappa = 2 sin(alpha) / L with
// alpha the bearing of the target and L = max(distance, lookahead); a waypoint within
// reach_m counts as reached. Without `loop` the robot slows into the last one and stops.
class Waypoints final : public MotionSource {
 public:
  explicit Waypoints(const MotionConfig& c)
      : wps_(c.waypoints), loop_(c.loop), look_(c.lookahead_m), reach_(c.reach_m), delay_(c.start_delay_s) {}
  Twist2 command(double t, const Pose2& pose, const Twist2&) override {
    if (t < delay_ || i_ >= wps_.size()) return {};
    double dx = wps_[i_].x - pose.x, dy = wps_[i_].y - pose.y;
    while (std::hypot(dx, dy) < reach_) {
      ++i_;
      if (i_ >= wps_.size()) {
        if (!loop_) return {};
        i_ = 0;
      }
      dx = wps_[i_].x - pose.x;
      dy = wps_[i_].y - pose.y;
    }
    const double dist = std::hypot(dx, dy);
    const double alpha = wrap_angle(std::atan2(dy, dx) - pose.theta);
    double v = wps_[i_].speed;
    if (!loop_ && i_ + 1 == wps_.size()) v = std::min(v, 0.05 + dist);
    // Turn on the spot towards a target behind the robot rather than loop round it.
    if (std::abs(alpha) > 0.5 * kPi) return {0.0, std::copysign(std::max(1.0, v / look_), alpha)};
    const double kappa = 2.0 * std::sin(alpha) / std::max(dist, look_);
    return {v, v * kappa};
  }

 private:
  std::vector<Waypoint> wps_;
  bool loop_;
  double look_, reach_, delay_;
  std::size_t i_ = 0;
};

// Replays t,v,omega samples: linear interpolation or zero-order hold between samples,
// zero before the first and after the last (the operator let go).
class OperatorReplay final : public MotionSource {
 public:
  OperatorReplay(std::vector<OperatorSample> s, bool hold, double delay)
      : s_(std::move(s)), hold_(hold), delay_(delay) {}
  Twist2 command(double t, const Pose2&, const Twist2&) override {
    t -= delay_;
    if (s_.empty() || t < s_.front().t || t > s_.back().t) return {};
    while (i_ + 1 < s_.size() && s_[i_ + 1].t <= t) ++i_;
    const OperatorSample& a = s_[i_];
    if (hold_ || i_ + 1 == s_.size()) return {a.v, a.omega};
    const OperatorSample& b = s_[i_ + 1];
    const double f = (t - a.t) / (b.t - a.t);
    return {a.v + f * (b.v - a.v), a.omega + f * (b.omega - a.omega)};
  }

 private:
  std::vector<OperatorSample> s_;
  bool hold_;
  double delay_;
  std::size_t i_ = 0;
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

bool parse_double(const std::string& text, double& out) {
  const std::string t = trim(text);
  if (t.empty()) return false;
  const auto res = std::from_chars(t.data(), t.data() + t.size(), out);
  return res.ec == std::errc() && res.ptr == t.data() + t.size() && std::isfinite(out);
}

}  // namespace

std::unique_ptr<MotionSource> make_motion_source(const MotionConfig& c, std::uint64_t seed,
                                                 const WorldConfig& arena) {
  const double d = c.start_delay_s;
  if (c.type == "none") return nullptr;
  if (c.type == "twist") return std::make_unique<ConstantTwist>(Twist2{c.v, c.omega}, d);
  if (c.type == "straight") return std::make_unique<ConstantTwist>(Twist2{c.v, 0.0}, d);
  if (c.type == "arc")
    return std::make_unique<ConstantTwist>(Twist2{c.v, c.omega != 0.0 ? c.omega : c.v / c.radius_m}, d);
  if (c.type == "figure-eight") return std::make_unique<FigureEight>(c.v, c.radius_m, d);
  if (c.type == "stop-and-go") return std::make_unique<StopAndGo>(Twist2{c.v, c.omega}, c.go_s, c.stop_s, d);
  if (c.type == "random-walk") return std::make_unique<RandomWalk>(c, seed, arena);
  if (c.type == "waypoints") return std::make_unique<Waypoints>(c);
  if (c.type == "operator")
    return std::make_unique<OperatorReplay>(c.operator_samples, c.operator_interp == "hold", d);
  throw std::invalid_argument("motion type '" + c.type + "' is unknown");
}

double figure_eight_period(const MotionConfig& c) { return 4.0 * kPi * c.radius_m / std::abs(c.v); }

std::vector<OperatorSample> load_operator_csv(const std::string& path) {
  // 64 MiB: over a million samples, hours of driving at 100 Hz.
  constexpr std::uint64_t kMaxOperatorFileBytes = 64ull << 20;
  return parse_operator_csv(read_input_file(path, kMaxOperatorFileBytes, "operator file"), path);
}

std::vector<OperatorSample> parse_operator_csv(const std::string& text, const std::string& path) {
  std::istringstream in(text);
  std::vector<OperatorSample> out;
  std::string line;
  int lineno = 0;
  bool header = false;
  while (std::getline(in, line)) {
    ++lineno;
    const std::string t = trim(line);
    if (t.empty() || t.front() == '#') continue;
    const std::string where = path + ":" + std::to_string(lineno) + ": ";
    std::vector<std::string> f;
    std::size_t start = 0;
    for (std::size_t p; (p = t.find(',', start)) != std::string::npos; start = p + 1) f.push_back(t.substr(start, p - start));
    f.push_back(t.substr(start));
    if (!header) {
      if (f.size() != 3 || trim(f[0]) != "t" || trim(f[1]) != "v" || trim(f[2]) != "omega")
        throw std::invalid_argument(where + "expected the header 't,v,omega', got '" + t + "'");
      header = true;
      continue;
    }
    if (f.size() != 3)
      throw std::invalid_argument(where + "expected 3 fields t,v,omega, got " + std::to_string(f.size()));
    OperatorSample s;
    const char* names[3] = {"t", "v", "omega"};
    double* dst[3] = {&s.t, &s.v, &s.omega};
    for (int i = 0; i < 3; ++i)
      if (!parse_double(f[static_cast<std::size_t>(i)], *dst[i]))
        throw std::invalid_argument(where + "field " + names[i] + " '" + trim(f[static_cast<std::size_t>(i)]) +
                                    "' is not a finite number");
    if (s.t < 0.0) throw std::invalid_argument(where + "time " + trim(f[0]) + " is negative");
    if (!out.empty() && !(s.t > out.back().t))
      throw std::invalid_argument(where + "time " + trim(f[0]) + " does not increase");
    if (std::abs(s.v) > 5.0 || std::abs(s.omega) > 20.0)
      throw std::invalid_argument(where + "command out of range (allowed |v| <= 5 m/s, |omega| <= 20 rad/s)");
    out.push_back(s);
  }
  if (!header) throw std::invalid_argument(path + ":1: empty operator file (expected the header 't,v,omega')");
  if (out.empty()) throw std::invalid_argument(path + ":" + std::to_string(lineno) + ": no samples after the header");
  return out;
}

}  // namespace lfsim::sim
