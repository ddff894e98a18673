// OracleSource: exact truth without noise, seeded Gaussian noise with the stated
// statistics, visibility / field-of-view / range limits, determinism.
#include "lfsim/control/measurement.hpp"
#include "lfsim/core/angles.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <vector>

namespace lfsim::control {
namespace {

CameraFrame frame_at(const Eigen::Vector2d& p, bool visible = true) {
  CameraFrame f;
  f.t = 1.5;
  f.truth.identifier_follower = {p.x(), p.y(), 0.0};
  f.identifier_visible = visible;
  return f;
}

TEST(OracleSource, NoiselessReturnsTruthWithFloorCovariance) {
  OracleSource src;
  const auto m = src.measure(frame_at({0.1, 0.7}));
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->p_follower, Eigen::Vector2d(0.1, 0.7));
  EXPECT_DOUBLE_EQ(m->t, 1.5);
  const double floor = src.config().min_reported_std_m;
  EXPECT_EQ(m->covariance, Eigen::Matrix2d::Identity() * floor * floor);
}

TEST(OracleSource, NoiseHasStatedMeanVarianceAndNoCorrelation) {
  // N samples per axis: mean within k standard errors (sigma / sqrt(N)), sample variance
  // within k standard errors (sigma^2 sqrt(2 / (N - 1))), correlation within k / sqrt(N).
  // k = 4.5: two-sided false-failure rate about 7e-6 per check for an arbitrary seed.
  constexpr int kN = 20000;
  constexpr double kK = 4.5;
  OracleConfig cfg;
  cfg.noise_std_m = 0.01;
  cfg.noise_per_m = 0.02;
  cfg.seed = 99;
  OracleSource src(cfg);
  const Eigen::Vector2d truth(0.0, 1.0);  // range 1 m: sigma = 0.01 + 0.02 * 1
  const double sigma = 0.03;
  double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  for (int i = 0; i < kN; ++i) {
    const auto m = src.measure(frame_at(truth));
    ASSERT_TRUE(m.has_value());
    ASSERT_NEAR(m->covariance(0, 0), sigma * sigma, 1e-15);
    const Eigen::Vector2d e = m->p_follower - truth;
    sx += e.x();
    sy += e.y();
    sxx += e.x() * e.x();
    syy += e.y() * e.y();
    sxy += e.x() * e.y();
  }
  const double n = kN;
  const double mx = sx / n, my = sy / n;
  const double vx = (sxx - n * mx * mx) / (n - 1), vy = (syy - n * my * my) / (n - 1);
  const double cxy = (sxy - n * mx * my) / (n - 1) / std::sqrt(vx * vy);
  EXPECT_NEAR(mx, 0.0, kK * sigma / std::sqrt(n));
  EXPECT_NEAR(my, 0.0, kK * sigma / std::sqrt(n));
  EXPECT_NEAR(vx, sigma * sigma, kK * sigma * sigma * std::sqrt(2.0 / (n - 1)));
  EXPECT_NEAR(vy, sigma * sigma, kK * sigma * sigma * std::sqrt(2.0 / (n - 1)));
  EXPECT_NEAR(cxy, 0.0, kK / std::sqrt(n));
}

TEST(OracleSource, ReportsNothingWhenHiddenOrOutsideFieldOfViewOrRange) {
  OracleConfig cfg;
  cfg.half_fov_deg = 30.0;
  cfg.max_range_m = 3.0;
  OracleSource src(cfg);
  EXPECT_FALSE(src.measure(frame_at({0.0, 1.0}, false)).has_value());
  EXPECT_TRUE(src.measure(frame_at({0.0, 1.0})).has_value());
  // Bearing 29 and 31 deg, to either side.
  for (const double deg : {29.0, -29.0}) {
    const double b = deg * kPi / 180.0;
    EXPECT_TRUE(src.measure(frame_at({-std::sin(b), std::cos(b)})).has_value()) << deg;
  }
  for (const double deg : {31.0, -31.0, 150.0}) {
    const double b = deg * kPi / 180.0;
    EXPECT_FALSE(src.measure(frame_at({-std::sin(b), std::cos(b)})).has_value()) << deg;
  }
  EXPECT_TRUE(src.measure(frame_at({0.0, 2.99})).has_value());
  EXPECT_FALSE(src.measure(frame_at({0.0, 3.01})).has_value());
  EXPECT_FALSE(src.measure(frame_at({NAN, 1.0})).has_value());
}

TEST(OracleSource, SameSeedSameSequenceAndResetRestarts) {
  OracleConfig cfg;
  cfg.noise_std_m = 0.02;
  cfg.seed = 5;
  OracleSource a(cfg), b(cfg);
  std::vector<Eigen::Vector2d> first;
  for (int i = 0; i < 7; ++i) {
    const auto ma = a.measure(frame_at({0.0, 1.0}));
    const auto mb = b.measure(frame_at({0.0, 1.0}));
    ASSERT_EQ(ma->p_follower, mb->p_follower);
    first.push_back(ma->p_follower);
  }
  a.reset();
  for (int i = 0; i < 7; ++i)
    EXPECT_EQ(a.measure(frame_at({0.0, 1.0}))->p_follower, first[static_cast<size_t>(i)]);
  cfg.seed = 6;
  OracleSource c(cfg);
  EXPECT_NE(c.measure(frame_at({0.0, 1.0}))->p_follower, first[0]);
}

TEST(OracleSource, BadConfigNamesTheField) {
  OracleConfig cfg;
  cfg.noise_std_m = -1.0;
  try {
    OracleSource s(cfg);
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("noise_std_m"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace lfsim::control
