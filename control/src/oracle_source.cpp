#include "lfsim/control/measurement.hpp"
#include "lfsim/core/angles.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace lfsim::control {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("oracle config: " + what);
}

}  // namespace

void validate(const OracleConfig& c) {
  require(std::isfinite(c.noise_std_m) && c.noise_std_m >= 0.0,
          "noise_std_m = " + std::to_string(c.noise_std_m) + " (allowed >= 0 m)");
  require(std::isfinite(c.noise_per_m) && c.noise_per_m >= 0.0,
          "noise_per_m = " + std::to_string(c.noise_per_m) + " (allowed >= 0)");
  require(std::isfinite(c.min_reported_std_m) && c.min_reported_std_m > 0.0,
          "min_reported_std_m = " + std::to_string(c.min_reported_std_m) + " (allowed > 0 m)");
  require(std::isfinite(c.half_fov_deg) && c.half_fov_deg >= 0.0 && c.half_fov_deg <= 180.0,
          "half_fov_deg = " + std::to_string(c.half_fov_deg) + " (allowed 0..180, 0 = no limit)");
  require(std::isfinite(c.max_range_m) && c.max_range_m >= 0.0,
          "max_range_m = " + std::to_string(c.max_range_m) + " (allowed >= 0, 0 = no limit)");
}

OracleSource::OracleSource(const OracleConfig& config) : config_(config), rng_(config.seed) {
  validate(config_);
}

void OracleSource::reset() {
  rng_.seed(config_.seed);
  has_spare_ = false;
}

// Box-Muller on the raw 64-bit engine: std::normal_distribution differs between
// standard libraries, this does not, so a seed gives the same bytes everywhere.
double OracleSource::gaussian() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  constexpr double k2p53 = 1.0 / 9007199254740992.0;                    // 2^-53
  const double u1 = (static_cast<double>(rng_() >> 11) + 1.0) * k2p53;  // (0, 1]
  const double u2 = static_cast<double>(rng_() >> 11) * k2p53;          // [0, 1)
  const double r = std::sqrt(-2.0 * std::log(u1));
  spare_ = r * std::sin(2.0 * kPi * u2);
  has_spare_ = true;
  return r * std::cos(2.0 * kPi * u2);
}

std::optional<RelativeMeasurement> OracleSource::measure(const CameraFrame& frame) {
  const Eigen::Vector2d p = frame.truth.p_follower();
  if (!frame.identifier_visible || !p.allFinite()) return std::nullopt;
  const double range = p.norm();
  if (config_.max_range_m > 0.0 && range > config_.max_range_m) return std::nullopt;
  if (config_.half_fov_deg > 0.0 && std::abs(bearing_of(p)) > config_.half_fov_deg * kPi / 180.0) {
    return std::nullopt;
  }
  const double sigma = config_.noise_std_m + config_.noise_per_m * range;
  RelativeMeasurement m;
  m.t = frame.t;
  m.p_follower = p;
  if (sigma > 0.0) {
    const double nx = gaussian();
    const double ny = gaussian();
    m.p_follower += sigma * Eigen::Vector2d(nx, ny);
  }
  const double reported = std::max(sigma, config_.min_reported_std_m);
  m.covariance = Eigen::Matrix2d::Identity() * reported * reported;
  return m;
}

}  // namespace lfsim::control
