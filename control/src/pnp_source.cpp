#include "lfsim/control/pnp_source.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace lfsim::control {
namespace {

// As VisionSource's floor: the first-order covariance ignores detection bias and the
// mounting's own error, and degenerates where the tag is seen edge-on.
constexpr double kMinMeasurementVariance = 0.005 * 0.005;  // m^2
constexpr double kDegToRad = 3.14159265358979323846 / 180.0;

std::string str(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

void require_range(const char* key, double v, double lo, double hi, bool open) {
  const bool in = std::isfinite(v) && (open ? (v > lo && v < hi) : (v >= lo && v <= hi));
  if (!in)
    throw std::invalid_argument(std::string("pnp: ") + key + " = " + str(v) + " (allowed " + (open ? "(" : "[") +
                                str(lo) + ", " + str(hi) + (open ? ")" : "]") + ")");
}

}  // namespace

Eigen::Isometry3d T_follower_camera(const CameraMounting& m) {
  const double yaw = m.yaw_deg * kDegToRad, tilt = m.tilt_deg * kDegToRad;
  // C's axes in F: z_c the optical axis (+Y yawed left, then pitched down), x_c the yawed
  // right vector (the pitch turns about it, so it stays horizontal), y_c = z_c x x_c (down-ish).
  const Eigen::Vector3d z_c(-std::sin(yaw) * std::cos(tilt), std::cos(yaw) * std::cos(tilt), -std::sin(tilt));
  const Eigen::Vector3d x_c(std::cos(yaw), std::sin(yaw), 0.0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = x_c;
  T.linear().col(1) = z_c.cross(x_c);
  T.linear().col(2) = z_c;
  T.translation() = Eigen::Vector3d(m.lateral_m, m.forward_m, m.height_m);
  return T;
}

void validate(const PnpConfig& c) {
  require_range("tag_size_m", c.tag_size_m, 0.0, 10.0, true);
  require_range("mounting.height_m", c.mounting.height_m, -10.0, 10.0, false);
  require_range("mounting.tilt_deg", c.mounting.tilt_deg, -90.0, 90.0, true);
  require_range("mounting.forward_m", c.mounting.forward_m, -10.0, 10.0, false);
  require_range("mounting.lateral_m", c.mounting.lateral_m, -10.0, 10.0, false);
  require_range("mounting.yaw_deg", c.mounting.yaw_deg, -180.0, 180.0, false);
  vision::validate(c.intrinsics);
  vision::validate(c.pose);
}

PnpSource::PnpSource(std::unique_ptr<vision::IdentifierDetector> detector, const PnpConfig& config)
    : detector_(std::move(detector)), config_(config), T_fc_(T_follower_camera(config.mounting)) {
  if (!detector_) throw std::invalid_argument("PnpSource: no detector");
  validate(config_);
}

std::string PnpSource::name() const { return "pnp/" + detector_->name(); }

std::optional<RelativeMeasurement> PnpSource::measure(const CameraFrame& frame) {
  last_pixel_.reset();
  last_pose_ = vision::TagPose{};
  const vision::Detection d = detector_->detect(frame.image);
  if (!d.found || !d.corners) return std::nullopt;
  last_pixel_ = Eigen::Vector2d(d.u, d.v);
  last_pose_ = vision::tag_pose(*d.corners, config_.kind, config_.tag_size_m, config_.intrinsics, config_.pose);
  if (!last_pose_.ok) return std::nullopt;
  const Eigen::Vector3d p_follower = T_fc_ * last_pose_.p_camera_tag;
  const Eigen::Matrix3d R = T_fc_.linear();
  const Eigen::Matrix3d cov_follower = R * last_pose_.p_covariance * R.transpose();
  RelativeMeasurement m;
  m.t = frame.t;
  m.p_follower = p_follower.head<2>();
  m.covariance = cov_follower.topLeftCorner<2, 2>() + Eigen::Matrix2d::Identity() * kMinMeasurementVariance;
  m.covariance = 0.5 * (m.covariance + m.covariance.transpose()).eval();
  return m;
}

}  // namespace lfsim::control
