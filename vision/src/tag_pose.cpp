#include "lfsim/vision/tag_pose.hpp"

#include <Eigen/Cholesky>
#include <opencv2/calib3d.hpp>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace lfsim::vision {
namespace {

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument(what);
}

std::string str(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// z of (b - a) x (c - b): > 0 where the path a -> b -> c turns clockwise on screen (v down).
double turn(const cv::Point2d& a, const cv::Point2d& b, const cv::Point2d& c) {
  return (b.x - a.x) * (c.y - b.y) - (b.y - a.y) * (c.x - b.x);
}

}  // namespace

void validate(const CameraIntrinsics& c) {
  for (const auto& [name, v] : {std::pair{"fx", c.fx}, std::pair{"fy", c.fy}})
    require(std::isfinite(v) && v > 0.0, std::string("camera intrinsics: ") + name + " = " + str(v) + " (allowed > 0)");
  for (const auto& [name, v] : {std::pair{"cx", c.cx}, std::pair{"cy", c.cy}})
    require(std::isfinite(v), std::string("camera intrinsics: ") + name + " = " + str(v) + " (allowed: finite)");
  for (std::size_t i = 0; i < c.dist.size(); ++i)
    require(std::isfinite(c.dist[i]),
            "camera intrinsics: dist[" + std::to_string(i) + "] = " + str(c.dist[i]) + " (allowed: finite)");
}

void validate(const TagPoseOptions& o) {
  require(std::isfinite(o.corner_sigma_px) && o.corner_sigma_px > 0.0 && o.corner_sigma_px <= 100.0,
          "tag pose: corner_sigma_px = " + str(o.corner_sigma_px) + " (allowed (0, 100] px)");
  require(std::isfinite(o.min_side_px) && o.min_side_px >= 0.0 && o.min_side_px <= 1000.0,
          "tag pose: min_side_px = " + str(o.min_side_px) + " (allowed [0, 1000] px)");
  require(std::isfinite(o.max_reprojection_rms_px) && o.max_reprojection_rms_px > 0.0,
          "tag pose: max_reprojection_rms_px = " + str(o.max_reprojection_rms_px) + " (allowed > 0 px)");
}

TagCorners tag_corners_ippe_order(const TagCorners& c, TagKind kind) {
  // apriltag: bottom-left, bottom-right, top-right, top-left -> TL, TR, BR, BL.
  if (kind == TagKind::apriltag) return {c[3], c[2], c[1], c[0]};
  return c;  // aruco's order is IPPE_SQUARE's
}

TagPose tag_pose(const TagCorners& corners, TagKind kind, double tag_size_m, const CameraIntrinsics& camera,
                 const TagPoseOptions& options) {
  require(std::isfinite(tag_size_m) && tag_size_m > 0.0,
          "tag pose: tag_size_m = " + str(tag_size_m) + " (allowed > 0 m)");
  validate(camera);
  validate(options);

  TagPose out;
  auto fail = [&out](const char* reason) {
    out.reason = reason;
    return out;
  };
  for (const cv::Point2d& p : corners)
    if (!std::isfinite(p.x) || !std::isfinite(p.y)) return fail(kNoPoseNonFinite);
  const TagCorners q = tag_corners_ippe_order(corners, kind);
  // TL, TR, BR, BL of a tag seen from its printed side run clockwise on screen; a convex quad
  // turns the same way at every corner. Anything else (mirrored, self-crossing, collinear)
  // is not a view of the tag's face.
  for (std::size_t i = 0; i < 4; ++i)
    if (!(turn(q[i], q[(i + 1) % 4], q[(i + 2) % 4]) > 0.0)) return fail(kNoPoseDegenerate);
  for (std::size_t i = 0; i < 4; ++i)
    if (!(cv::norm(q[(i + 1) % 4] - q[i]) >= options.min_side_px)) return fail(kNoPoseSmall);

  const double h = 0.5 * tag_size_m;
  const std::vector<cv::Point3d> object{{-h, h, 0.0}, {h, h, 0.0}, {h, -h, 0.0}, {-h, -h, 0.0}};
  const std::vector<cv::Point2d> image(q.begin(), q.end());
  const cv::Matx33d K(camera.fx, 0.0, camera.cx, 0.0, camera.fy, camera.cy, 0.0, 0.0, 1.0);
  const cv::Mat dist = (cv::Mat_<double>(5, 1) << camera.dist[0], camera.dist[1], camera.dist[2], camera.dist[3],
                        camera.dist[4]);
  // A plane seen by four points has two poses that reproject almost alike (the tag tilted
  // toward or away from the camera; the closer to weak perspective, the closer the two).
  // IPPE returns both; each is refined and the one that reprojects best is kept.
  // OpenCV 4.6's IPPE misses both on a tag that faces the camera squarely off the optical axis
  // (measured: 0.125 px and 2 mm off on exact corners of a tag 1.1 m ahead and 0.25 m aside,
  // tests/control/pnp_source_test.cpp); SQPnP (globally optimal) finds that one, so its
  // solution is a third candidate.
  std::vector<cv::Mat> rvecs, tvecs, sq_r, sq_t;
  cv::solvePnPGeneric(object, image, K, dist, rvecs, tvecs, false, cv::SOLVEPNP_IPPE_SQUARE);
  cv::solvePnPGeneric(object, image, K, dist, sq_r, sq_t, false, cv::SOLVEPNP_SQPNP);
  rvecs.insert(rvecs.end(), sq_r.begin(), sq_r.end());
  tvecs.insert(tvecs.end(), sq_t.begin(), sq_t.end());
  cv::Mat rvec, tvec, J;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t s = 0; s < rvecs.size() && s < tvecs.size(); ++s) {
    cv::Mat r = rvecs[s].clone(), t = tvecs[s].clone();
    cv::solvePnPRefineLM(object, image, K, dist, r, t);
    std::vector<cv::Point2d> projected;
    cv::Mat Js;  // 8 x (10 + 5): d(u, v) / d(rvec, tvec, f, c, dist)
    cv::projectPoints(object, r, t, K, dist, projected, Js);
    if (!(t.at<double>(2) > 0.0) || !cv::checkRange(t) || !cv::checkRange(r)) continue;
    double sum2 = 0.0;
    for (std::size_t i = 0; i < 4; ++i) {
      const cv::Point2d d = projected[i] - image[i];
      sum2 += d.dot(d);
    }
    const double rms = std::sqrt(sum2 / 4.0);
    if (rms < best) {
      best = rms;
      rvec = r;
      tvec = t;
      J = Js;
    }
  }
  if (rvec.empty()) return fail(kNoPoseSolver);
  const Eigen::Vector3d t(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2));
  out.reprojection_rms_px = best;
  if (!(out.reprojection_rms_px <= options.max_reprojection_rms_px)) return fail(kNoPoseReprojection);

  cv::Matx33d R;
  cv::Rodrigues(rvec, R);
  Eigen::Matrix<double, 8, 6> Je;
  for (int r = 0; r < 8; ++r)
    for (int c = 0; c < 6; ++c) Je(r, c) = J.at<double>(r, c);
  const Eigen::Matrix<double, 6, 6> info = Je.transpose() * Je;
  const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(info);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 0.0)) return fail(kNoPoseSolver);
  const Eigen::Matrix<double, 6, 6> cov =
      options.corner_sigma_px * options.corner_sigma_px * ldlt.solve(Eigen::Matrix<double, 6, 6>::Identity());
  if (!cov.allFinite()) return fail(kNoPoseSolver);
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out.R_camera_tag(r, c) = R(r, c);
  out.p_camera_tag = t;
  out.p_covariance = 0.5 * (cov.bottomRightCorner<3, 3>() + cov.bottomRightCorner<3, 3>().transpose());
  out.ok = true;
  return out;
}

}  // namespace lfsim::vision
