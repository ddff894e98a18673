// What the closed loop hands a measurement source each camera frame, and the sources
// that turn it into a relative-position measurement (docs/control.md, "Interfaces").
#pragma once

#include "lfsim/core/frames.hpp"
#include "lfsim/core/ground_truth.hpp"

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include <cmath>
#include <cstdint>
#include <optional>
#include <random>
#include <string>

namespace lfsim::control {

// A measured position of the identifier centre in the follower frame F.
struct RelativeMeasurement {
  double t = 0.0;                                                   // s, time of the camera frame
  Eigen::Vector2d p_follower = Eigen::Vector2d::Zero();             // m, (X right, Y forward) in F
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Identity() * 1e-4;  // m^2, symmetric PD
};

// One camera frame as the loop provides it.
struct CameraFrame {
  double t = 0.0;     // s, frame time
  cv::Mat image;      // the camera model's 8-bit output (CV_8UC3, B,G,R); may be empty
                      //   for sources that do not look at it
  // The exact state at the frame's time, for the oracle and for scoring only: sources
  // that model a real sensor must not read it (nor identifier_visible).
  GroundTruth truth;
  bool identifier_visible = true;  // the identifier is in the image and unoccluded (the
                                   //   loop decides, from the render)
};

// Turns a camera frame into at most one relative-position measurement.
class MeasurementSource {
 public:
  virtual ~MeasurementSource() = default;
  // No value when the leader is not found this frame.
  virtual std::optional<RelativeMeasurement> measure(const CameraFrame& frame) = 0;
  // Back to the state right after construction (same seed, same sequence).
  virtual void reset() = 0;
  virtual std::string name() const = 0;
  // The image point the source measured from in the last frame, if it looks at images
  // (the loop records it to score the detector); none for sources that do not.
  virtual std::optional<Eigen::Vector2d> last_pixel() const { return std::nullopt; }
};

struct OracleConfig {
  double noise_std_m = 0.0;           // m, std of the isotropic Gaussian noise per axis (e.g. 0.01)
  double noise_per_m = 0.0;           // m/m, extra std per metre of range (e.g. 0.01)
  double min_reported_std_m = 0.005;  // m, floor of the reported std so the covariance is
                                      //   positive definite even without noise
  double half_fov_deg = 0.0;          // deg, report only within |bearing| <= this; 0 = no limit
  double max_range_m = 0.0;           // m, report only up to this range; 0 = no limit
  std::uint64_t seed = 1;             // seeds the noise
};

// Throws std::invalid_argument naming the first field out of range.
void validate(const OracleConfig& config);

// Ground truth, optionally with seeded Gaussian noise: tells vision error from control
// error. Reports nothing when identifier_visible is false or the leader lies outside the
// configured field of view or range. Reported covariance: sigma^2 I with
// sigma = max(noise_std_m + noise_per_m * range, min_reported_std_m).
class OracleSource final : public MeasurementSource {
 public:
  explicit OracleSource(const OracleConfig& config = {});
  std::optional<RelativeMeasurement> measure(const CameraFrame& frame) override;
  void reset() override;
  std::string name() const override { return "oracle"; }
  const OracleConfig& config() const { return config_; }

 private:
  double gaussian();
  OracleConfig config_;
  std::mt19937_64 rng_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace lfsim::control
