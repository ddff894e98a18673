// The paper's method as a measurement source, the one a robot runs: a detector finds the
// identifier centre in each camera image, the calibrated plane homography maps it into F.
#pragma once

#include "lfsim/control/measurement.hpp"
#include "lfsim/vision/detector.hpp"
#include "lfsim/vision/homography.hpp"

#include <Eigen/Core>

#include <memory>
#include <optional>
#include <string>

namespace lfsim::control {

// The detector's centre goes through eqs. (6)-(8) (vision::measure); the covariance comes
// from the Jacobian of that map for `pixel_sigma_px` of centre noise.
class VisionSource final : public MeasurementSource {
 public:
  VisionSource(std::unique_ptr<vision::IdentifierDetector> detector, vision::PlaneHomography h,
               double pixel_sigma_px = 0.5);
  std::optional<RelativeMeasurement> measure(const CameraFrame& frame) override;
  void reset() override {}
  std::string name() const override;
  std::optional<Eigen::Vector2d> last_pixel() const override { return last_pixel_; }

  const vision::PlaneHomography& homography() const { return h_; }

 private:
  std::unique_ptr<vision::IdentifierDetector> detector_;
  vision::PlaneHomography h_;
  double pixel_sigma_px_;
  std::optional<Eigen::Vector2d> last_pixel_;
};

}  // namespace lfsim::control
