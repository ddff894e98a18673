// RelativeTracker: exact ego-motion, Jacobians against finite differences, filter
// consistency (NEES/NIS) on data drawn from the filter's own model, gating.
#include "lfsim/control/tracker.hpp"

#include "control/kinematic_harness.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include <cmath>
#include <random>
#include <stdexcept>
#include <vector>

namespace lfsim::control {
namespace {

// (sigma_x n_x, sigma_y n_y) from two draws of `n01`, n_y drawn first: the order these
// cases were measured in (two calls in one argument list run in an unspecified order, and
// compilers differ).
Eigen::Vector2d normal2(std::normal_distribution<double>& n01, std::mt19937_64& rng, const Eigen::Vector2d& sigma) {
  const double y = n01(rng), x = n01(rng);
  return {sigma.x() * x, sigma.y() * y};
}

constexpr double kFront = 0.15;  // m, pivot to F origin used throughout

// Fine RK4 integration of a unicycle: independent of the closed form under test.
lfsim::Pose2 integrate_rk4(lfsim::Pose2 p, const lfsim::Twist2& u, double dt, int n) {
  const double h = dt / n;
  auto f = [&](double th) {
    return Eigen::Vector3d(u.v * std::cos(th), u.v * std::sin(th), u.omega);
  };
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d k1 = f(p.theta);
    const Eigen::Vector3d k2 = f(p.theta + 0.5 * h * k1.z());
    const Eigen::Vector3d k3 = f(p.theta + 0.5 * h * k2.z());
    const Eigen::Vector3d k4 = f(p.theta + h * k3.z());
    const Eigen::Vector3d d = h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    p.x += d.x();
    p.y += d.y();
    p.theta += d.z();
  }
  return p;
}

Eigen::Vector2d world_vector_in_follower(const lfsim::Pose2& f, const Eigen::Vector2d& w) {
  const Eigen::Vector2d fwd(std::cos(f.theta), std::sin(f.theta));
  const Eigen::Vector2d right(fwd.y(), -fwd.x());
  return {w.dot(right), w.dot(fwd)};
}

struct TwistCase {
  const char* name;
  lfsim::Twist2 u;
};

const std::vector<TwistCase> kTwists = {
    {"straight", {0.4, 0.0}},
    {"spin in place", {0.0, 1.3}},
    {"left arc", {0.3, 0.8}},
    {"right arc", {0.5, -1.1}},
    {"tiny omega", {0.4, 1e-7}},
    {"reverse arc", {-0.2, 0.6}},
    {"phi at series edge", {0.3, 0.03}},  // phi = 1e-3 at dt = 1/30
};

TEST(EgoMotion, StaticLeaderMatchesExactGeometryWithoutMeasurements) {
  // Exactness of the prediction: with no noise and no measurement, a static leader's
  // predicted position must follow the true geometry as the follower drives.
  constexpr double kTolM = 1e-9;  // RK4 at 2000 substeps/step is exact to ~1e-13 m
  const Eigen::Vector2d leader_w(1.2, 0.7);
  for (const TwistCase& c : kTwists) {
    SCOPED_TRACE(c.name);
    TrackerConfig cfg;
    cfg.sigma_a = 0.0;
    cfg.odom_sigma_v = 0.0;
    cfg.odom_sigma_omega = 0.0;
    cfg.pivot_to_front_m = kFront;
    RelativeTracker tr(cfg);
    lfsim::Pose2 f{0.1, -0.2, 0.3};
    const double dt = 1.0 / 30.0;
    tr.initialize(0.0, lfsim::world_to_follower(f, kFront, leader_w),
                  Eigen::Matrix2d::Identity() * 1e-6);
    // The initial velocity is exactly zero (a static leader), so the prior's spread is
    // irrelevant to the mean.
    for (int k = 1; k <= 45; ++k) {
      // Vary the twist a little each step: the model holds it constant per step only.
      const lfsim::Twist2 u{c.u.v * (1.0 + 0.1 * std::sin(k)), c.u.omega * (1.0 + 0.1 * std::cos(k))};
      f = integrate_rk4(f, u, dt, 2000);
      tr.predict(k * dt, u);
      const Eigen::Vector2d expect = lfsim::world_to_follower(f, kFront, leader_w);
      ASSERT_NEAR(tr.position().x(), expect.x(), kTolM) << "step " << k;
      ASSERT_NEAR(tr.position().y(), expect.y(), kTolM) << "step " << k;
      ASSERT_NEAR(tr.velocity().norm(), 0.0, 1e-15);
    }
  }
}

TEST(EgoMotion, MovingLeaderPositionAndVelocityMatchExactGeometry) {
  constexpr double kTolM = 1e-9;
  const Eigen::Vector2d V_w(0.25, -0.15);  // leader ground velocity in W
  for (const TwistCase& c : kTwists) {
    SCOPED_TRACE(c.name);
    lfsim::Pose2 f{0.0, 0.0, -0.4};
    Eigen::Vector2d leader_w(0.5, 0.9);
    Vector4d x;
    x << lfsim::world_to_follower(f, kFront, leader_w), world_vector_in_follower(f, V_w);
    const double dt = 0.05;
    for (int k = 1; k <= 40; ++k) {
      f = integrate_rk4(f, c.u, dt, 2000);
      leader_w += V_w * dt;
      x = predict_state(x, c.u, dt, kFront);
      const Eigen::Vector2d p = lfsim::world_to_follower(f, kFront, leader_w);
      const Eigen::Vector2d V = world_vector_in_follower(f, V_w);
      ASSERT_NEAR((x.head<2>() - p).norm(), 0.0, kTolM) << "step " << k;
      ASSERT_NEAR((x.tail<2>() - V).norm(), 0.0, kTolM) << "step " << k;
    }
  }
}

TEST(EgoMotion, JacobiansMatchCentralDifferences) {
  // Central differences have truncation error ~h^2 f''' and rounding ~eps/h: with
  // h = 1e-6 both stay below 1e-9 for these magnitudes.
  constexpr double kH = 1e-6;
  constexpr double kTol = 1e-8;
  Vector4d x;
  x << 0.3, 0.8, -0.2, 0.4;
  for (const double dt : {1.0 / 30.0, 0.3}) {
    for (const TwistCase& c : kTwists) {
      SCOPED_TRACE(std::string(c.name) + " dt=" + std::to_string(dt));
      Matrix4d Fx;
      Matrix42d Fu;
      predict_state(x, c.u, dt, kFront, &Fx, &Fu);
      for (int j = 0; j < 2; ++j) {
        lfsim::Twist2 up = c.u, um = c.u;
        (j == 0 ? up.v : up.omega) += kH;
        (j == 0 ? um.v : um.omega) -= kH;
        const Vector4d fd =
            (predict_state(x, up, dt, kFront) - predict_state(x, um, dt, kFront)) / (2 * kH);
        for (int i = 0; i < 4; ++i)
          EXPECT_NEAR(Fu(i, j), fd(i), kTol) << "d x" << i << " / d u" << j;
      }
      for (int j = 0; j < 4; ++j) {
        Vector4d xp = x, xm = x;
        xp(j) += kH;
        xm(j) -= kH;
        const Vector4d fd =
            (predict_state(xp, c.u, dt, kFront) - predict_state(xm, c.u, dt, kFront)) / (2 * kH);
        for (int i = 0; i < 4; ++i)
          EXPECT_NEAR(Fx(i, j), fd(i), kTol) << "d x" << i << " / d x" << j;
      }
    }
  }
}

TEST(EgoMotion, SeriesAndClosedFormAgreeAtTheSwitch) {
  // |phi| = 1e-3 switches between the two forms: both sides must agree to rounding.
  // The closed form of dS/dphi = (phi cos phi - sin phi) / phi^2 cancels to ~eps/phi^2
  // absolute at the switch, so the derivatives agree to ~1e-11, the values far closer.
  const double dt = 1.0;
  const EgoMotion below = ego_motion({0.5, 1e-3 * (1 - 1e-12)}, dt, kFront);
  const EgoMotion above = ego_motion({0.5, 1e-3 * (1 + 1e-12)}, dt, kFront);
  EXPECT_NEAR((below.origin_old - above.origin_old).norm(), 0.0, 1e-14);
  EXPECT_NEAR((below.d_origin_d_twist - above.d_origin_d_twist).norm(), 0.0, 2e-11);
}

TEST(Chi2, TwoDofThresholdMatchesTables) {
  EXPECT_NEAR(chi2_2dof_threshold(0.95), 5.991, 1e-3);
  EXPECT_NEAR(chi2_2dof_threshold(0.99), 9.210, 1e-3);
  EXPECT_NEAR(chi2_2dof_threshold(0.999), 13.816, 1e-3);
  EXPECT_THROW(chi2_2dof_threshold(1.0), std::invalid_argument);
  EXPECT_THROW(chi2_2dof_threshold(0.0), std::invalid_argument);
}

// Monte-Carlo truth drawn from the filter's own model: leader acceleration constant
// over each step with std sigma_a per axis, initial velocity from the prior, odometry
// twist error with the random-walk density, measurement noise with covariance R.
struct Consistency {
  double nees_sum = 0.0;  // final-step NEES summed over runs
  double nis_sum = 0.0;   // all NIS (after initialisation) summed over runs and steps
  int nis_count = 0;
  Vector4d err_sum = Vector4d::Zero();
  Vector4d var_sum = Vector4d::Zero();  // sum of the filter's variances at the final step
};

Consistency monte_carlo(int runs, int steps, std::uint64_t seed) {
  TrackerConfig cfg;
  cfg.sigma_a = 0.8;
  cfg.odom_sigma_v = 0.01;
  cfg.odom_sigma_omega = 0.02;
  cfg.init_velocity_std = 0.4;
  cfg.gate_probability = 1.0 - 1e-12;  // no gating: it would truncate the NIS statistics
  cfg.max_gate_rejections = 0;
  cfg.pivot_to_front_m = kFront;
  const double dt = 1.0 / 30.0;
  Eigen::Matrix2d R;
  R << 4e-4, 1e-4, 1e-4, 2.5e-4;
  const Eigen::Matrix2d LR = R.llt().matrixL();
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n01(0.0, 1.0);
  Consistency out;
  for (int run = 0; run < runs; ++run) {
    RelativeTracker tr(cfg);
    lfsim::Pose2 f{0.0, 0.0, 0.0};
    Eigen::Vector2d L = lfsim::follower_to_world(f, kFront, normal2(n01, rng, {0.2, 0.2}) + Eigen::Vector2d(0.0, 0.9));
    Eigen::Vector2d V = normal2(n01, rng, {cfg.init_velocity_std, cfg.init_velocity_std});
    auto measure = [&] {
      const Eigen::Vector2d p = lfsim::world_to_follower(f, kFront, L);
      return Eigen::Vector2d(p + LR * normal2(n01, rng, {1.0, 1.0}));
    };
    tr.predict(0.0, {0.0, 0.0});
    tr.update(measure(), R);
    for (int k = 1; k <= steps; ++k) {
      const lfsim::Twist2 reported{0.3 + 0.1 * std::sin(0.1 * k), 0.5 * std::cos(0.05 * k)};
      const lfsim::Twist2 driven{reported.v + cfg.odom_sigma_v / std::sqrt(dt) * n01(rng),
                               reported.omega + cfg.odom_sigma_omega / std::sqrt(dt) * n01(rng)};
      const Eigen::Vector2d a = normal2(n01, rng, {cfg.sigma_a, cfg.sigma_a});
      L += V * dt + 0.5 * a * dt * dt;
      V += a * dt;
      f = testing::drive(f, driven, dt);
      tr.predict(k * dt, reported);
      const UpdateResult u = tr.update(measure(), R);
      out.nis_sum += u.nis;
      ++out.nis_count;
    }
    Vector4d truth;
    truth << lfsim::world_to_follower(f, kFront, L), world_vector_in_follower(f, V);
    const Vector4d e = truth - tr.state();
    out.nees_sum += e.dot(tr.covariance().llt().solve(e));
    out.err_sum += e;
    out.var_sum += tr.covariance().diagonal();
  }
  return out;
}

TEST(RelativeTracker, NeesAndNisAreConsistentOnModelData) {
  // Sum of M final-step NEES ~ chi2(4M); the innovations of a consistent filter are
  // white, so the sum of all N NIS ~ chi2(2N). Each check allows k = 4.5 standard
  // deviations of the chi-square sum: with the normal approximation (skew < 0.1 at
  // these dof) the two-sided false-failure rate is about 7e-6 per check for an
  // arbitrary seed (the seed is fixed, so the outcome is deterministic).
  constexpr int kRuns = 300;
  constexpr int kSteps = 60;
  constexpr double kSigmas = 4.5;
  const Consistency c = monte_carlo(kRuns, kSteps, 20261212);
  const double nees_dof = 4.0 * kRuns;
  EXPECT_NEAR(c.nees_sum, nees_dof, kSigmas * std::sqrt(2.0 * nees_dof))
      << "mean NEES " << c.nees_sum / kRuns << " (expected 4)";
  const double nis_dof = 2.0 * c.nis_count;
  EXPECT_NEAR(c.nis_sum, nis_dof, kSigmas * std::sqrt(2.0 * nis_dof))
      << "mean NIS " << c.nis_sum / c.nis_count << " (expected 2)";
  RecordProperty("mean_nees", std::to_string(c.nees_sum / kRuns));
  RecordProperty("mean_nis", std::to_string(c.nis_sum / c.nis_count));
  // Unbiased: the mean error per state within kSigmas standard errors.
  for (int i = 0; i < 4; ++i) {
    const double se = std::sqrt(c.var_sum(i) / kRuns) / std::sqrt(static_cast<double>(kRuns));
    EXPECT_NEAR(c.err_sum(i) / kRuns, 0.0, kSigmas * se) << "state " << i;
  }
}

TEST(RelativeTracker, ConvergesAndSmoothsBelowMeasurementNoise) {
  // Constant-velocity leader, follower on an arc: after 5 s the filter's velocity is
  // close to the truth and its position error is below the raw measurement noise.
  TrackerConfig cfg;
  cfg.sigma_a = 0.2;
  cfg.pivot_to_front_m = kFront;
  RelativeTracker tr(cfg);
  const double sigma = 0.02;
  const Eigen::Matrix2d R = Eigen::Matrix2d::Identity() * sigma * sigma;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n01(0.0, 1.0);
  lfsim::Pose2 f{0, 0, 0};
  Eigen::Vector2d L(1.0, 0.2);  // in W: ahead and to the left of the follower
  const Eigen::Vector2d V(0.3, 0.1);
  const double dt = 1.0 / 30.0;
  double sq_err = 0.0;
  int n = 0;
  for (int k = 0; k <= 300; ++k) {
    const lfsim::Twist2 u{0.3, 0.2};
    if (k > 0) {
      L += V * dt;
      f = testing::drive(f, u, dt);
    }
    tr.predict(k * dt, u);
    const Eigen::Vector2d p = lfsim::world_to_follower(f, kFront, L);
    tr.update(p + sigma * normal2(n01, rng, {1.0, 1.0}), R);
    if (k >= 150) {
      sq_err += (tr.position() - p).squaredNorm() / 2.0;
      ++n;
    }
  }
  EXPECT_LT(std::sqrt(sq_err / n), 0.5 * sigma);
  EXPECT_LT((tr.velocity() - world_vector_in_follower(f, V)).norm(), 0.05);
  EXPECT_EQ(tr.rejected(), 0);
  EXPECT_EQ(tr.accepted(), 300);
}

TEST(RelativeTracker, GateRejectsGrossOutlierAndCountsIt) {
  TrackerConfig cfg;
  cfg.pivot_to_front_m = kFront;
  RelativeTracker tr(cfg);
  const Eigen::Matrix2d R = Eigen::Matrix2d::Identity() * 1e-4;
  const Eigen::Vector2d p(0.1, 0.6);
  for (int k = 0; k < 30; ++k) {
    tr.predict(k / 30.0, {0.0, 0.0});
    tr.update(p, R);
  }
  const Vector4d before = tr.state();
  tr.predict(1.0, {0.0, 0.0});
  const UpdateResult bad = tr.update(p + Eigen::Vector2d(0.0, 1.0), R);
  EXPECT_EQ(bad.outcome, UpdateOutcome::kRejected);
  EXPECT_GT(bad.nis, tr.gate_threshold());
  EXPECT_EQ(tr.rejected(), 1);
  EXPECT_NEAR((tr.state() - before).norm(), 0.0, 1e-12);  // static leader, no motion
  EXPECT_NEAR(tr.time_since_update(), 1.0 - 29.0 / 30.0, 1e-12);
  tr.predict(1.0 + 1.0 / 30.0, {0.0, 0.0});
  const UpdateResult good = tr.update(p + Eigen::Vector2d(0.005, -0.005), R);
  EXPECT_EQ(good.outcome, UpdateOutcome::kAccepted);
  EXPECT_LT(good.nis, tr.gate_threshold());
  EXPECT_EQ(tr.consecutive_rejections(), 0);
  EXPECT_DOUBLE_EQ(tr.time_since_update(), 0.0);
}

TEST(RelativeTracker, PersistentRejectionsReinitialiseOnTheMeasurement) {
  TrackerConfig cfg;
  cfg.max_gate_rejections = 5;
  RelativeTracker tr(cfg);
  const Eigen::Matrix2d R = Eigen::Matrix2d::Identity() * 1e-4;
  for (int k = 0; k < 30; ++k) {
    tr.predict(k / 30.0, {0.0, 0.0});
    tr.update({0.0, 0.6}, R);
  }
  const Eigen::Vector2d moved(0.8, 1.5);
  for (int k = 0; k < 4; ++k) {
    tr.predict(1.0 + k / 30.0, {0.0, 0.0});
    EXPECT_EQ(tr.update(moved, R).outcome, UpdateOutcome::kRejected);
  }
  tr.predict(1.0 + 4 / 30.0, {0.0, 0.0});
  EXPECT_EQ(tr.update(moved, R).outcome, UpdateOutcome::kReinitialized);
  EXPECT_EQ(tr.reinitializations(), 1);
  EXPECT_NEAR((tr.position() - moved).norm(), 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(tr.velocity().norm(), 0.0);
}

TEST(RelativeTracker, BadInputThrows) {
  RelativeTracker tr;
  tr.predict(1.0, {0.0, 0.0});
  tr.update({0.0, 0.6}, Eigen::Matrix2d::Identity() * 1e-4);
  EXPECT_THROW(tr.predict(0.5, {0.0, 0.0}), std::invalid_argument);
  EXPECT_THROW(tr.update({NAN, 0.6}, Eigen::Matrix2d::Identity() * 1e-4), std::invalid_argument);
  Eigen::Matrix2d not_pd;
  not_pd << 1e-4, 2e-4, 2e-4, 1e-4;
  EXPECT_THROW(tr.update({0.0, 0.6}, not_pd), std::invalid_argument);
  Eigen::Matrix2d asym;
  asym << 1e-4, 1e-5, 0.0, 1e-4;
  EXPECT_THROW(tr.update({0.0, 0.6}, asym), std::invalid_argument);
  TrackerConfig bad;
  bad.gate_probability = 1.0;
  try {
    RelativeTracker t2(bad);
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("gate_probability"), std::string::npos) << e.what();
  }
}

TEST(RelativeTracker, CovarianceGrowsWhileCoasting) {
  RelativeTracker tr;
  tr.predict(0.0, {0.0, 0.0});
  tr.update({0.0, 0.6}, Eigen::Matrix2d::Identity() * 1e-4);
  double prev = tr.covariance().trace();
  for (int k = 1; k <= 60; ++k) {
    tr.predict(k / 30.0, {0.2, 0.3});
    ASSERT_GT(tr.covariance().trace(), prev);
    prev = tr.covariance().trace();
  }
  EXPECT_NEAR(tr.time_since_update(), 2.0, 1e-12);
  EXPECT_EQ(tr.covariance().llt().info(), Eigen::Success);
}

}  // namespace
}  // namespace lfsim::control
