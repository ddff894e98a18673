#include "lfsim/control/vision_source.hpp"

#include <stdexcept>

namespace lfsim::control {
namespace {

// A floor of (5 mm)^2 keeps the covariance positive definite where the Jacobian
// degenerates (and covers what the pixel noise model leaves out: the homography's
// own error).
constexpr double kMinMeasurementVariance = 0.005 * 0.005;  // m^2

}  // namespace

VisionSource::VisionSource(std::unique_ptr<vision::IdentifierDetector> detector,
                           vision::PlaneHomography h, double pixel_sigma_px)
    : detector_(std::move(detector)), h_(h), pixel_sigma_px_(pixel_sigma_px) {
  if (!detector_) throw std::invalid_argument("VisionSource: no detector");
}

std::string VisionSource::name() const { return "vision/" + detector_->name(); }

std::optional<RelativeMeasurement> VisionSource::measure(const CameraFrame& frame) {
  last_pixel_.reset();
  const vision::Detection d = detector_->detect(frame.image);
  if (!d.found) return std::nullopt;
  last_pixel_ = Eigen::Vector2d(d.u, d.v);
  const vision::PlaneMeasurement pm = vision::measure(h_, d.u, d.v, pixel_sigma_px_);
  if (!pm.ok) return std::nullopt;
  RelativeMeasurement m;
  m.t = frame.t;
  m.p_follower = pm.p_follower;
  m.covariance = pm.covariance + Eigen::Matrix2d::Identity() * kMinMeasurementVariance;
  return m;
}

}  // namespace lfsim::control
