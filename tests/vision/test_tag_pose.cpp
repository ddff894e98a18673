// The tag's pose by PnP (tag_pose.hpp) against an independent reference: corners projected
// from a known pose by the pinhole and Brown model written out here (not OpenCV's
// projectPoints), in each library's corner order as fiducial.hpp states it; the covariance
// against a Monte-Carlo of noisy corners; and the inputs that must give no pose or an error.
#include "lfsim/vision/tag_pose.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace lfsim::vision {
namespace {

constexpr double kTagSizeM = 0.064;  // m, tag36h11's black square on the default plate
constexpr double kPi = 3.14159265358979323846;

// A pose of the tag in C: R = Rz(roll) Ry(yaw) Rx(pitch) times the face-on orientation
// (tag x = camera x, tag y up = -camera y, tag z toward the camera = -camera z).
struct Pose {
  Eigen::Matrix3d R;
  Eigen::Vector3d t;
};
Pose pose(double x, double y, double z, double yaw_deg, double pitch_deg, double roll_deg) {
  const double d = kPi / 180.0;
  const Eigen::Matrix3d face_on = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(roll_deg * d, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(yaw_deg * d, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(pitch_deg * d, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix() *
                            face_on;
  return {R, Eigen::Vector3d(x, y, z)};
}

// Pinhole with Brown distortion: x' = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2),
// y' = y (...) + p1 (r^2 + 2 y^2) + 2 p2 x y, u = fx x' + cx, v = fy y' + cy (Brown 1966, as OpenCV).
cv::Point2d project(const CameraIntrinsics& c, const Eigen::Vector3d& p_camera) {
  const double x = p_camera.x() / p_camera.z(), y = p_camera.y() / p_camera.z();
  const double r2 = x * x + y * y;
  const auto& [k1, k2, p1, p2, k3] = c.dist;
  const double radial = 1.0 + k1 * r2 + k2 * r2 * r2 + k3 * r2 * r2 * r2;
  const double xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  const double yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
  return {c.fx * xd + c.cx, c.fy * yd + c.cy};
}

// The black square's corners in the tag frame, by name, and in each library's order
// (fiducial.hpp): apriltag bottom-left, bottom-right, top-right, top-left; aruco top-left,
// top-right, bottom-right, bottom-left.
TagCorners corners_of(const Pose& T, TagKind kind, const CameraIntrinsics& c, double size = kTagSizeM) {
  const double h = 0.5 * size;
  const Eigen::Vector3d tl(-h, h, 0), tr(h, h, 0), br(h, -h, 0), bl(-h, -h, 0);
  auto px = [&](const Eigen::Vector3d& p) { return project(c, T.R * p + T.t); };
  if (kind == TagKind::apriltag) return {px(bl), px(br), px(tr), px(tl)};
  return {px(tl), px(tr), px(br), px(bl)};
}

CameraIntrinsics camera_640() { return CameraIntrinsics{}; }  // fx = fy = 500, 640x480 centre

CameraIntrinsics camera_distorted() {
  CameraIntrinsics c;
  c.fx = 420.0;
  c.fy = 425.0;
  c.cx = 322.0;
  c.cy = 236.5;
  c.dist = {-0.28, 0.09, 0.0012, -0.0008, -0.012};  // a wide-angle lens's barrel distortion
  return c;
}

double rotation_angle(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}

// Exact corners: the solution is the pose to solver precision. OpenCV's LM stops short of
// double precision: on the farthest, distorted case (a 3 m tag 10 px across) it ends 5e-6 px
// and 2e-6 m from the exact pose.
constexpr double kExactPositionTolM = 1e-5;     // m
constexpr double kExactRotationTolRad = 1e-4;   // rad; a 10-80 px quad constrains rotation less
constexpr double kExactReprojectionTolPx = 1e-4;

TEST(TagPose, RecoversKnownPosesInBothCornerOrders) {
  const std::vector<Pose> poses{pose(0, 0, 0.6, 0, 0, 0),       pose(0.1, 0.05, 1.0, 30, -10, 5),
                                pose(-0.3, 0.1, 2.5, -45, 15, -20), pose(0.02, -0.08, 0.4, 10, 35, 90),
                                pose(0.5, 0.2, 3.0, 60, 0, 0),
                                // facing the camera squarely, off its axis: IPPE alone misses it
                                pose(-0.25, -0.05, 1.12, 0, 0, 0)};
  for (const CameraIntrinsics& cam : {camera_640(), camera_distorted()}) {
    for (const TagKind kind : {TagKind::apriltag, TagKind::aruco}) {
      for (std::size_t i = 0; i < poses.size(); ++i) {
        SCOPED_TRACE(tag_kind_name(kind) + " pose " + std::to_string(i) + " k1 " + std::to_string(cam.dist[0]));
        const TagPose p = tag_pose(corners_of(poses[i], kind, cam), kind, kTagSizeM, cam);
        ASSERT_TRUE(p.ok) << p.reason;
        EXPECT_LT((p.p_camera_tag - poses[i].t).norm(), kExactPositionTolM);
        EXPECT_LT(rotation_angle(p.R_camera_tag, poses[i].R), kExactRotationTolRad);
        EXPECT_LT(p.reprojection_rms_px, kExactReprojectionTolPx);
      }
    }
  }
}

TEST(TagPose, FaceOnTagHasTheDocumentedAxes) {
  // Tag x along camera x, tag y (up as printed) along -camera y, tag z toward the camera.
  const Pose T = pose(0.05, -0.02, 1.2, 0, 0, 0);
  const TagPose p = tag_pose(corners_of(T, TagKind::aruco, camera_640()), TagKind::aruco, kTagSizeM, camera_640());
  ASSERT_TRUE(p.ok) << p.reason;
  EXPECT_NEAR(p.R_camera_tag(0, 0), 1.0, 1e-6);
  EXPECT_NEAR(p.R_camera_tag(1, 1), -1.0, 1e-6);
  EXPECT_NEAR(p.R_camera_tag(2, 2), -1.0, 1e-6);
}

TEST(TagPose, IppeOrderMapsEachLibrarysCorners) {
  const TagCorners c{cv::Point2d(0, 0), cv::Point2d(1, 0), cv::Point2d(2, 0), cv::Point2d(3, 0)};
  const TagCorners a = tag_corners_ippe_order(c, TagKind::apriltag);
  EXPECT_EQ(a[0], c[3]);  // top-left is apriltag's 4th
  EXPECT_EQ(a[1], c[2]);
  EXPECT_EQ(a[2], c[1]);
  EXPECT_EQ(a[3], c[0]);  // bottom-left is apriltag's 1st
  EXPECT_EQ(tag_corners_ippe_order(c, TagKind::aruco), c);
}

// Noisy corners: the sample covariance of the position over many trials matches the
// reported first-order covariance, and the mean error (bias) is small beside sigma.
// N = 2000 trials: a sample variance has a relative standard error of sqrt(2 / (N - 1)) = 3.2 %;
// the tolerance of 20 % is 6 of them (false failure < 1e-8 per axis for Gaussian statistics),
// the rest leaves room for the first-order approximation of a pose 1.5 m away.
TEST(TagPose, CovarianceMatchesMonteCarloOfCornerNoise) {
  constexpr int kTrials = 2000;
  constexpr double kSigmaPx = 0.5;
  constexpr double kVarianceRelTol = 0.20;
  // The covariance is first order; the estimate's bias is second order in the noise: noise
  // makes the quad larger on average, so the tag comes out nearer. On this 21 px tag the
  // depth's bias is measured at -0.19 sigma (-0.11 and -0.15 in x and y).
  constexpr double kBiasSigmas = 0.3;  // of the predicted sigma per axis
  const CameraIntrinsics cam = camera_640();
  for (const TagKind kind : {TagKind::apriltag, TagKind::aruco}) {
    SCOPED_TRACE(tag_kind_name(kind));
    const Pose T = pose(0.1, 0.08, 1.5, 25, -8, 3);
    const TagCorners exact = corners_of(T, kind, cam);
    TagPoseOptions opt;
    opt.corner_sigma_px = kSigmaPx;
    const TagPose nominal = tag_pose(exact, kind, kTagSizeM, cam, opt);
    ASSERT_TRUE(nominal.ok) << nominal.reason;
    std::mt19937_64 rng(7);
    std::normal_distribution<double> noise(0.0, kSigmaPx);
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    Eigen::Matrix3d sum2 = Eigen::Matrix3d::Zero();
    int solved = 0;
    for (int k = 0; k < kTrials; ++k) {
      TagCorners c = exact;
      for (cv::Point2d& p : c) p += cv::Point2d(noise(rng), noise(rng));
      const TagPose p = tag_pose(c, kind, kTagSizeM, cam, opt);
      if (!p.ok) continue;
      const Eigen::Vector3d e = p.p_camera_tag - T.t;
      sum += e;
      sum2 += e * e.transpose();
      ++solved;
    }
    ASSERT_EQ(solved, kTrials);
    const Eigen::Vector3d mean = sum / solved;
    const Eigen::Matrix3d cov = (sum2 - solved * mean * mean.transpose()) / (solved - 1);
    for (int a = 0; a < 3; ++a) {
      SCOPED_TRACE("axis " + std::to_string(a));
      const double predicted = nominal.p_covariance(a, a);
      EXPECT_NEAR(cov(a, a) / predicted, 1.0, kVarianceRelTol);
      EXPECT_LT(std::abs(mean(a)), kBiasSigmas * std::sqrt(predicted));
      std::printf("%s axis %d: variance ratio %.3f, bias %.3f sigma\n", tag_kind_name(kind).c_str(), a,
                  cov(a, a) / predicted, mean(a) / std::sqrt(predicted));
    }
  }
}

TEST(TagPose, NoiseGivesBoundedError) {
  // 0.5 px corner noise on a 0.064 m tag 1 m away (32 px across): every solution within
  // 6 reported standard deviations in each axis (chi-square tail < 2e-9 per axis).
  const CameraIntrinsics cam = camera_640();
  const Pose T = pose(-0.05, 0.04, 1.0, -20, 10, 0);
  const TagCorners exact = corners_of(T, TagKind::apriltag, cam);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 0.5);
  for (int k = 0; k < 200; ++k) {
    TagCorners c = exact;
    for (cv::Point2d& p : c) p += cv::Point2d(noise(rng), noise(rng));
    const TagPose p = tag_pose(c, TagKind::apriltag, kTagSizeM, cam);
    ASSERT_TRUE(p.ok) << p.reason;
    for (int a = 0; a < 3; ++a)
      EXPECT_LT(std::abs(p.p_camera_tag(a) - T.t(a)), 6.0 * std::sqrt(p.p_covariance(a, a))) << "trial " << k;
    EXPECT_LT(p.reprojection_rms_px, 2.0);
  }
}

TEST(TagPose, BadCornersGiveNoPose) {
  const CameraIntrinsics cam = camera_640();
  const TagCorners good = corners_of(pose(0, 0, 1.0, 10, 0, 0), TagKind::apriltag, cam);
  {
    SCOPED_TRACE("NaN corner");
    TagCorners c = good;
    c[2].x = std::numeric_limits<double>::quiet_NaN();
    const TagPose p = tag_pose(c, TagKind::apriltag, kTagSizeM, cam);
    EXPECT_FALSE(p.ok);
    EXPECT_EQ(p.reason, kNoPoseNonFinite);
    EXPECT_EQ(p.p_camera_tag, Eigen::Vector3d::Zero());
  }
  {
    SCOPED_TRACE("collinear");
    const TagCorners c{cv::Point2d(10, 10), cv::Point2d(20, 10), cv::Point2d(30, 10), cv::Point2d(40, 10)};
    EXPECT_EQ(tag_pose(c, TagKind::aruco, kTagSizeM, cam).reason, kNoPoseDegenerate);
  }
  {
    SCOPED_TRACE("self-crossing");
    TagCorners c = good;
    std::swap(c[0], c[1]);
    EXPECT_EQ(tag_pose(c, TagKind::apriltag, kTagSizeM, cam).reason, kNoPoseDegenerate);
  }
  {
    SCOPED_TRACE("the other library's order (a mirrored view)");
    EXPECT_EQ(tag_pose(good, TagKind::aruco, kTagSizeM, cam).reason, kNoPoseDegenerate);
  }
  {
    SCOPED_TRACE("smaller than min_side_px");
    const TagCorners tiny = corners_of(pose(0, 0, 20.0, 0, 0, 0), TagKind::apriltag, cam);  // 1.6 px
    EXPECT_EQ(tag_pose(tiny, TagKind::apriltag, kTagSizeM, cam).reason, kNoPoseSmall);
  }
  {
    SCOPED_TRACE("inconsistent quad");
    // A convex quad no square can project to: one corner pulled 20 px outward.
    TagCorners c = good;
    c[0] += cv::Point2d(-20, 20);
    EXPECT_EQ(tag_pose(c, TagKind::apriltag, kTagSizeM, cam).reason, kNoPoseReprojection);
  }
}

TEST(TagPose, BadSizeIntrinsicsOrOptionsThrow) {
  const CameraIntrinsics cam = camera_640();
  const TagCorners good = corners_of(pose(0, 0, 1.0, 0, 0, 0), TagKind::apriltag, cam);
  for (const double size : {0.0, -0.064, std::numeric_limits<double>::quiet_NaN()}) {
    SCOPED_TRACE(size);
    EXPECT_THROW(tag_pose(good, TagKind::apriltag, size, cam), std::invalid_argument);
  }
  CameraIntrinsics bad = cam;
  bad.fx = 0.0;
  EXPECT_THROW(tag_pose(good, TagKind::apriltag, kTagSizeM, bad), std::invalid_argument);
  bad = cam;
  bad.dist[1] = std::numeric_limits<double>::infinity();
  EXPECT_THROW(tag_pose(good, TagKind::apriltag, kTagSizeM, bad), std::invalid_argument);
  TagPoseOptions opt;
  opt.corner_sigma_px = 0.0;
  EXPECT_THROW(tag_pose(good, TagKind::apriltag, kTagSizeM, cam, opt), std::invalid_argument);
  try {
    tag_pose(good, TagKind::apriltag, -1.0, cam);
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tag_size_m = -1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace lfsim::vision
