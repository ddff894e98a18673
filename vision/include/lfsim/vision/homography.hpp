// The identifier-plane homography of the paper's Section III and the closed-form
// measurement that inverts it (eqs. (1)-(8)).
//
// Conventions (see docs/vision-calibration.md and control/core/include/lfsim/core/frames.hpp):
//   plane point (x, y): metres, on the horizontal plane through the identifier's centre,
//     in the follower frame (X right, Y forward; origin at the follower's front centre);
//   image point (u, v): pixels, u = column (right), v = row (down), (0, 0) the centre of
//     the top-left pixel.
#pragma once

#include <Eigen/Core>

#include <array>
#include <string>

namespace lfsim::vision {

// One calibration point: where the identifier's centre was on the plane and where the
// camera saw it.
struct Correspondence {
  double x = 0, y = 0;  // m, on the identifier plane in the follower frame (X right, Y forward)
  double u = 0, v = 0;  // px
};

// Bounds on a usable homography, far beyond any robot's and short of values whose products
// overflow a double: calibrate() refuses a fit beyond them and a calibration file that
// holds one does not load.
// |m1..m8|. A camera's entries are of order f / (the plane origin's depth), so they grow
// without bound as the origin nears the focal plane, and a noisy fit may cross it: a
// usable fit can hold |m| of 1e13 (the condition number stays small). The bound only keeps
// the products of eq. (8) far from overflow.
inline constexpr double kMaxHomographyEntry = 1e100;
inline constexpr double kMaxHomographyCondition = 1e14;  // of the 3x3 matrix: beyond it, not invertible in doubles

// The paper's 8-parameter plane homography, eqs. (1)-(3), i.e. a 3x3 homography whose
// last entry is fixed to 1:
//   u = (m1 x + m2 y + m3) / (m7 x + m8 y + 1),  v = (m4 x + m5 y + m6) / (m7 x + m8 y + 1).
// m[0..7] hold m1..m8. The denominator is proportional to the point's depth along the
// optical axis; its sign for points in front of the camera is `depth_sign` (it is -1
// when the plane origin itself lies behind the camera).
struct PlaneHomography {
  std::array<double, 8> m{};
  int depth_sign = +1;  // sign of (m7 x + m8 y + 1) for points in front of the camera

  // The denominator m7 x + m8 y + 1 (dimensionless, proportional to depth).
  double denominator(double x, double y) const { return m[6] * x + m[7] * y + 1.0; }
  // True if (x, y) lies in front of the camera (denominator of sign depth_sign).
  bool in_front(double x, double y) const;
  // Eq. (3) forward: plane (m) -> image (px). Not meaningful for points behind the
  // camera (check in_front()); NaN components where the denominator is exactly 0.
  Eigen::Vector2d project(double x, double y) const;
  // The full 3x3 matrix [m1 m2 m3; m4 m5 m6; m7 m8 1].
  Eigen::Matrix3d matrix() const;
  // The image's horizon: the line (l1, l2, l3), l1 u + l2 v + l3 = 0, onto which the
  // plane's points at infinity project. It is the last row of adj(matrix()), so that
  // l . (u, v, 1) equals w = a1 b2 - a2 b1 of eq. (8) for that pixel.
  Eigen::Vector3d horizon() const;
  // Builds the paper's form from any 3x3 plane-to-image homography by dividing by
  // H(2,2); throws std::invalid_argument if H(2,2) is 0 or not finite (the plane origin
  // on the camera's focal plane: no m with m9 = 1 exists). `depth_sign` must be the
  // sign of the third row of `H` times a plane point in front of the camera.
  static PlaneHomography from_matrix(const Eigen::Matrix3d& H, int depth_sign_of_H = +1);
};

// An ideal pinhole camera looking at the identifier plane: the ground truth that tests,
// benchmarks and the simulator compare a calibration with.
struct PinholeCamera {
  double fx = 500.0;  // px, focal length along u; typical 300-1500
  double fy = 500.0;  // px, focal length along v
  double cx = 319.5;  // px, principal point (the image centre of a 640x480 image)
  double cy = 239.5;  // px
  // Rows: the camera's x (right), y (down), z (optical axis) axes in the follower frame.
  Eigen::Matrix3d R_camera_follower = Eigen::Matrix3d::Identity();
  // The camera centre in the follower frame (X right, Y forward, Z up), m.
  Eigen::Vector3d p_follower_camera = Eigen::Vector3d::Zero();
};

// The exact PlaneHomography of `camera` for the horizontal plane Z = plane_height_m
// (follower frame). Throws std::invalid_argument if the camera centre lies in the plane
// (every plane point maps onto one image line) or if the plane origin lies on the
// camera's focal plane (the m9 = 1 form cannot represent it).
PlaneHomography plane_homography_from_pinhole(const PinholeCamera& camera, double plane_height_m);

// Why measure() gave no position. Exposed so callers and tests compare with these
// strings rather than copies of them.
inline constexpr const char* kNoPositionHorizon = "at or beyond the horizon";
inline constexpr const char* kNoPositionBehind = "behind the camera";
inline constexpr const char* kNoPositionDegenerate = "degenerate homography";

struct PlaneMeasurement {
  bool ok = false;
  Eigen::Vector2d p_follower = Eigen::Vector2d::Zero();  // m, (X right, Y forward); 0 when !ok
  std::string reason;  // why there is no position (one of the kNoPosition* strings); empty when ok
  // Covariance of p_follower, m^2, for isotropic pixel noise of sigma_px on (u, v):
  // J sigma^2 J^T with J = d(X, Y)/d(u, v). Zero when !ok.
  Eigen::Matrix2d covariance = Eigen::Matrix2d::Zero();
  Eigen::Matrix2d jacobian = Eigen::Matrix2d::Zero();  // m/px, d(X, Y)/d(u, v); zero when !ok
  double horizon_distance_px = 0.0;  // signed: > 0 on the side of the plane in front of the camera
};

struct MeasureOptions {
  // A pixel closer than this to the horizon has no position: there the range changes
  // by its own size for a shift of about this many pixels, so any number returned would
  // be noise. px; typical 1.0 (at most a few tenths of the range near 1 px at 0.5 px noise).
  double min_horizon_distance_px = 1.0;
  // w of eq. (8) below this fraction of |a1 b2| + |a2 b1| counts as zero whatever the
  // pixel distance (guards the division against cancellation). Dimensionless; 1e-12.
  double relative_w_tolerance = 1e-12;
};

// Eqs. (6)-(8): the plane point that the camera sees at pixel (u, v), with the
// covariance of that point for pixel noise sigma_px (px, >= 0; typical 0.5 for the
// sub-pixel centre of the identifier). Never returns a huge number: a pixel at or
// beyond the horizon, or one whose solution lies behind the camera, gives ok = false
// and the reason. Throws std::invalid_argument for non-finite u, v or a negative or
// non-finite sigma_px.
PlaneMeasurement measure(const PlaneHomography& h, double u, double v, double sigma_px = 0.5);
PlaneMeasurement measure(const PlaneHomography& h, double u, double v, double sigma_px,
                         const MeasureOptions& options);

// The partial derivatives of eq. (10): (X, Y) of eq. (8) with respect to a1, b1, c1,
// a2, b2, c2 of eq. (7), evaluated at pixel (u, v). Row 0 is X, row 1 is Y; columns in
// the order a1, b1, c1, a2, b2, c2. Also returns X, Y and w. No checks: for the
// calibration's Jacobian and for tests.
struct Eq10Partials {
  double X = 0, Y = 0, w = 0;
  Eigen::Matrix<double, 2, 6> d;
};
Eq10Partials eq10_partials(const std::array<double, 8>& m, double u, double v);

}  // namespace lfsim::vision
