#include "lfsim/control/tracker.hpp"

#include <Eigen/Cholesky>
#include <Eigen/LU>  // determinant() is declared in Core and defined here

#include <cmath>
#include <stdexcept>
#include <string>

namespace lfsim::control {
namespace {

// Below this |phi| the closed forms lose digits to cancellation; the series, truncated
// after the phi^4 terms, are then exact to well below 1e-18.
constexpr double kSeriesPhi = 1e-3;

// S(phi) = sin(phi)/phi and C(phi) = (1 - cos(phi))/phi, with their derivatives: the
// pivot of a unicycle turning by phi over a path of length s moves s*S forward and
// s*C to the left.
struct ArcFactors {
  double S, C, dS, dC;
};

ArcFactors arc_factors(double phi) {
  if (std::abs(phi) < kSeriesPhi) {
    const double p2 = phi * phi;
    return {1.0 - p2 / 6.0 + p2 * p2 / 120.0, phi / 2.0 - phi * p2 / 24.0 + phi * p2 * p2 / 720.0,
            -phi / 3.0 + phi * p2 / 30.0, 0.5 - p2 / 8.0 + p2 * p2 / 144.0};
  }
  const double s = std::sin(phi), c = std::cos(phi);
  return {s / phi, (1.0 - c) / phi, (phi * c - s) / (phi * phi),
          (phi * s - (1.0 - c)) / (phi * phi)};
}

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("tracker config: " + what);
}

}  // namespace

void validate(const TrackerConfig& c) {
  require(std::isfinite(c.sigma_a) && c.sigma_a >= 0.0,
          "sigma_a = " + std::to_string(c.sigma_a) + " (allowed >= 0 m/s^2)");
  require(std::isfinite(c.pivot_to_front_m) && c.pivot_to_front_m >= 0.0,
          "pivot_to_front_m = " + std::to_string(c.pivot_to_front_m) + " (allowed >= 0 m)");
  require(std::isfinite(c.odom_sigma_v) && c.odom_sigma_v >= 0.0,
          "odom_sigma_v = " + std::to_string(c.odom_sigma_v) + " (allowed >= 0)");
  require(std::isfinite(c.odom_sigma_omega) && c.odom_sigma_omega >= 0.0,
          "odom_sigma_omega = " + std::to_string(c.odom_sigma_omega) + " (allowed >= 0)");
  require(std::isfinite(c.init_velocity_std) && c.init_velocity_std > 0.0,
          "init_velocity_std = " + std::to_string(c.init_velocity_std) + " (allowed > 0 m/s)");
  require(c.gate_probability > 0.0 && c.gate_probability < 1.0,
          "gate_probability = " + std::to_string(c.gate_probability) + " (allowed in (0, 1))");
  require(c.max_gate_rejections >= 0,
          "max_gate_rejections = " + std::to_string(c.max_gate_rejections) + " (allowed >= 0)");
}

double chi2_2dof_threshold(double p) {
  if (!(p > 0.0 && p < 1.0)) {
    throw std::invalid_argument("chi2_2dof_threshold: p = " + std::to_string(p) +
                                " (allowed in (0, 1))");
  }
  return -2.0 * std::log1p(-p);
}

EgoMotion ego_motion(const lfsim::Twist2& twist, double dt, double d) {
  // In old-F coordinates (X right, Y forward) the pivot starts at (0, -d). A unicycle
  // with constant (v, omega) moves its pivot by s*S(phi) forward and s*C(phi) left,
  // s = v dt, phi = omega dt, and turns its axes by phi counter-clockwise; the new
  // origin is the new pivot plus d along the new forward axis (-sin phi, cos phi).
  const double phi = twist.omega * dt;
  const double s = twist.v * dt;
  const ArcFactors k = arc_factors(phi);
  const double sp = std::sin(phi), cp = std::cos(phi);
  EgoMotion m;
  m.phi = phi;
  m.origin_old = {-s * k.C - d * sp, s * k.S - d + d * cp};
  // A vector with old-F components w has new-F components R(phi)^T w.
  m.R_new_old << cp, sp, -sp, cp;
  m.d_origin_d_twist.col(0) = Eigen::Vector2d(-dt * k.C, dt * k.S);
  m.d_origin_d_twist.col(1) = dt * Eigen::Vector2d(-s * k.dC - d * cp, s * k.dS - d * sp);
  m.dR_new_old_d_omega << -sp, cp, -cp, -sp;
  m.dR_new_old_d_omega *= dt;
  return m;
}

Vector4d predict_state(const Vector4d& x, const lfsim::Twist2& twist, double dt, double d,
                       Matrix4d* F_x, Matrix42d* F_u) {
  const EgoMotion m = ego_motion(twist, dt, d);
  const Eigen::Vector2d p0 = x.head<2>(), V0 = x.tail<2>();
  const Eigen::Vector2d q = p0 + V0 * dt - m.origin_old;
  Vector4d out;
  out.head<2>() = m.R_new_old * q;
  out.tail<2>() = m.R_new_old * V0;
  if (F_x != nullptr) {
    F_x->setZero();
    F_x->block<2, 2>(0, 0) = m.R_new_old;
    F_x->block<2, 2>(0, 2) = m.R_new_old * dt;
    F_x->block<2, 2>(2, 2) = m.R_new_old;
  }
  if (F_u != nullptr) {
    F_u->setZero();
    F_u->block<2, 1>(0, 0) = -m.R_new_old * m.d_origin_d_twist.col(0);
    F_u->block<2, 1>(0, 1) = m.dR_new_old_d_omega * q - m.R_new_old * m.d_origin_d_twist.col(1);
    F_u->block<2, 1>(2, 1) = m.dR_new_old_d_omega * V0;
  }
  return out;
}

Matrix4d process_noise(double sigma_a, double dt) {
  const double q = sigma_a * sigma_a;
  const double dt2 = dt * dt;
  Matrix4d Q = Matrix4d::Zero();
  Q.block<2, 2>(0, 0).diagonal().setConstant(q * dt2 * dt2 / 4.0);
  Q.block<2, 2>(0, 2).diagonal().setConstant(q * dt2 * dt / 2.0);
  Q.block<2, 2>(2, 0).diagonal().setConstant(q * dt2 * dt / 2.0);
  Q.block<2, 2>(2, 2).diagonal().setConstant(q * dt2);
  return Q;
}

RelativeTracker::RelativeTracker(const TrackerConfig& config) : config_(config) {
  validate(config_);
  gate_ = chi2_2dof_threshold(config_.gate_probability);
}

void RelativeTracker::reset() {
  initialized_ = false;
  x_.setZero();
  P_.setIdentity();
  t_update_ = t_;
  consecutive_rejections_ = 0;
}

void RelativeTracker::initialize(double t, const Eigen::Vector2d& z, const Eigen::Matrix2d& R) {
  if (!z.allFinite()) throw std::invalid_argument("RelativeTracker: measurement is not finite");
  x_ << z, 0.0, 0.0;
  P_.setZero();
  P_.block<2, 2>(0, 0) = R;
  P_.block<2, 2>(2, 2).diagonal().setConstant(config_.init_velocity_std *
                                              config_.init_velocity_std);
  t_ = t;
  t_update_ = t;
  clock_started_ = true;
  initialized_ = true;
  consecutive_rejections_ = 0;
}

void RelativeTracker::predict(double t, const lfsim::Twist2& twist) {
  if (!std::isfinite(t) || !std::isfinite(twist.v) || !std::isfinite(twist.omega)) {
    throw std::invalid_argument("RelativeTracker::predict: time or twist is not finite");
  }
  if (!clock_started_) {
    t_ = t;
    t_update_ = t;
    clock_started_ = true;
    return;
  }
  const double dt = t - t_;
  if (dt < 0.0) {
    throw std::invalid_argument("RelativeTracker::predict: time goes backwards (t = " +
                                std::to_string(t) + " s < " + std::to_string(t_) + " s)");
  }
  t_ = t;
  if (!initialized_ || dt == 0.0) return;
  Matrix4d F;
  Matrix42d G;
  x_ = predict_state(x_, twist, dt, config_.pivot_to_front_m, &F, &G);
  // Odometry error as a random walk: the step-mean twist error has covariance
  // diag(sigma_v^2, sigma_omega^2) / dt, so the pose error variance grows as dt.
  const Eigen::Vector2d odom_var(config_.odom_sigma_v * config_.odom_sigma_v / dt,
                                 config_.odom_sigma_omega * config_.odom_sigma_omega / dt);
  P_ = F * P_ * F.transpose() + process_noise(config_.sigma_a, dt) +
       G * odom_var.asDiagonal() * G.transpose();
  P_ = 0.5 * (P_ + P_.transpose());
}

UpdateResult RelativeTracker::update(const Eigen::Vector2d& z, const Eigen::Matrix2d& R) {
  if (!z.allFinite())
    throw std::invalid_argument("RelativeTracker::update: measurement is not finite");
  if (!R.allFinite() ||
      std::abs(R(0, 1) - R(1, 0)) > 1e-12 * (std::abs(R(0, 0)) + std::abs(R(1, 1))) ||
      R.llt().info() != Eigen::Success || R(0, 0) <= 0.0 || R(1, 1) <= 0.0 ||
      R.determinant() <= 0.0) {
    throw std::invalid_argument(
        "RelativeTracker::update: measurement covariance is not symmetric positive definite");
  }
  if (!initialized_) {
    initialize(clock_started_ ? t_ : 0.0, z, R);
    return {UpdateOutcome::kInitialized, 0.0};
  }
  const Eigen::Vector2d nu = z - x_.head<2>();
  const Eigen::Matrix2d S = P_.block<2, 2>(0, 0) + R;
  const Eigen::LLT<Eigen::Matrix2d> llt(S);
  const double nis = nu.dot(llt.solve(nu));
  if (!(nis <= gate_)) {
    ++rejected_;
    ++consecutive_rejections_;
    if (config_.max_gate_rejections > 0 && consecutive_rejections_ >= config_.max_gate_rejections) {
      ++reinitializations_;
      initialize(t_, z, R);
      return {UpdateOutcome::kReinitialized, nis};
    }
    return {UpdateOutcome::kRejected, nis};
  }
  // K = P H^T S^-1 with H = [I 0]; Joseph form keeps P symmetric positive definite.
  const Eigen::Matrix<double, 4, 2> PHt = P_.block<4, 2>(0, 0);
  const Eigen::Matrix<double, 4, 2> K = llt.solve(PHt.transpose()).transpose();
  x_ += K * nu;
  Matrix4d IKH = Matrix4d::Identity();
  IKH.block<4, 2>(0, 0) -= K;
  P_ = IKH * P_ * IKH.transpose() + K * R * K.transpose();
  P_ = 0.5 * (P_ + P_.transpose());
  t_update_ = t_;
  ++accepted_;
  consecutive_rejections_ = 0;
  return {UpdateOutcome::kAccepted, nis};
}

}  // namespace lfsim::control
