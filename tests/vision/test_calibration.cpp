// Calibration (paper Section III-A, III-C): the linear stage, Levenberg-Marquardt on F,
// the derivatives of eqs. (10)-(11), and the refusal of degenerate point sets.
#include "calib_test_camera.hpp"
#include "lfsim/core/angles.hpp"

#include "lfsim/vision/calibration.hpp"
#include "lfsim/vision/homography.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

namespace lfsim::vision {
namespace {

using ::testing::HasSubstr;
using testing::follower_camera;
using testing::kPlaneHeightM;
using testing::make_points;
using testing::true_homography;

// Largest relative error over the rows of the 3x3 matrix [m1 m2 m3; m4 m5 m6; m7 m8 1]:
// rows carry different units (px, px, 1/m), so each is compared with its own norm.
double row_relative_error(const PlaneHomography& a, const PlaneHomography& b) {
  const Eigen::Matrix3d A = a.matrix(), B = b.matrix();
  double worst = 0.0;
  for (int i = 0; i < 3; ++i) worst = std::max(worst, (A.row(i) - B.row(i)).norm() / B.row(i).norm());
  return worst;
}

// A camera with nothing symmetric about it, so that no entry of m is zero.
PlaneHomography generic_homography() {
  PinholeCamera cam = follower_camera(12.0 * kPi / 180.0, {0.04, -0.06, 0.27});
  const double yaw = 6.0 * kPi / 180.0, roll = 3.0 * kPi / 180.0;
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d Rroll = Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  cam.R_camera_follower = Rroll * cam.R_camera_follower * Rz.transpose();
  cam.fx = 520.0;
  cam.fy = 505.0;
  cam.cx = 322.0;
  cam.cy = 236.0;
  return plane_homography_from_pinhole(cam, kPlaneHeightM);
}

// The paper's objective, F of eq. (9), for the tests about it.
CalibrationOptions plane_fit() {
  CalibrationOptions o;
  o.objective = RefineObjective::kPlaneError;
  return o;
}

std::string refusal(const std::vector<Correspondence>& pts, const CalibrationOptions& opts = {}) {
  try {
    calibrate(pts, opts);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

// RMS plane error of `h` against the truth over a fixed grid of the working area:
// how well the calibrated camera measures, independent of the calibration points.
double grid_error_m(const PlaneHomography& h, const PlaneHomography& truth) {
  double sum = 0.0;
  int n = 0;
  for (double y = 0.4; y <= 1.91; y += 0.25) {
    for (double t = -0.7; t <= 0.71; t += 0.2) {
      const double x = t * 0.64 * y;
      const Eigen::Vector2d uv = truth.project(x, y);
      const PlaneMeasurement pm = measure(h, uv.x(), uv.y());
      EXPECT_TRUE(pm.ok) << pm.reason;
      sum += (pm.p_follower - Eigen::Vector2d(x, y)).squaredNorm();
      ++n;
    }
  }
  return std::sqrt(sum / n);
}

TEST(CalibrationExact, RecoversKnownHomographyTo1e9) {
  // Exact points are fitted exactly; what is left is rounding amplified by the
  // conditioning of the problem (normalised condition numbers 3-200 here).
  constexpr double kRelTol = 1e-9;
  for (const auto& [name, truth] : {std::pair{"follower camera", true_homography()},
                                    std::pair{"generic camera", generic_homography()}}) {
    for (int n : {4, 5, 10, 100, 1000}) {
      SCOPED_TRACE(std::string(name) + ", n = " + std::to_string(n));
      const auto pts = make_points(truth, n, 0.0, 17u + static_cast<unsigned>(n));
      const CalibrationResult r = calibrate(pts);
      EXPECT_LT(row_relative_error(r.ls, truth), kRelTol);
      EXPECT_LT(row_relative_error(r.lm, truth), kRelTol);
      EXPECT_EQ(r.ls.depth_sign, truth.depth_sign);
      EXPECT_EQ(r.lm.depth_sign, truth.depth_sign);
      EXPECT_LT(r.rms_world_ls_m, 1e-9);
      EXPECT_LT(r.rms_world_lm_m, 1e-9);
      EXPECT_LE(r.objective_lm, r.objective_ls);
      EXPECT_LT(r.rms_px, 1e-8);
      ASSERT_EQ(r.residuals.size(), pts.size());
      for (const PointResidual& pr : r.residuals) {
        EXPECT_LT(pr.world_m, 1e-9);
        EXPECT_LT(pr.pixel_px, 1e-7);
      }
    }
  }
}

TEST(CalibrationExact, NegativeDepthSignIsLearnt) {
  // Camera 0.5 m ahead of the plane origin: the origin is behind it, so the
  // denominator of eq. (3) is negative for every visible point.
  const PlaneHomography truth =
      plane_homography_from_pinhole(follower_camera(testing::kPitchDownRad, {0.0, 0.5, 0.25}), kPlaneHeightM);
  ASSERT_EQ(truth.depth_sign, -1);
  std::vector<Correspondence> pts;
  for (const Correspondence& c : make_points(true_homography(), 30, 0.0, 5)) {
    const double y = c.y + 0.5;  // same bearings, shifted to lie in front of this camera
    const Eigen::Vector2d uv = truth.project(c.x, y);
    pts.push_back({c.x, y, uv.x(), uv.y()});
  }
  const CalibrationResult r = calibrate(pts);
  EXPECT_EQ(r.lm.depth_sign, -1);
  EXPECT_LT(row_relative_error(r.lm, truth), 1e-9);
}

TEST(CalibrationExact, PaperNormalEquationsAgreeOnExactDataButLoseDigits) {
  // Eq. (5) as printed solves A^T A on raw pixels and metres; on exact data it still
  // finds the homography, with the digits its conditioning leaves.
  const PlaneHomography truth = generic_homography();
  const auto pts = make_points(truth, 50, 0.0, 3);
  CalibrationOptions paper;
  paper.linear_method = LinearMethod::kPaperNormalEquations;
  const PlaneHomography p = fit_linear(pts, paper);
  const PlaneHomography s = fit_linear(pts);
  EXPECT_LT(row_relative_error(p, truth), 1e-5);
  EXPECT_LT(row_relative_error(s, truth), 1e-12);
  EXPECT_EQ(p.depth_sign, truth.depth_sign);
}

// Mean grid error of the LS and LM fits over kTrials calibrations of n points, with
// Gaussian noise of sigma_px on (u, v) and of sigma_m on (x, y).
struct NoisyRun {
  double ls_m = 0, lm_m = 0;
};
NoisyRun noisy_run(int n, double sigma_px, double sigma_m, int trials, unsigned seed0,
                   const CalibrationOptions& opts = {}) {
  const PlaneHomography truth = true_homography();
  NoisyRun out;
  for (int t = 0; t < trials; ++t) {
    const unsigned seed = seed0 + static_cast<unsigned>(t);
    auto pts = make_points(truth, n, sigma_px, seed);
    std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
    std::normal_distribution<double> noise(0.0, 1.0);
    for (Correspondence& c : pts) {
      c.x += sigma_m * noise(rng);
      c.y += sigma_m * noise(rng);
    }
    const CalibrationResult r = calibrate(pts, opts);
    EXPECT_LE(r.objective_lm, r.objective_ls);
    if (opts.objective == RefineObjective::kPlaneError) {
      EXPECT_LE(r.f_lm, r.f_ls);
    }
    out.ls_m += grid_error_m(r.ls, truth) / trials;
    out.lm_m += grid_error_m(r.lm, truth) / trials;
  }
  return out;
}

// Statistics of the two tests below: with 40 trials per size the mean grid error has a
// relative standard error of at most 11 % (measured per-trial spread: 25-66 % of the
// mean). The error should scale as 1/sqrt(n), a ratio of 0.32 per decade (measured
// 0.18-0.38); the tests ask for < 0.55, more than 4 standard errors of the ratio away:
// false-failure rate below 1e-4 per seed set (and the seeds are fixed).
constexpr int kNoiseTrials = 40;
constexpr double kMaxRatioPerDecade = 0.55;

TEST(CalibrationNoisy, PlaneNoiseErrorFallsWithPointsAndLmBeatsLs) {
  // The noise model of eq. (9): hand-measured positions (5 mm), exact pixels. F is then
  // the likelihood, so LM improves on LS (measured: by 25-35 % in the mean).
  constexpr double kSigmaM = 0.005;
  const NoisyRun r10 = noisy_run(10, 0.0, kSigmaM, kNoiseTrials, 100, plane_fit());
  const NoisyRun r100 = noisy_run(100, 0.0, kSigmaM, kNoiseTrials, 200, plane_fit());
  const NoisyRun r1000 = noisy_run(1000, 0.0, kSigmaM, kNoiseTrials, 300, plane_fit());
  EXPECT_LT(r100.lm_m, kMaxRatioPerDecade * r10.lm_m) << r10.lm_m << " " << r100.lm_m;
  EXPECT_LT(r1000.lm_m, kMaxRatioPerDecade * r100.lm_m) << r100.lm_m << " " << r1000.lm_m;
  EXPECT_LT(r100.lm_m, 0.9 * r100.ls_m);
  EXPECT_LT(r1000.lm_m, 0.9 * r1000.ls_m);
  EXPECT_LT(r1000.lm_m, 0.001);  // sub-millimetre over the working area
}

TEST(CalibrationNoisy, PixelNoiseErrorFallsWithPointsForLsAndReprojectionLm) {
  // 0.5 px noise on (u, v), exact positions (the simulator's case). The normalised
  // linear fit and LM on the reprojection error keep improving with n, the latter
  // beating LS. LM on the plane error F does not: F of noisy pixels is biased by the
  // curvature of eq. (8), and its error levels off near 2 mm here (measured 2.4 mm at
  // n = 1000 against 1.2 mm for LS; docs/vision-calibration.md).
  constexpr double kSigmaPx = 0.5;
  CalibrationOptions image;
  image.objective = RefineObjective::kReprojectionError;
  const NoisyRun r10 = noisy_run(10, kSigmaPx, 0.0, kNoiseTrials, 400, image);
  const NoisyRun r100 = noisy_run(100, kSigmaPx, 0.0, kNoiseTrials, 500, image);
  const NoisyRun r1000 = noisy_run(1000, kSigmaPx, 0.0, kNoiseTrials, 600, image);
  EXPECT_LT(r100.ls_m, kMaxRatioPerDecade * r10.ls_m) << r10.ls_m << " " << r100.ls_m;
  EXPECT_LT(r1000.ls_m, kMaxRatioPerDecade * r100.ls_m) << r100.ls_m << " " << r1000.ls_m;
  EXPECT_LT(r100.lm_m, kMaxRatioPerDecade * r10.lm_m) << r10.lm_m << " " << r100.lm_m;
  EXPECT_LT(r1000.lm_m, kMaxRatioPerDecade * r100.lm_m) << r100.lm_m << " " << r1000.lm_m;
  // Measured with other seeds: LM 7 % below LS at n = 100, 20 % at n = 1000 (paired:
  // the same data, so the difference is far steadier than either mean).
  EXPECT_LT(r100.lm_m, r100.ls_m);
  EXPECT_LT(r1000.lm_m, 0.9 * r1000.ls_m);
  EXPECT_LT(r1000.lm_m, 0.0015);  // measured 0.93 mm
  // The plane objective on the same data: worse than LS at n = 1000 (the bias above).
  const NoisyRun plane1000 = noisy_run(1000, kSigmaPx, 0.0, kNoiseTrials, 600, plane_fit());
  EXPECT_GT(plane1000.lm_m, r1000.lm_m);
}

TEST(CalibrationLm, ReducesFMonotonicallyToAStationaryPoint) {
  const PlaneHomography truth = true_homography();
  for (int seed = 0; seed < 5; ++seed) {
    SCOPED_TRACE(std::string("seed ") + std::to_string(seed));
    const auto pts = make_points(truth, 50, 1.0, 200u + static_cast<unsigned>(seed));
    const CalibrationResult r = calibrate(pts, plane_fit());
    ASSERT_GE(r.f_history.size(), 2u);
    EXPECT_EQ(r.f_history.front(), r.f_ls);
    EXPECT_EQ(r.f_history.back(), r.f_lm);
    for (std::size_t i = 1; i < r.f_history.size(); ++i) EXPECT_LT(r.f_history[i], r.f_history[i - 1]);
    // The LS fit minimises an algebraic error, not F: LM must find a lower F.
    EXPECT_LT(r.f_lm, r.f_ls);
    EXPECT_DOUBLE_EQ(r.f_lm, plane_error(r.lm.m, r.lm.depth_sign, pts));
    EXPECT_NEAR(r.rms_world_lm_m, std::sqrt(2.0 * r.f_lm / 50.0), 1e-15);
    // At a minimum of F the gradient vanishes: it must shrink by orders of magnitude.
    const PlaneResiduals at_ls = plane_residuals(r.ls.m, r.ls.depth_sign, pts);
    const PlaneResiduals at_lm = plane_residuals(r.lm.m, r.lm.depth_sign, pts);
    // Scale each gradient component by its Jacobian column norm (parameters differ in units).
    const Eigen::VectorXd col = at_lm.J.colwise().norm().transpose();
    const Eigen::VectorXd gs_ls = (at_ls.J.transpose() * at_ls.r).cwiseQuotient(col);
    const Eigen::VectorXd gs_lm = (at_lm.J.transpose() * at_lm.r).cwiseQuotient(col);
    EXPECT_LT(gs_lm.norm(), 1e-4 * gs_ls.norm());
  }
}

TEST(CalibrationLm, NeverEndsWorseThanLsWhateverTheSettings) {
  const PlaneHomography truth = true_homography();
  auto pts = make_points(truth, 40, 0.8, 77);
  pts[3].u += 25.0;  // one gross outlier
  for (double lambda0 : {1e-9, 1e-3, 1.0, 1e6}) {
    for (int iters : {0, 1, 2, 5, 100}) {
      SCOPED_TRACE(std::string("lambda0 ") + std::to_string(lambda0) + ", iterations " + std::to_string(iters));
      CalibrationOptions o = plane_fit();
      o.initial_lambda = lambda0;
      o.max_iterations = iters;
      const CalibrationResult r = calibrate(pts, o);
      EXPECT_LE(r.f_lm, r.f_ls);
      EXPECT_LE(r.iterations, iters);
      if (iters == 0) {
        EXPECT_EQ(r.lm.m, r.ls.m);
      }
    }
  }
  CalibrationOptions off;
  off.refine = false;
  const CalibrationResult r = calibrate(pts, off);
  EXPECT_EQ(r.lm.m, r.ls.m);
  EXPECT_EQ(r.iterations, 0);
}

TEST(CalibrationLm, AnalyticJacobianMatchesCentralDifferences) {
  // Eqs. (10)-(11) against central differences of the residuals of eq. (8). Step
  // h_k = 1e-5 |m_k| (or 1e-5 for a zero entry): truncation error ~ h^2 |r'''| and
  // rounding ~ eps |r| / h; the tolerance 1e-6 (|J_k| + |r| / |m_k|) covers both.
  const PlaneHomography truth = generic_homography();
  const auto pts = make_points(truth, 25, 0.5, 9);
  const PlaneHomography h = fit_linear(pts);
  const PlaneResiduals pr = plane_residuals(h.m, h.depth_sign, pts);
  ASSERT_TRUE(pr.ok);
  for (int k = 0; k < 8; ++k) {
    SCOPED_TRACE(std::string("m") + std::to_string(k + 1));
    const double mk = h.m[static_cast<std::size_t>(k)];
    const double step = 1e-5 * (mk != 0.0 ? std::abs(mk) : 1.0);
    auto plus = h.m, minus = h.m;
    plus[static_cast<std::size_t>(k)] += step;
    minus[static_cast<std::size_t>(k)] -= step;
    const PlaneResiduals rp = plane_residuals(plus, h.depth_sign, pts);
    const PlaneResiduals rm = plane_residuals(minus, h.depth_sign, pts);
    ASSERT_TRUE(rp.ok && rm.ok);
    const Eigen::VectorXd fd = (rp.r - rm.r) / (2.0 * step);
    const Eigen::VectorXd an = pr.J.col(k);
    const double tol = 1e-6 * (an.cwiseAbs().maxCoeff() + pr.r.cwiseAbs().maxCoeff() / std::max(std::abs(mk), 1.0));
    EXPECT_LT((fd - an).cwiseAbs().maxCoeff(), tol);

    // Eq. (11), the gradient of F, against a central difference of F itself.
    const double g_fd = (plane_error(plus, h.depth_sign, pts) - plane_error(minus, h.depth_sign, pts)) / (2.0 * step);
    const double g_an = plane_error_gradient(h.m, h.depth_sign, pts)(k);
    EXPECT_NEAR(g_fd, g_an, 1e-5 * (std::abs(g_an) + an.norm() * pr.r.norm()));
  }
}

TEST(CalibrationLm, ReprojectionJacobianMatchesCentralDifferences) {
  // Same step and tolerance rule as for eqs. (10)-(11) above.
  const auto pts = make_points(generic_homography(), 25, 0.5, 10);
  const PlaneHomography h = fit_linear(pts);
  const PlaneResiduals pr = image_residuals(h.m, h.depth_sign, pts);
  ASSERT_TRUE(pr.ok);
  for (int k = 0; k < 8; ++k) {
    SCOPED_TRACE(std::string("m") + std::to_string(k + 1));
    const double mk = h.m[static_cast<std::size_t>(k)];
    const double step = 1e-5 * (mk != 0.0 ? std::abs(mk) : 1.0);
    auto plus = h.m, minus = h.m;
    plus[static_cast<std::size_t>(k)] += step;
    minus[static_cast<std::size_t>(k)] -= step;
    const Eigen::VectorXd fd =
        (image_residuals(plus, h.depth_sign, pts).r - image_residuals(minus, h.depth_sign, pts).r) / (2.0 * step);
    const Eigen::VectorXd an = pr.J.col(k);
    const double tol = 1e-6 * (an.cwiseAbs().maxCoeff() + pr.r.cwiseAbs().maxCoeff() / std::max(std::abs(mk), 1.0));
    EXPECT_LT((fd - an).cwiseAbs().maxCoeff(), tol);
  }
}

TEST(CalibrationLm, ReprojectionObjectiveLowersTheReprojectionError) {
  const auto pts = make_points(true_homography(), 60, 0.7, 12);
  CalibrationOptions image;
  image.objective = RefineObjective::kReprojectionError;
  const CalibrationResult ri = calibrate(pts, image);
  const CalibrationResult rp = calibrate(pts, plane_fit());
  EXPECT_LT(ri.objective_lm, ri.objective_ls);
  EXPECT_NEAR(ri.objective_lm, 0.5 * ri.rms_px * ri.rms_px * 60, 1e-9 * ri.objective_lm);
  for (std::size_t i = 1; i < ri.f_history.size(); ++i) EXPECT_LT(ri.f_history[i], ri.f_history[i - 1]);
  EXPECT_LT(ri.rms_px, rp.rms_px);                  // each wins on its own objective
  EXPECT_LT(rp.rms_world_lm_m, ri.rms_world_lm_m);
}

// --- Errors in both: RefineObjective::kJoint ---

CalibrationOptions joint_fit(double sigma_px, double sigma_m) {
  CalibrationOptions o;
  o.objective = RefineObjective::kJoint;
  o.sigma = {sigma_px, sigma_m};
  return o;
}

// The 2n latent positions move the points off their measured ones: a case with noise on
// both sides, as noisy_run() makes it.
std::vector<Correspondence> doubly_noisy_points(int n, double sigma_px, double sigma_m, unsigned seed) {
  auto pts = make_points(true_homography(), n, sigma_px, seed);
  std::mt19937_64 rng(seed ^ 0x9e3779b97f4a7c15ULL);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (Correspondence& c : pts) {
    c.x += sigma_m * noise(rng);
    c.y += sigma_m * noise(rng);
  }
  return pts;
}

TEST(CalibrationJoint, JacobianMatchesCentralDifferences) {
  // Every column, m1..m8 and each latent x, y; steps and tolerance as for eqs. (10)-(11).
  const auto pts = doubly_noisy_points(12, 0.5, 0.004, 31);
  const PlaneHomography h = fit_linear(pts);
  std::vector<Eigen::Vector2d> latent;
  for (const Correspondence& c : pts) latent.emplace_back(c.x + 0.002, c.y - 0.003);
  std::vector<PointSigma> sig(pts.size(), PointSigma{0.5, 0.004});
  sig[3] = {0.2, 0.01};
  const PlaneResiduals pr = joint_residuals(h.m, h.depth_sign, latent, pts, sig);
  ASSERT_TRUE(pr.ok);
  ASSERT_EQ(pr.J.cols(), 8 + 2 * static_cast<long>(pts.size()));
  for (long k = 0; k < pr.J.cols(); ++k) {
    SCOPED_TRACE(std::string("column ") + std::to_string(k));
    auto mp = h.m, mm = h.m;
    auto lp = latent, lm = latent;
    double value = 0.0;
    if (k < 8) {
      value = h.m[static_cast<std::size_t>(k)];
    } else {
      value = latent[static_cast<std::size_t>((k - 8) / 2)]((k - 8) % 2);
    }
    const double step = 1e-5 * (value != 0.0 ? std::abs(value) : 1.0);
    if (k < 8) {
      mp[static_cast<std::size_t>(k)] += step;
      mm[static_cast<std::size_t>(k)] -= step;
    } else {
      lp[static_cast<std::size_t>((k - 8) / 2)]((k - 8) % 2) += step;
      lm[static_cast<std::size_t>((k - 8) / 2)]((k - 8) % 2) -= step;
    }
    const Eigen::VectorXd fd = (joint_residuals(mp, h.depth_sign, lp, pts, sig).r -
                                joint_residuals(mm, h.depth_sign, lm, pts, sig).r) /
                               (2.0 * step);
    const Eigen::VectorXd an = pr.J.col(k);
    const double tol = 1e-6 * (an.cwiseAbs().maxCoeff() + pr.r.cwiseAbs().maxCoeff() / std::max(std::abs(value), 1.0));
    EXPECT_LT((fd - an).cwiseAbs().maxCoeff(), tol);
  }
}

TEST(CalibrationJoint, EndsAtAStationaryPointOfItsObjective) {
  for (unsigned seed = 0; seed < 5; ++seed) {
    SCOPED_TRACE(std::string("seed ") + std::to_string(seed));
    const auto pts = doubly_noisy_points(30, 0.6, 0.004, 400 + seed);
    const CalibrationOptions o = joint_fit(0.6, 0.004);
    const CalibrationResult r = calibrate(pts, o);
    ASSERT_EQ(r.latent_positions.size(), pts.size());
    EXPECT_LT(r.objective_lm, r.objective_ls);
    for (std::size_t i = 1; i < r.f_history.size(); ++i) EXPECT_LT(r.f_history[i], r.f_history[i - 1]);
    const std::vector<PointSigma> sig(pts.size(), o.sigma);
    std::vector<Eigen::Vector2d> measured;
    for (const Correspondence& c : pts) measured.emplace_back(c.x, c.y);
    const PlaneResiduals at_start = joint_residuals(r.ls.m, r.ls.depth_sign, measured, pts, sig);
    const PlaneResiduals at_end = joint_residuals(r.lm.m, r.lm.depth_sign, r.latent_positions, pts, sig);
    ASSERT_TRUE(at_start.ok && at_end.ok);
    EXPECT_NEAR(0.5 * at_end.r.squaredNorm(), r.objective_lm, 1e-12 * r.objective_lm);
    // The gradient, each component scaled by its Jacobian column, falls by orders of magnitude.
    const Eigen::VectorXd col = at_end.J.colwise().norm().transpose();
    const Eigen::VectorXd g0 = (at_start.J.transpose() * at_start.r).cwiseQuotient(col);
    const Eigen::VectorXd g1 = (at_end.J.transpose() * at_end.r).cwiseQuotient(col);
    EXPECT_LT(g1.norm(), 1e-4 * g0.norm());
    // The latent positions sit between the measured ones and the truth: within a few sigma_m.
    for (std::size_t i = 0; i < pts.size(); ++i)
      EXPECT_LT((r.latent_positions[i] - measured[i]).norm(), 5 * 0.004 * std::sqrt(2.0));
  }
}

TEST(CalibrationJoint, ExactPositionsGiveTheReprojectionFitAndExactPixelsThePlaneFit) {
  const auto pts = doubly_noisy_points(40, 0.5, 0.004, 51);
  CalibrationOptions image;
  image.objective = RefineObjective::kReprojectionError;
  const CalibrationResult ri = calibrate(pts, image), rj0m = calibrate(pts, joint_fit(0.5, 0.0));
  const CalibrationResult rp = calibrate(pts, plane_fit()), rj0px = calibrate(pts, joint_fit(0.0, 0.004));
  // The same minimum, reached by another path: the stop rules (relative change in the
  // objective 1e-12) leave about 1e-6 of relative spread in m.
  EXPECT_LT(row_relative_error(rj0m.lm, ri.lm), 1e-6);
  EXPECT_LT(row_relative_error(rj0px.lm, rp.lm), 1e-6);
  // ... and neither is the fit with both sigmas stated (measured: 5e-2 away; 1e-8 and 6e-13 above).
  EXPECT_GT(row_relative_error(calibrate(pts, joint_fit(0.5, 0.004)).lm, ri.lm), 1e-4);
  // With exact pixels the latent positions are where the pixels put them (eq. (8)).
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const PlaneMeasurement pm = measure(rj0px.lm, pts[i].u, pts[i].v);
    ASSERT_TRUE(pm.ok);
    EXPECT_LT((pm.p_follower - rj0px.latent_positions[i]).norm(), 1e-12);
  }
}

TEST(CalibrationJoint, MeasuresTheAreaBetterThanEitherOneSidedFitWhenBothAreNoisy) {
  // 0.5 px and 4 mm, 10 points, the test camera: mean grid error over 100 calibrations
  // (docs/vision-calibration.md has the held-out table of lfsim_eval_calibration).
  // Measured with these seeds: joint 17.4 mm, plane 23.5 mm, image 23.4 mm.
  constexpr int kTrials = 100;
  CalibrationOptions image;
  image.objective = RefineObjective::kReprojectionError;
  const NoisyRun plane = noisy_run(10, 0.5, 0.004, kTrials, 700, plane_fit());
  const NoisyRun img = noisy_run(10, 0.5, 0.004, kTrials, 700, image);
  const NoisyRun joint = noisy_run(10, 0.5, 0.004, kTrials, 700, joint_fit(0.5, 0.004));
  EXPECT_LT(joint.lm_m, std::min(plane.lm_m, img.lm_m)) << joint.lm_m << " " << plane.lm_m << " " << img.lm_m;
}

TEST(CalibrationJoint, EachPointIsWeighedByItsOwnSigmas) {
  // One position recorded 20 cm off: stated as such it barely moves the fit; stated as
  // precise as the rest it drags the fit away (measured: 7.2 mm against 22.6 mm).
  auto pts = doubly_noisy_points(15, 0.3, 0.002, 61);
  pts[4].y += 0.2;
  CalibrationOptions stated = joint_fit(0.3, 0.002), naive = stated;
  stated.point_sigmas.assign(pts.size(), stated.sigma);
  stated.point_sigmas[4].m = 0.2;
  const double err_stated = grid_error_m(calibrate(pts, stated).lm, true_homography());
  const double err_naive = grid_error_m(calibrate(pts, naive).lm, true_homography());
  EXPECT_LT(err_stated, 0.5 * err_naive) << err_stated << " " << err_naive;
}

// --- Degenerate input ---

TEST(CalibrationDegenerate, FewerThanFourPoints) {
  const auto pts = make_points(true_homography(), 3, 0.0, 1);
  EXPECT_THAT(refusal(pts), HasSubstr("need at least 4 correspondences, got 3"));
  EXPECT_THAT(refusal({}), HasSubstr("got 0"));
}

TEST(CalibrationDegenerate, NanOrInfInAnyField) {
  const auto good = make_points(true_homography(), 6, 0.0, 1);
  const char* names[4] = {"x", "y", "u", "v"};
  for (int k = 0; k < 4; ++k) {
    for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                       -std::numeric_limits<double>::infinity()}) {
      SCOPED_TRACE(std::string(names[k]) + " = " + std::to_string(bad));
      auto pts = good;
      double* f[4] = {&pts[4].x, &pts[4].y, &pts[4].u, &pts[4].v};
      *f[k] = bad;
      EXPECT_THAT(refusal(pts), HasSubstr(std::string("point 5: ") + names[k] + " = "));
      EXPECT_THAT(refusal(pts), HasSubstr("not a finite number"));
    }
  }
}

TEST(CalibrationDegenerate, DuplicatesLeavingFewerThanFourDistinctPoints) {
  const auto base = make_points(true_homography(), 3, 0.0, 4);
  std::vector<Correspondence> pts = base;
  for (const auto& c : base) pts.push_back(c);
  pts.push_back({base[1].x + 1e-9, base[1].y, base[1].u, base[1].v});
  EXPECT_THAT(refusal(pts), HasSubstr("only 3 distinct plane points among 7"));
  // Distinct plane points that the camera puts on the same pixel are refused too.
  auto img = make_points(true_homography(), 5, 0.0, 4);
  img[3].u = img[0].u;
  img[3].v = img[0].v;
  img[4].u = img[1].u;
  img[4].v = img[1].v;
  EXPECT_THAT(refusal(img), HasSubstr("only 3 distinct image points among 5"));
  // Duplicates that still leave 4 distinct points are fine (weighted twice).
  auto four = make_points(true_homography(), 4, 0.0, 4);
  four.push_back(four[0]);
  EXPECT_NO_THROW(calibrate(four));
}

// The duplicate check at scale: thousands of repeats of a few points (each one counts
// once), and thousands of distinct points sharing one x (a vertical line: refused).
TEST(CalibrationDegenerate, DuplicateCheckAtScale) {
  const auto base = make_points(true_homography(), 9, 0.0, 4);
  std::vector<Correspondence> repeated;
  for (int i = 0; i < 20000; ++i) repeated.push_back(base[static_cast<std::size_t>(i % 3)]);
  EXPECT_THAT(refusal(repeated), HasSubstr("only 3 distinct plane points among 20000"));
  for (int i = 0; i < 20000; ++i) repeated.push_back(base[static_cast<std::size_t>(i % 9)]);
  EXPECT_NO_THROW(calibrate(repeated));
  std::vector<Correspondence> column;
  for (int i = 0; i < 5000; ++i) column.push_back({0.0, 0.5 + 1e-3 * i, 320.0, 400.0 - 0.05 * i});
  EXPECT_THAT(refusal(column), HasSubstr("all 5000 points lie on one line"));
}

TEST(CalibrationDegenerate, AllPointsOnOneLine) {
  const PlaneHomography h = true_homography();
  std::vector<Correspondence> pts;
  for (int i = 0; i < 10; ++i) {
    const double y = 0.4 + 0.15 * i, x = 0.1 * y - 0.05;
    const Eigen::Vector2d uv = h.project(x, y);
    pts.push_back({x, y, uv.x(), uv.y()});
  }
  EXPECT_THAT(refusal(pts), HasSubstr("all 10 points lie on one line in the plane"));
  // Collinear in the image only (inconsistent with any camera, refused all the same).
  auto img = make_points(h, 8, 0.0, 8);
  for (std::size_t i = 0; i < img.size(); ++i) {
    img[i].u = 100.0 + 10.0 * static_cast<double>(i);
    img[i].v = 200.0 + 5.0 * static_cast<double>(i);
  }
  EXPECT_THAT(refusal(img), HasSubstr("all 8 points lie on one line in the image"));
}

TEST(CalibrationDegenerate, FourPointsWithThreeCollinear) {
  const PlaneHomography h = true_homography();
  const double xy[4][2] = {{-0.2, 0.5}, {0.0, 1.0}, {0.2, 1.5}, {0.3, 0.6}};  // first three collinear
  std::vector<Correspondence> pts;
  for (const auto& p : xy) {
    const Eigen::Vector2d uv = h.project(p[0], p[1]);
    pts.push_back({p[0], p[1], uv.x(), uv.y()});
  }
  EXPECT_THAT(refusal(pts), HasSubstr("points 1, 2 and 3 lie on one line in the plane"));
}

TEST(CalibrationDegenerate, NearRankDeficientSystem) {
  // Six points, five of them on one line (to 1e-11 m) and one off it: the spread test
  // passes but the homography is not determined; the condition number catches it.
  const PlaneHomography h = true_homography();
  std::vector<Correspondence> pts;
  for (int i = 0; i < 5; ++i) {
    const double y = 0.5 + 0.3 * i, x = -0.1 + 0.05 * i + (i == 2 ? 1e-11 : 0.0);
    const Eigen::Vector2d uv = h.project(x, y);
    pts.push_back({x, y, uv.x(), uv.y()});
  }
  const Eigen::Vector2d uv = h.project(0.3, 0.8);
  pts.push_back({0.3, 0.8, uv.x(), uv.y()});
  EXPECT_THAT(refusal(pts), HasSubstr("(nearly) degenerate"));
  EXPECT_THAT(refusal(pts), HasSubstr("condition number"));
  // Exactly on the line (rank-deficient, not just nearly): refused the same way.
  pts[2].x -= 1e-11;
  pts[2].u = h.project(pts[2].x, pts[2].y).x();
  EXPECT_THAT(refusal(pts), HasSubstr("(nearly) degenerate"));
}

TEST(CalibrationDegenerate, PlaneOriginOnTheFocalPlane) {
  // A level camera straight above the plane origin: the origin projects to infinity
  // and no homography with m9 = 1 exists. Built directly, since plane_homography_from_pinhole()
  // refuses this camera too.
  PinholeCamera cam = follower_camera(0.0);
  EXPECT_THROW(plane_homography_from_pinhole(cam, kPlaneHeightM), std::invalid_argument);
  Eigen::Matrix3d K;
  K << cam.fx, 0, cam.cx, 0, cam.fy, cam.cy, 0, 0, 1;
  Eigen::Matrix3d Rt;
  Rt.col(0) = cam.R_camera_follower.col(0);
  Rt.col(1) = cam.R_camera_follower.col(1);
  Rt.col(2) = cam.R_camera_follower * (Eigen::Vector3d(0, 0, kPlaneHeightM) - cam.p_follower_camera);
  const Eigen::Matrix3d H = K * Rt;
  std::vector<Correspondence> pts;
  for (const Correspondence& c : make_points(true_homography(), 12, 0.0, 3)) {
    const Eigen::Vector3d q = H * Eigen::Vector3d(c.x, c.y, 1.0);
    pts.push_back({c.x, c.y, q.x() / q.z(), q.y() / q.z()});
  }
  EXPECT_THAT(refusal(pts), HasSubstr("plane origin (0, 0) lies on or near the camera's focal plane"));
}

TEST(CalibrationDegenerate, BadOptions) {
  const auto pts = make_points(true_homography(), 6, 0.0, 1);
  CalibrationOptions o;
  o.lambda_up = 0.5;
  EXPECT_THAT(refusal(pts, o), HasSubstr("calibration options"));
  EXPECT_THAT(refusal(pts, joint_fit(0.0, 0.0)), HasSubstr("point 1: sigma_px 0 px and sigma_m 0 m"));
  EXPECT_THAT(refusal(pts, joint_fit(-1.0, 0.004)), HasSubstr("each must be finite and >= 0"));
  EXPECT_THAT(refusal(pts, joint_fit(std::nan(""), 0.004)), HasSubstr("each must be finite"));
  CalibrationOptions short_list = joint_fit(0.5, 0.004);
  short_list.point_sigmas.resize(3);
  EXPECT_THAT(refusal(pts, short_list), HasSubstr("3 point sigmas for 6 correspondences"));
}

}  // namespace
}  // namespace lfsim::vision
