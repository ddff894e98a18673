// A realistic follower camera and calibration point sets for the calibration and
// measurement tests: 640x480, fx = fy = 500 px, camera 0.25 m above the floor at the
// follower's front centre, pitched 10 degrees down, identifier plane 0.15 m above the
// floor, calibration points 0.3-2 m ahead inside the field of view.
#pragma once

#include "lfsim/vision/calibration.hpp"
#include "lfsim/core/angles.hpp"
#include "lfsim/vision/homography.hpp"

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

namespace lfsim::vision::testing {

inline constexpr double kCameraHeightM = 0.25;
inline constexpr double kPlaneHeightM = 0.15;
inline constexpr double kPitchDownRad = 10.0 * kPi / 180.0;
inline constexpr int kImageWidth = 640;
inline constexpr int kImageHeight = 480;

// Camera axes (rows) in the follower frame for a camera looking along +Y, pitched down.
inline Eigen::Matrix3d camera_rotation(double pitch_down_rad) {
  const double c = std::cos(pitch_down_rad), s = std::sin(pitch_down_rad);
  Eigen::Matrix3d R;
  R.row(0) << 1.0, 0.0, 0.0;  // x_c: right
  R.row(1) << 0.0, -s, -c;    // y_c: down (and back, when pitched down)
  R.row(2) << 0.0, c, -s;     // z_c: optical axis, forward and down
  return R;
}

inline PinholeCamera follower_camera(double pitch_down_rad = kPitchDownRad,
                                     Eigen::Vector3d p_follower_camera = {0.0, 0.0, kCameraHeightM}) {
  PinholeCamera cam;
  cam.fx = 500.0;
  cam.fy = 500.0;
  cam.cx = 319.5;
  cam.cy = 239.5;
  cam.R_camera_follower = camera_rotation(pitch_down_rad);
  cam.p_follower_camera = p_follower_camera;
  return cam;
}

inline PlaneHomography true_homography() {
  return plane_homography_from_pinhole(follower_camera(), kPlaneHeightM);
}

// n points, uniform in range Y in [0.3, 2] m and in bearing within +-0.8 of the half
// field of view, projected exactly; pixel noise of sigma_px added if > 0.
inline std::vector<Correspondence> make_points(const PlaneHomography& h, int n, double sigma_px,
                                               std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> range(0.3, 2.0), bearing(-0.8, 0.8);
  std::normal_distribution<double> noise(0.0, 1.0);
  const double half_fov = 319.5 / 500.0;  // tan of the half horizontal field of view
  std::vector<Correspondence> pts;
  pts.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double y = range(rng);
    const double x = bearing(rng) * half_fov * y;
    Eigen::Vector2d uv = h.project(x, y);
    if (sigma_px > 0.0) {
      // v's noise drawn first: the order these cases were measured in (the order of two
      // calls in one argument list is unspecified, and compilers differ).
      const double nv = noise(rng), nu = noise(rng);
      uv += sigma_px * Eigen::Vector2d(nu, nv);
    }
    pts.push_back({x, y, uv.x(), uv.y()});
  }
  return pts;
}

}  // namespace lfsim::vision::testing
