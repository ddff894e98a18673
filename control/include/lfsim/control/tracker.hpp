// RelativeTracker: a constant-velocity Kalman filter on the leader's position relative
// to the follower, in the follower frame F (control/core/include/lfsim/core/frames.hpp: origin at
// the follower's front centre, X right, Y forward). Model and derivations: docs/control.md.
//
// State x = (X, Y, VX, VY): the identifier centre in F, and the leader's velocity over
// the ground expressed in F's axes (not the rate of change of (X, Y), which also holds
// the follower's own motion). The follower's ego-motion over a step is exact for a
// unicycle driving a constant twist about its pivot (the midpoint of the driven wheels).
#pragma once

#include "lfsim/core/frames.hpp"

#include <Eigen/Core>

namespace lfsim::control {

using Vector4d = Eigen::Matrix<double, 4, 1>;
using Matrix4d = Eigen::Matrix<double, 4, 4>;
using Matrix42d = Eigen::Matrix<double, 4, 2>;

struct TrackerConfig {
  double sigma_a = 1.0;             // m/s^2, std of the leader's acceleration, held over a step
  double pivot_to_front_m = 0.15;   // m, follower pivot to F's origin (half its length)
  double odom_sigma_v = 0.01;       // m/sqrt(s), odometry speed error as a random walk:
                                    //   position error std grows as odom_sigma_v * sqrt(T)
  double odom_sigma_omega = 0.02;   // rad/sqrt(s), same for the heading
  double init_velocity_std = 0.5;   // m/s, prior std of each velocity component at init
  double gate_probability = 0.999;  // in (0, 1): P(a correct measurement passes the gate)
  int max_gate_rejections = 5;      // consecutive rejections that re-initialise on the
                                    //   measurement (a lock-out guard); 0 = never
};

// Throws std::invalid_argument naming the first field out of range.
void validate(const TrackerConfig& config);

// The chi-square threshold with 2 degrees of freedom for probability p:
// -2 ln(1 - p), exact because the chi-square(2) CDF is 1 - exp(-x/2).
double chi2_2dof_threshold(double p);

// The follower's motion over one step: a unicycle with constant twist (v, omega) for
// dt, rotating about its pivot, which lies `pivot_to_front_m` behind F's origin.
struct EgoMotion {
  double phi = 0.0;            // rad, heading change omega * dt (counter-clockwise)
  Eigen::Vector2d origin_old;  // m, the new F origin expressed in the old F
  Eigen::Matrix2d R_new_old;   // rotates vectors from old-F axes to new-F axes
  // Derivatives with respect to the twist (columns: v, omega).
  Eigen::Matrix<double, 2, 2> d_origin_d_twist;  // m/(m/s), m/(rad/s)
  Eigen::Matrix2d dR_new_old_d_omega;            // 1/(rad/s)
};

EgoMotion ego_motion(const lfsim::Twist2& twist, double dt, double pivot_to_front_m);

// The filter's state transition for one step: the leader moves at constant velocity
// over the ground while F moves as `ego_motion` says,
//   p1 = R (p0 + V0 dt - o),   V1 = R V0,   R = R_new_old, o = origin_old.
// Linear in the state (the matrix is returned in F_x when non-null) and nonlinear in
// the twist (its Jacobian in F_u when non-null).
Vector4d predict_state(const Vector4d& x, const lfsim::Twist2& twist, double dt,
                       double pivot_to_front_m, Matrix4d* F_x = nullptr, Matrix42d* F_u = nullptr);

// Discrete white-noise acceleration covariance for one step (per axis
// sigma_a^2 [dt^4/4, dt^3/2; dt^3/2, dt^2]); isotropic, hence the same in any axes.
Matrix4d process_noise(double sigma_a, double dt);

enum class UpdateOutcome {
  kInitialized,    // first measurement: the state starts from it
  kAccepted,       // inside the gate: a Kalman update
  kRejected,       // outside the gate: ignored and counted
  kReinitialized,  // too many rejections in a row: the state restarts from it
};

struct UpdateResult {
  UpdateOutcome outcome = UpdateOutcome::kRejected;
  double nis = 0.0;  // normalised innovation squared (0 on (re)initialisation)
};

class RelativeTracker {
 public:
  explicit RelativeTracker(const TrackerConfig& config = {});

  // Forgets the track; the next update initialises it.
  void reset();

  // Starts the track at time t from a measurement z (m, in F) with covariance R (m^2);
  // the velocity prior is zero with init_velocity_std.
  void initialize(double t, const Eigen::Vector2d& z, const Eigen::Matrix2d& R);

  // Advances to time t (s, >= time()) given the twist the follower drove since time().
  // Before the first measurement only the clock advances.
  void predict(double t, const lfsim::Twist2& twist);

  // Updates at the current time with measurement z (m, in F) and covariance R (m^2).
  // Throws std::invalid_argument if z is not finite or R not symmetric positive definite.
  UpdateResult update(const Eigen::Vector2d& z, const Eigen::Matrix2d& R);

  bool initialized() const { return initialized_; }
  const Vector4d& state() const { return x_; }
  const Matrix4d& covariance() const { return P_; }
  Eigen::Vector2d position() const { return x_.head<2>(); }    // m, in F
  Eigen::Vector2d velocity() const { return x_.tail<2>(); }    // m/s, in F's axes
  double time() const { return t_; }                           // s
  double time_since_update() const { return t_ - t_update_; }  // s, since init or accept
  double gate_threshold() const { return gate_; }
  int accepted() const { return accepted_; }
  int rejected() const { return rejected_; }
  int reinitializations() const { return reinitializations_; }
  int consecutive_rejections() const { return consecutive_rejections_; }
  const TrackerConfig& config() const { return config_; }

 private:
  TrackerConfig config_;
  double gate_ = 0.0;
  bool initialized_ = false;
  Vector4d x_ = Vector4d::Zero();
  Matrix4d P_ = Matrix4d::Identity();
  double t_ = 0.0;
  double t_update_ = 0.0;
  bool clock_started_ = false;
  int accepted_ = 0;
  int rejected_ = 0;
  int reinitializations_ = 0;
  int consecutive_rejections_ = 0;
};

}  // namespace lfsim::control
