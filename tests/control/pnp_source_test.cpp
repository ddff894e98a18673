// PnpSource without the simulator: a detector that reports the corners of a tag placed at a
// known point of F, projected by a camera built here (level, looking along +Y: x_c = X,
// y_c = -Z, z_c = Y), must come back as that point; what it must not measure; its covariance.
#include "lfsim/control/pnp_source.hpp"

#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace lfsim::control {
namespace {

constexpr double kTagSizeM = 0.064;  // m

// Reports the detection it was given, whatever the image.
class FixedDetector final : public vision::IdentifierDetector {
 public:
  explicit FixedDetector(vision::Detection d) : d_(std::move(d)) {}
  vision::Detection detect(const cv::Mat&) override { return d_; }
  std::string name() const override { return "fixed"; }

 private:
  vision::Detection d_;
};

// A level camera (tilt 0, yaw 0) at (lateral, forward, height) in F.
PnpConfig level_camera() {
  PnpConfig c;
  c.kind = vision::TagKind::aruco;
  c.tag_size_m = kTagSizeM;
  c.mounting = {0.25, 0.0, 0.05, -0.02, 0.0};
  return c;
}

// The tag facing the follower (its printed face toward -Y), centre at p_follower (3D, F);
// corners in aruco's order: top-left, top-right, bottom-right, bottom-left as printed.
vision::Detection tag_seen(const PnpConfig& c, const Eigen::Vector3d& p_follower) {
  const double h = 0.5 * c.tag_size_m;
  const CameraMounting& m = c.mounting;
  auto px = [&](double right, double up) {
    const Eigen::Vector3d p = p_follower + Eigen::Vector3d(right * h, 0.0, up * h);
    const Eigen::Vector3d p_cam(p.x() - m.lateral_m, -(p.z() - m.height_m), p.y() - m.forward_m);
    return cv::Point2d(c.intrinsics.fx * p_cam.x() / p_cam.z() + c.intrinsics.cx,
                       c.intrinsics.fy * p_cam.y() / p_cam.z() + c.intrinsics.cy);
  };
  vision::Detection d;
  d.found = true;
  d.corners = vision::TagCorners{px(-1, 1), px(1, 1), px(1, -1), px(-1, -1)};
  d.u = 0.25 * ((*d.corners)[0].x + (*d.corners)[1].x + (*d.corners)[2].x + (*d.corners)[3].x);
  d.v = 0.25 * ((*d.corners)[0].y + (*d.corners)[1].y + (*d.corners)[2].y + (*d.corners)[3].y);
  return d;
}

// A tag facing a level camera squarely, off its axis: OpenCV 4.6's IPPE alone ends 1 to 2 mm
// off here (tag_pose adds an SQPnP candidate for it).
TEST(PnpSource, ReportsTheTagCentreInF) {
  constexpr double kTolM = 1e-6;  // exact corners: solver precision
  const PnpConfig c = level_camera();
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.0, 0.6, 0.15), Eigen::Vector3d(-0.2, 1.1, 0.3),
                                   Eigen::Vector3d(0.15, 2.0, 0.1)}) {
    SCOPED_TRACE("X " + std::to_string(p.x()) + " Y " + std::to_string(p.y()));
    PnpSource src(std::make_unique<FixedDetector>(tag_seen(c, p)), c);
    CameraFrame f;
    f.t = 2.5;
    const auto m = src.measure(f);
    ASSERT_TRUE(m.has_value()) << src.last_pose().reason;
    EXPECT_LT((m->p_follower - p.head<2>()).norm(), kTolM) << "rms " << src.last_pose().reprojection_rms_px;
    EXPECT_DOUBLE_EQ(m->t, 2.5);
    EXPECT_TRUE(src.last_pixel().has_value());
    // Symmetric positive definite, at least the (5 mm)^2 floor, and larger in range (Y) than
    // across (X): a tag's distance is read from its size, its bearing from its position.
    EXPECT_DOUBLE_EQ(m->covariance(0, 1), m->covariance(1, 0));
    EXPECT_GE(m->covariance(0, 0), 0.005 * 0.005);
    EXPECT_GT(m->covariance.determinant(), 0.0);
    EXPECT_GT(m->covariance(1, 1), m->covariance(0, 0));
  }
}

TEST(PnpSource, RangeVarianceGrowsWithDistance) {
  const PnpConfig c = level_camera();
  double last = 0.0;
  for (const double y : {0.5, 1.0, 2.0}) {
    PnpSource src(std::make_unique<FixedDetector>(tag_seen(c, {0.0, y, 0.2})), c);
    const auto m = src.measure(CameraFrame{});
    ASSERT_TRUE(m.has_value());
    EXPECT_GT(m->covariance(1, 1), last) << "Y " << y;
    last = m->covariance(1, 1);
  }
}

TEST(PnpSource, NoMeasurementWithoutATagPose) {
  const PnpConfig c = level_camera();
  {
    SCOPED_TRACE("not found");
    PnpSource src(std::make_unique<FixedDetector>(vision::Detection{}), c);
    EXPECT_FALSE(src.measure(CameraFrame{}).has_value());
    EXPECT_FALSE(src.last_pixel().has_value());
  }
  {
    SCOPED_TRACE("a centre without corners (a colour detector)");
    vision::Detection d;
    d.found = true;
    d.u = 160;
    d.v = 120;
    PnpSource src(std::make_unique<FixedDetector>(d), c);
    EXPECT_FALSE(src.measure(CameraFrame{}).has_value());
  }
  {
    SCOPED_TRACE("corners in the other library's order");
    PnpConfig april = c;
    april.kind = vision::TagKind::apriltag;
    PnpSource src(std::make_unique<FixedDetector>(tag_seen(c, {0.0, 0.8, 0.15})), april);
    EXPECT_FALSE(src.measure(CameraFrame{}).has_value());
    EXPECT_EQ(src.last_pose().reason, vision::kNoPoseDegenerate);
  }
}

TEST(PnpSource, BadConfigIsRefused) {
  auto make = [](const PnpConfig& c) { return PnpSource(std::make_unique<FixedDetector>(vision::Detection{}), c); };
  PnpConfig c = level_camera();
  c.tag_size_m = 0.0;
  EXPECT_THROW(make(c), std::invalid_argument);
  c = level_camera();
  c.mounting.tilt_deg = 90.0;
  EXPECT_THROW(make(c), std::invalid_argument);
  c = level_camera();
  c.intrinsics.fy = -1.0;
  EXPECT_THROW(make(c), std::invalid_argument);
  EXPECT_THROW(PnpSource(nullptr, level_camera()), std::invalid_argument);
  try {
    c = level_camera();
    c.mounting.yaw_deg = 200.0;
    make(c);
    ADD_FAILURE() << "yaw 200 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mounting.yaw_deg = 200"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace lfsim::control
