// Which calibration objective measures new points best, by noise mix. For every case a
// random follower camera (height, pitch, yaw, roll, focal length, principal point), the
// paper's 10 calibration points spread over the working area, and 200 held-out points
// there; the calibration points get the case's noise, the held-out pixels the same pixel
// noise. Each estimator's homography then measures the held-out pixels (eq. (8)), and its
// error is the RMS distance to the true positions. Printed: the mean and median of that
// RMS over the cases, per mix and estimator, beside the true homography's (the floor set
// by the held-out pixel noise alone). docs/vision-calibration.md shows the table.
//
//   lfsim_eval_calibration [--cases 200] [--points 10] [--seed 1] [--check]
//
// --check exits 1 unless, in every mix, the joint objective's mean error is no worse than
// the better of `plane` and `image` (to 1 part in 1e6: the stop rules' rounding).
#include "lfsim/core/angles.hpp"
#include "lfsim/vision/calibration.hpp"
#include "lfsim/vision/homography.hpp"

#include <CLI/CLI.hpp>
#include <Eigen/Geometry>
#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

namespace lv = lfsim::vision;
using lfsim::kPi;

struct Mix {
  const char* name;
  bool pixel_noise, position_noise;
};

// 0.3-0.8 px on each pixel coordinate; 3-5 mm on each measured plane coordinate.
constexpr double kPxMin = 0.3, kPxMax = 0.8, kMMin = 0.003, kMMax = 0.005;
constexpr int kImageWidth = 640, kImageHeight = 480, kHeldOut = 200;

struct Case {
  lv::PlaneHomography truth;
  double sigma_px = 0, sigma_m = 0;
  std::vector<lv::Correspondence> calibration;  // noisy
  std::vector<lv::Correspondence> held_out;     // true positions, noisy pixels
};

lv::PinholeCamera random_camera(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const auto in = [&](double a, double b) { return a + (b - a) * U(rng); };
  lv::PinholeCamera cam;
  cam.fx = in(420.0, 700.0);
  cam.fy = cam.fx * in(0.98, 1.02);
  cam.cx = 319.5 + in(-12.0, 12.0);
  cam.cy = 239.5 + in(-12.0, 12.0);
  const double pitch = in(4.0, 20.0) * kPi / 180.0, yaw = in(-6.0, 6.0) * kPi / 180.0,
               roll = in(-3.0, 3.0) * kPi / 180.0;
  const double c = std::cos(pitch), s = std::sin(pitch);
  Eigen::Matrix3d R;  // rows: camera right, down, forward in the follower frame (X right, Y forward, Z up)
  R.row(0) << 1.0, 0.0, 0.0;
  R.row(1) << 0.0, -s, -c;
  R.row(2) << 0.0, c, -s;
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d Rroll = Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  cam.R_camera_follower = Rroll * R * Rz.transpose();
  cam.p_follower_camera = {in(-0.03, 0.03), in(-0.08, 0.02), in(0.18, 0.40)};
  return cam;
}

// A plane point in the working area (0.45-1.8 m ahead, within 80 % of the half field of
// view) that the camera sees inside the image.
lv::Correspondence random_point(const lv::PlaneHomography& h, double half_fov_tan, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> range(0.45, 1.8), bearing(-0.8, 0.8);
  for (;;) {
    const double y = range(rng), x = bearing(rng) * half_fov_tan * y;
    if (!h.in_front(x, y)) continue;
    const Eigen::Vector2d uv = h.project(x, y);
    if (uv.x() < 4 || uv.y() < 4 || uv.x() > kImageWidth - 5 || uv.y() > kImageHeight - 5) continue;
    return {x, y, uv.x(), uv.y()};
  }
}

Case make_case(const Mix& mix, int points, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::normal_distribution<double> N(0.0, 1.0);
  Case c;
  lv::PinholeCamera cam;
  const double plane_height = 0.05 + 0.10 * U(rng);
  for (;;) {
    cam = random_camera(rng);
    if (cam.p_follower_camera.z() - plane_height > 0.08) break;
  }
  c.truth = lv::plane_homography_from_pinhole(cam, plane_height);
  c.sigma_px = mix.pixel_noise ? kPxMin + (kPxMax - kPxMin) * U(rng) : 0.0;
  c.sigma_m = mix.position_noise ? kMMin + (kMMax - kMMin) * U(rng) : 0.0;
  const double half_fov_tan = (kImageWidth / 2.0) / cam.fx;
  for (int i = 0; i < points; ++i) {
    lv::Correspondence p = random_point(c.truth, half_fov_tan, rng);
    p.u += c.sigma_px * N(rng);
    p.v += c.sigma_px * N(rng);
    p.x += c.sigma_m * N(rng);
    p.y += c.sigma_m * N(rng);
    c.calibration.push_back(p);
  }
  for (int i = 0; i < kHeldOut; ++i) {
    lv::Correspondence p = random_point(c.truth, half_fov_tan, rng);
    p.u += c.sigma_px * N(rng);
    p.v += c.sigma_px * N(rng);
    c.held_out.push_back(p);
  }
  return c;
}

// RMS distance between where `h` puts the held-out pixels and their true positions;
// +inf if some pixel gets no position.
double held_out_rms(const lv::PlaneHomography& h, const std::vector<lv::Correspondence>& pts) {
  double sum = 0.0;
  for (const lv::Correspondence& p : pts) {
    const lv::PlaneMeasurement m = lv::measure(h, p.u, p.v);
    if (!m.ok) return std::numeric_limits<double>::infinity();
    sum += (m.p_follower - Eigen::Vector2d(p.x, p.y)).squaredNorm();
  }
  return std::sqrt(sum / static_cast<double>(pts.size()));
}

lv::PlaneHomography fit(const Case& c, lv::RefineObjective objective, lv::PointSigma sigma) {
  lv::CalibrationOptions opts;
  opts.objective = objective;
  opts.sigma = sigma;
  return lv::calibrate(c.calibration, opts).lm;
}

lv::PlaneHomography opencv_fit(const Case& c) {
  std::vector<cv::Point2d> plane, image;
  for (const lv::Correspondence& p : c.calibration) {
    plane.emplace_back(p.x, p.y);
    image.emplace_back(p.u, p.v);
  }
  const cv::Mat H = cv::findHomography(plane, image, 0);
  if (H.empty()) throw std::runtime_error("cv::findHomography found no homography");
  Eigen::Matrix3d E;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) E(r, k) = H.at<double>(r, k);
  const lv::Correspondence& p0 = c.calibration.front();
  const int sign = E.row(2).dot(Eigen::Vector3d(p0.x, p0.y, 1.0)) > 0.0 ? +1 : -1;
  return lv::PlaneHomography::from_matrix(E, sign);
}

struct Estimator {
  const char* name;
  const char* what;
};
const Estimator kEstimators[] = {
    {"true", "the true homography (floor: held-out pixel noise alone)"},
    {"ls", "normalised linear least squares"},
    {"plane", "LM on the plane error F, eq. (9) (--objective plane)"},
    {"image", "LM on the reprojection error (--objective image)"},
    {"opencv", "cv::findHomography, method 0"},
    {"joint", "LM on both errors, the case's true sigmas (--objective joint)"},
    {"joint-default", "LM on both errors, the default sigmas 0.5 px, 4 mm"},
};
constexpr std::size_t kNumEstimators = sizeof kEstimators / sizeof kEstimators[0];

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Held-out measurement error of each calibration objective, by noise mix"};
  int cases = 200, points = 10;
  unsigned long long seed = 1;
  bool check = false;
  app.add_option("--cases", cases, "cases per noise mix")->check(CLI::Range(1, 1000000));
  app.add_option("--points", points, "calibration points per case")->check(CLI::Range(4, 100000));
  app.add_option("--seed", seed, "random seed");
  app.add_flag("--check", check, "exit 1 unless joint is no worse than the better of plane and image in every mix");
  CLI11_PARSE(app, argc, argv);

  const Mix mixes[] = {{"pixel noise only", true, false}, {"position noise only", false, true}, {"both", true, true}};
  std::printf("held-out RMS error on the plane, mm: mean (median) over %d cases per mix, %d calibration points,\n"
              "%d held-out points per case; pixel noise %.1f-%.1f px, position noise %.0f-%.0f mm\n\n",
              cases, points, kHeldOut, kPxMin, kPxMax, 1000 * kMMin, 1000 * kMMax);
  std::printf("%-20s", "mix");
  for (const Estimator& e : kEstimators) std::printf(" %17s", e.name);
  std::printf("\n");
  bool ok = true;
  std::mt19937_64 rng(seed);
  for (const Mix& mix : mixes) {
    std::vector<std::vector<double>> err(kNumEstimators);
    for (int k = 0; k < cases; ++k) {
      const Case c = make_case(mix, points, rng);
      const lv::PointSigma stated{c.sigma_px, c.sigma_m};
      const lv::PlaneHomography hs[kNumEstimators] = {
          c.truth,
          lv::calibrate(c.calibration).ls,
          fit(c, lv::RefineObjective::kPlaneError, {}),
          fit(c, lv::RefineObjective::kReprojectionError, {}),
          opencv_fit(c),
          fit(c, lv::RefineObjective::kJoint, stated),
          fit(c, lv::RefineObjective::kJoint, lv::PointSigma{}),
      };
      for (std::size_t e = 0; e < kNumEstimators; ++e) err[e].push_back(1000.0 * held_out_rms(hs[e], c.held_out));
    }
    std::printf("%-20s", mix.name);
    for (std::size_t e = 0; e < kNumEstimators; ++e) {
      char cell[64];
      std::snprintf(cell, sizeof cell, "%.2f (%.2f)", mean(err[e]), median(err[e]));
      std::printf(" %17s", cell);
    }
    const double better = std::min(mean(err[2]), mean(err[3]));
    // Where the mix has no noise on one side, joint has the same minimiser as plane or
    // image and reaches it by another path: equal to within rounding of the stop rules.
    const bool holds = mean(err[5]) <= better * (1.0 + 1e-6);
    ok = ok && holds;
    std::printf("   joint %s the better of plane and image\n", holds ? "<=" : "> (FAILS)");
  }
  std::printf("\nestimators:\n");
  for (const Estimator& e : kEstimators) std::printf("  %-14s %s\n", e.name, e.what);
  return check && !ok ? 1 : 0;
}
