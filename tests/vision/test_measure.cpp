// Measurement (paper Section III-B, eqs. (6)-(8)): inversion of the projection, the
// horizon and behind-camera cases, and the covariance for pixel noise.
#include "calib_test_camera.hpp"

#include "lfsim/vision/homography.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

namespace lfsim::vision {
namespace {

using testing::follower_camera;
using testing::kPlaneHeightM;
using testing::true_homography;

// The pixel on the horizon line at column u.
double horizon_v(const PlaneHomography& h, double u) {
  const Eigen::Vector3d l = h.horizon();
  return -(l.x() * u + l.z()) / l.y();
}

TEST(Measure, InvertsProjectionOverAGrid) {
  // Both depth signs: the follower camera (origin in front) and one 0.5 m ahead of
  // the origin (origin behind it).
  const PlaneHomography ahead =
      plane_homography_from_pinhole(follower_camera(testing::kPitchDownRad, {0.0, 0.5, 0.25}), kPlaneHeightM);
  for (const PlaneHomography& h : {true_homography(), ahead}) {
    SCOPED_TRACE("depth_sign " + std::to_string(h.depth_sign));
    const double y0 = h.depth_sign > 0 ? 0.0 : 0.5;
    for (double y = 0.3; y <= 5.0; y += 0.1) {
      for (double t = -0.9; t <= 0.91; t += 0.1) {
        const double x = t * 0.64 * y;
        ASSERT_TRUE(h.in_front(x, y + y0));
        const Eigen::Vector2d uv = h.project(x, y + y0);
        const PlaneMeasurement pm = measure(h, uv.x(), uv.y());
        ASSERT_TRUE(pm.ok) << pm.reason << " at " << x << ", " << y;
        // Rounding grows with range, as the range's sensitivity to the pixel does.
        EXPECT_NEAR(pm.p_follower.x(), x, 1e-12 * (1.0 + y * y));
        EXPECT_NEAR(pm.p_follower.y(), y + y0, 1e-12 * (1.0 + y * y));
        EXPECT_TRUE(pm.reason.empty());
        EXPECT_GT(pm.horizon_distance_px, 0.0);
      }
    }
  }
}

TEST(Measure, HorizonGivesNoPosition) {
  const PlaneHomography h = true_homography();
  const double v_h = horizon_v(h, 100.0);
  // The follower camera pitched 10 deg down sees the horizon 500 tan(10 deg) px above
  // the principal point.
  EXPECT_NEAR(v_h, 239.5 - 500.0 * std::tan(testing::kPitchDownRad), 1e-9);
  for (double dv : {0.0, 0.3, -0.3, 0.99, -0.99}) {
    SCOPED_TRACE("dv " + std::to_string(dv));
    const PlaneMeasurement pm = measure(h, 100.0, v_h + dv);
    EXPECT_FALSE(pm.ok);
    EXPECT_EQ(pm.reason, kNoPositionHorizon);
    EXPECT_EQ(pm.p_follower, Eigen::Vector2d::Zero());
    EXPECT_EQ(pm.covariance, Eigen::Matrix2d::Zero());
  }
  // Just outside the margin the point is far but finite, with a covariance to match.
  const PlaneMeasurement far = measure(h, 100.0, v_h + 2.0);
  ASSERT_TRUE(far.ok);
  EXPECT_NEAR(far.horizon_distance_px, 2.0, 1e-9);
  EXPECT_GT(far.p_follower.y(), 10.0);
  EXPECT_LT(far.p_follower.y(), 100.0);
  EXPECT_GT(std::sqrt(far.covariance(1, 1)), 0.1 * far.p_follower.y());
  // The margin is an option.
  MeasureOptions strict;
  strict.min_horizon_distance_px = 3.0;
  EXPECT_EQ(measure(h, 100.0, v_h + 2.0, 0.5, strict).reason, kNoPositionHorizon);
}

TEST(Measure, AboveTheHorizonIsBehindTheCamera) {
  const PlaneHomography h = true_homography();
  for (double v : {horizon_v(h, 50.0) - 1.5, horizon_v(h, 50.0) - 40.0, 0.0, -500.0}) {
    SCOPED_TRACE("v " + std::to_string(v));
    const PlaneMeasurement pm = measure(h, 50.0, v);
    EXPECT_FALSE(pm.ok);
    EXPECT_EQ(pm.reason, kNoPositionBehind);
    EXPECT_LT(pm.horizon_distance_px, 0.0);
    EXPECT_EQ(pm.p_follower, Eigen::Vector2d::Zero());
  }
  // The same pixel is in view for a camera that looks up instead: the depth sign decides.
  PlaneHomography flipped = h;
  flipped.depth_sign = -1;
  EXPECT_TRUE(measure(flipped, 50.0, 0.0).ok);
  EXPECT_EQ(measure(flipped, 50.0, 400.0).reason, kNoPositionBehind);
}

TEST(Measure, AffineHomographyHasNoHorizon) {
  PlaneHomography h;
  h.m = {400.0, 0.0, 320.0, 0.0, -400.0, 400.0, 0.0, 0.0};
  const PlaneMeasurement pm = measure(h, 1e6, -1e6);
  ASSERT_TRUE(pm.ok);
  EXPECT_NEAR(pm.p_follower.x(), (1e6 - 320.0) / 400.0, 1e-9);
  EXPECT_TRUE(std::isinf(pm.horizon_distance_px));
  PlaneHomography singular;
  singular.m = {1.0, 2.0, 0.0, 2.0, 4.0, 0.0, 0.0, 0.0};
  EXPECT_EQ(measure(singular, 1.0, 1.0).reason, kNoPositionDegenerate);
}

TEST(Measure, RejectsBadArguments) {
  const PlaneHomography h = true_homography();
  EXPECT_THROW(measure(h, std::nan(""), 300.0), std::invalid_argument);
  EXPECT_THROW(measure(h, 300.0, std::numeric_limits<double>::infinity()), std::invalid_argument);
  EXPECT_THROW(measure(h, 300.0, 300.0, -1.0), std::invalid_argument);
  EXPECT_THROW(measure(h, 300.0, 300.0, std::nan("")), std::invalid_argument);
}

TEST(Measure, JacobianMatchesCentralDifferences) {
  // Step 1e-4 px: truncation ~ h^2 |X'''| (far below 1e-9 m/px here), rounding
  // ~ eps |X| / h ~ 1e-11; tolerance 1e-7 relative to the largest entry.
  constexpr double kStepPx = 1e-4;
  const PlaneHomography h = plane_homography_from_pinhole(
      follower_camera(0.2, {0.03, -0.02, 0.3}), kPlaneHeightM);
  for (double u : {20.0, 320.0, 600.0}) {
    for (double v : {260.0, 330.0, 470.0}) {
      SCOPED_TRACE("u " + std::to_string(u) + " v " + std::to_string(v));
      const PlaneMeasurement pm = measure(h, u, v);
      ASSERT_TRUE(pm.ok);
      const Eigen::Vector2d du =
          (measure(h, u + kStepPx, v).p_follower - measure(h, u - kStepPx, v).p_follower) / (2 * kStepPx);
      const Eigen::Vector2d dv =
          (measure(h, u, v + kStepPx).p_follower - measure(h, u, v - kStepPx).p_follower) / (2 * kStepPx);
      const double tol = 1e-7 * pm.jacobian.cwiseAbs().maxCoeff();
      EXPECT_NEAR(pm.jacobian(0, 0), du.x(), tol);
      EXPECT_NEAR(pm.jacobian(1, 0), du.y(), tol);
      EXPECT_NEAR(pm.jacobian(0, 1), dv.x(), tol);
      EXPECT_NEAR(pm.jacobian(1, 1), dv.y(), tol);
      const Eigen::Matrix2d expected = 0.25 * pm.jacobian * pm.jacobian.transpose();
      EXPECT_TRUE(pm.covariance.isApprox(expected, 1e-14));
    }
  }
}

TEST(Measure, CovarianceMatchesMonteCarlo) {
  // N = 20000 noisy pixels per point. For a bivariate normal sample the standard errors
  // of the sample (co)variances are sqrt(2/(N-1)) s_xx, sqrt(2/(N-1)) s_yy and
  // sqrt((s_xx s_yy + s_xy^2)/(N-1)) (Anderson, Multivariate Statistical Analysis,
  // 3.4). Each element must lie within k = 4 standard errors: two-sided false-failure
  // rate 6.3e-5 per element, below 4e-4 for the 6 comparisons (union bound), for a
  // given seed. The first-order covariance neglects terms of relative order
  // (sigma / horizon distance)^2 < 0.2 % here, well inside one standard error (1 %).
  constexpr int kSamples = 20000;
  constexpr double kSigmaPx = 0.5;
  constexpr double kK = 4.0;
  const PlaneHomography h = true_homography();
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> noise(0.0, kSigmaPx);
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(0.2, 0.8), Eigen::Vector2d(-0.5, 2.0)}) {
    SCOPED_TRACE("point " + std::to_string(p.x()) + ", " + std::to_string(p.y()));
    const Eigen::Vector2d uv = h.project(p.x(), p.y());
    const PlaneMeasurement pm = measure(h, uv.x(), uv.y(), kSigmaPx);
    ASSERT_TRUE(pm.ok);
    std::vector<Eigen::Vector2d> samples;
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    for (int i = 0; i < kSamples; ++i) {
      const PlaneMeasurement s = measure(h, uv.x() + noise(rng), uv.y() + noise(rng), kSigmaPx);
      ASSERT_TRUE(s.ok);
      samples.push_back(s.p_follower);
      mean += s.p_follower;
    }
    mean /= kSamples;
    Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
    for (const auto& s : samples) cov += (s - mean) * (s - mean).transpose();
    cov /= (kSamples - 1);
    const Eigen::Matrix2d& c = pm.covariance;
    const double n1 = kSamples - 1;
    EXPECT_NEAR(cov(0, 0), c(0, 0), kK * std::sqrt(2.0 / n1) * c(0, 0));
    EXPECT_NEAR(cov(1, 1), c(1, 1), kK * std::sqrt(2.0 / n1) * c(1, 1));
    EXPECT_NEAR(cov(0, 1), c(0, 1), kK * std::sqrt((c(0, 0) * c(1, 1) + c(0, 1) * c(0, 1)) / n1));
  }
}

TEST(PinholeHomography, ProjectsLikeTheCamera) {
  const PinholeCamera cam = follower_camera(0.3, {0.05, -0.1, 0.3});
  const PlaneHomography h = plane_homography_from_pinhole(cam, kPlaneHeightM);
  for (const Eigen::Vector2d& p : {Eigen::Vector2d(0.0, 1.0), Eigen::Vector2d(-0.4, 0.7)}) {
    const Eigen::Vector3d pc =
        cam.R_camera_follower * (Eigen::Vector3d(p.x(), p.y(), kPlaneHeightM) - cam.p_follower_camera);
    ASSERT_GT(pc.z(), 0.0);
    const Eigen::Vector2d uv = h.project(p.x(), p.y());
    EXPECT_NEAR(uv.x(), cam.fx * pc.x() / pc.z() + cam.cx, 1e-9);
    EXPECT_NEAR(uv.y(), cam.fy * pc.y() / pc.z() + cam.cy, 1e-9);
    EXPECT_TRUE(h.in_front(p.x(), p.y()));
  }
  PinholeCamera level = cam;
  level.p_follower_camera.z() = kPlaneHeightM;
  EXPECT_THROW(plane_homography_from_pinhole(level, kPlaneHeightM), std::invalid_argument);
}

}  // namespace
}  // namespace lfsim::vision
