#include "lfsim/vision/homography.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace lfsim::vision {

bool PlaneHomography::in_front(double x, double y) const {
  const double d = denominator(x, y);
  return depth_sign > 0 ? d > 0.0 : d < 0.0;
}

Eigen::Vector2d PlaneHomography::project(double x, double y) const {
  const double d = denominator(x, y);
  if (d == 0.0) {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    return {nan, nan};
  }
  return {(m[0] * x + m[1] * y + m[2]) / d, (m[3] * x + m[4] * y + m[5]) / d};
}

Eigen::Matrix3d PlaneHomography::matrix() const {
  Eigen::Matrix3d H;
  H << m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], 1.0;
  return H;
}

Eigen::Vector3d PlaneHomography::horizon() const {
  // Expanding w = (m1 - u m7)(m5 - v m8) - (m4 - v m7)(m2 - u m8) of eq. (8): the uv
  // terms cancel, so w is affine in (u, v).
  return {m[3] * m[7] - m[4] * m[6], m[1] * m[6] - m[0] * m[7], m[0] * m[4] - m[1] * m[3]};
}

PlaneHomography PlaneHomography::from_matrix(const Eigen::Matrix3d& H, int depth_sign_of_H) {
  const double s = H(2, 2);
  if (s == 0.0 || !std::isfinite(s) || !H.allFinite()) {
    throw std::invalid_argument(
        "homography has H(2,2) = 0 or non-finite entries: the plane origin lies on the "
        "camera's focal plane and no m with m9 = 1 exists");
  }
  PlaneHomography h;
  for (int i = 0; i < 8; ++i) h.m[static_cast<std::size_t>(i)] = H(i / 3, i % 3) / s;
  // Dividing the third row by s flips the denominator's sign when s < 0.
  h.depth_sign = (s > 0.0) == (depth_sign_of_H > 0) ? +1 : -1;
  return h;
}

PlaneHomography plane_homography_from_pinhole(const PinholeCamera& c, double plane_height_m) {
  if (!(c.fx > 0.0) || !(c.fy > 0.0) || !std::isfinite(c.fx) || !std::isfinite(c.fy) ||
      !std::isfinite(c.cx) || !std::isfinite(c.cy) || !c.R_camera_follower.allFinite() ||
      !c.p_follower_camera.allFinite() || !std::isfinite(plane_height_m)) {
    throw std::invalid_argument("pinhole camera: focal lengths must be > 0 and all values finite");
  }
  constexpr double kMinHeightDifferenceM = 1e-9;
  if (std::abs(c.p_follower_camera.z() - plane_height_m) < kMinHeightDifferenceM) {
    throw std::invalid_argument(
        "pinhole camera: the camera centre lies in the identifier plane; every plane point "
        "maps onto one image line");
  }
  Eigen::Matrix3d K;
  K << c.fx, 0.0, c.cx, 0.0, c.fy, c.cy, 0.0, 0.0, 1.0;
  // p_camera = R (p_follower - p_follower_camera) with p_follower = (x, y, h): the columns
  // of [r1 r2 t] multiply x, y and 1.
  Eigen::Matrix3d Rt;
  Rt.col(0) = c.R_camera_follower.col(0);
  Rt.col(1) = c.R_camera_follower.col(1);
  Rt.col(2) = c.R_camera_follower * (Eigen::Vector3d(0.0, 0.0, plane_height_m) - c.p_follower_camera);
  constexpr double kMinOriginDepthM = 1e-9;
  if (std::abs(Rt(2, 2)) < kMinOriginDepthM) {
    throw std::invalid_argument(
        "pinhole camera: the plane origin lies on the camera's focal plane; the paper's "
        "8-parameter form (m9 = 1) cannot represent this camera");
  }
  // The third row of K [r1 r2 t] times (x, y, 1) is the depth z_c, positive in front.
  return PlaneHomography::from_matrix(K * Rt, +1);
}

Eq10Partials eq10_partials(const std::array<double, 8>& m, double u, double v) {
  // Eq. (7).
  const double a1 = m[0] - u * m[6], b1 = m[1] - u * m[7], c1 = u - m[2];
  const double a2 = m[3] - v * m[6], b2 = m[4] - v * m[7], c2 = v - m[5];
  Eq10Partials p;
  p.w = a1 * b2 - a2 * b1;
  const double iw = 1.0 / p.w;
  // Eq. (8).
  p.X = (b2 * c1 - b1 * c2) * iw;
  p.Y = (a1 * c2 - a2 * c1) * iw;
  const double X = p.X, Y = p.Y;
  // Eq. (10), columns a1, b1, c1, a2, b2, c2.
  p.d << -b2 * X * iw, (a2 * X - c2) * iw, b2 * iw, b1 * X * iw, (c1 - a1 * X) * iw, -b1 * iw,  //
      (c2 - b2 * Y) * iw, a2 * Y * iw, -a2 * iw, (b1 * Y - c1) * iw, -a1 * Y * iw, a1 * iw;
  return p;
}

PlaneMeasurement measure(const PlaneHomography& h, double u, double v, double sigma_px) {
  return measure(h, u, v, sigma_px, MeasureOptions{});
}

PlaneMeasurement measure(const PlaneHomography& h, double u, double v, double sigma_px,
                         const MeasureOptions& options) {
  if (!std::isfinite(u) || !std::isfinite(v)) {
    std::ostringstream os;
    os << "measure: pixel (" << u << ", " << v << ") is not finite";
    throw std::invalid_argument(os.str());
  }
  if (!std::isfinite(sigma_px) || sigma_px < 0.0) {
    std::ostringstream os;
    os << "measure: sigma_px = " << sigma_px << " must be finite and >= 0";
    throw std::invalid_argument(os.str());
  }
  PlaneMeasurement out;
  const auto& m = h.m;
  const double det = h.matrix().determinant();
  if (det == 0.0 || !std::isfinite(det)) {
    out.reason = kNoPositionDegenerate;
    return out;
  }
  const Eq10Partials p = eq10_partials(m, u, v);
  const double a1 = m[0] - u * m[6], b1 = m[1] - u * m[7];
  const double a2 = m[3] - v * m[6], b2 = m[4] - v * m[7];
  const double scale = std::abs(a1 * b2) + std::abs(a2 * b1);

  // w is the horizon line evaluated at the pixel (PlaneHomography::horizon()); divided
  // by the norm of the line's normal it is the pixel's distance from the horizon. The
  // solution's depth is det(H) / w (from H adj(H) = det(H) I), which fixes the side in
  // front of the camera.
  const Eigen::Vector3d l = h.horizon();
  const double normal = std::hypot(l.x(), l.y());
  const double side = ((det > 0.0) == (h.depth_sign > 0)) ? 1.0 : -1.0;
  out.horizon_distance_px =
      normal > 0.0 ? side * p.w / normal : side * std::copysign(std::numeric_limits<double>::infinity(), p.w);

  if (p.w == 0.0 || std::abs(p.w) <= options.relative_w_tolerance * scale ||
      std::abs(out.horizon_distance_px) < options.min_horizon_distance_px) {
    out.reason = kNoPositionHorizon;
    return out;
  }
  if (!std::isfinite(p.X) || !std::isfinite(p.Y) || !h.in_front(p.X, p.Y)) {
    out.reason = kNoPositionBehind;
    return out;
  }
  out.ok = true;
  out.p_follower = {p.X, p.Y};
  // d(a1, b1, c1)/du = (-m7, -m8, 1) and d(a2, b2, c2)/dv = (-m7, -m8, 1), eq. (7).
  for (int r = 0; r < 2; ++r) {
    out.jacobian(r, 0) = -m[6] * p.d(r, 0) - m[7] * p.d(r, 1) + p.d(r, 2);
    out.jacobian(r, 1) = -m[6] * p.d(r, 3) - m[7] * p.d(r, 4) + p.d(r, 5);
  }
  out.covariance = sigma_px * sigma_px * out.jacobian * out.jacobian.transpose();
  return out;
}

}  // namespace lfsim::vision
