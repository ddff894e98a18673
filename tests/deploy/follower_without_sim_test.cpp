// The follower a user deploys, built from lfsim::control and lfsim::vision alone: this
// executable links nothing else (tests/CMakeLists.txt), so it stops linking the day the
// deployable code needs the simulator. The images are drawn with OpenCV from a pinhole
// camera, as a robot's camera would give them, and the whole chain runs on them: detector,
// plane measurement (eqs. 6-8), tracker and controller.
#include "lfsim/control/controller.hpp"
#include "lfsim/control/metrics.hpp"
#include "lfsim/control/vision_source.hpp"
#include "lfsim/core/angles.hpp"
#include "lfsim/vision/detector.hpp"
#include "lfsim/vision/homography.hpp"

#include "lfsim/test/synth_checker.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <optional>
#include <vector>

namespace lfsim::control {
namespace {

constexpr double kPlaneHeightM = 0.15;  // m, identifier centre above the floor
constexpr double kBlockM = 0.04;        // m, one block of the checker
// Measured positions agree with the drawn ones to this: the detector's centre error on
// supersampled synthetic images is a few tenths of a pixel, about 1-2 mm on the plane at
// these ranges (docs/vision-calibration.md).
constexpr double kPositionTolM = 0.01;

vision::PinholeCamera robot_camera() {
  vision::PinholeCamera cam;  // 640x480, f = 500 px
  const double tilt = radians(10.0);  // pitched down
  // Rows: camera x (right), y (down), z (forward, tilted down) in F (X right, Y fwd, Z up).
  cam.R_camera_follower << 1, 0, 0,                             //
      0, -std::sin(tilt), -std::cos(tilt),                      //
      0, std::cos(tilt), -std::sin(tilt);
  cam.p_follower_camera = {0.0, 0.0, 0.25};
  return cam;
}

// The image a camera at `cam` takes of a fronto-parallel identifier centred at `p` in F.
cv::Mat image_of(const vision::PinholeCamera& cam, const vision::PlaneHomography& h,
                 const Eigen::Vector2d& p) {
  const Eigen::Vector2d uv = h.project(p.x(), p.y());
  const Eigen::Vector3d c = cam.R_camera_follower *
                            (Eigen::Vector3d(p.x(), p.y(), kPlaneHeightM) - cam.p_follower_camera);
  const double block_px = cam.fx * kBlockM / c.z();
  cv::Mat img = test::grey_image(640, 480);
  test::CheckerSpec spec;
  spec.H = test::checker_homography(uv.x(), uv.y(), block_px, 0.0);
  test::draw_checker(img, spec);
  return img;
}

TEST(Deploy, FollowerRunsOnCameraImagesWithoutTheSimulator) {
  const vision::PinholeCamera cam = robot_camera();
  const vision::PlaneHomography h = vision::plane_homography_from_pinhole(cam, kPlaneHeightM);
  VisionSource source(vision::make_detector("refined"), h);
  ControllerConfig config;  // desired range 0.6 m
  FollowerController controller(config, 0.15);
  controller.set_field_of_view(std::atan(320.0 / cam.fx));

  // The leader stands 1.2 m ahead, a little to the left: the follower must drive forward
  // and turn left, and its estimate must converge on the leader's position.
  const Eigen::Vector2d p_leader(-0.1, 1.2);
  const double dt = 1.0 / 30.0;
  Twist2 cmd;
  for (int k = 0; k < 15; ++k) {
    CameraFrame frame;
    frame.t = k * dt;
    frame.image = image_of(cam, h, p_leader);
    const std::optional<RelativeMeasurement> m = source.measure(frame);
    ASSERT_TRUE(m.has_value()) << "frame " << k;
    EXPECT_NEAR(m->p_follower.x(), p_leader.x(), kPositionTolM);
    EXPECT_NEAR(m->p_follower.y(), p_leader.y(), kPositionTolM);
    cmd = controller.step(frame.t, m, Twist2{});  // the robot stands still: odometry 0
  }
  const ControllerStatus status = controller.status();
  EXPECT_EQ(status.state, "tracking");
  ASSERT_TRUE(status.estimate.has_value());
  EXPECT_NEAR(status.estimate->x(), p_leader.x(), kPositionTolM);
  EXPECT_NEAR(status.estimate->y(), p_leader.y(), kPositionTolM);
  EXPECT_GT(cmd.v, 0.0);      // range 1.2 m > desired 0.6 m
  EXPECT_GT(cmd.omega, 0.0);  // leader to the left (X < 0): turn counter-clockwise
  EXPECT_GT(bearing_of(p_leader), 0.0);
}

TEST(Deploy, AnImageWithoutTheIdentifierGivesNoMeasurement) {
  const vision::PinholeCamera cam = robot_camera();
  VisionSource source(vision::make_detector("refined"),
                      vision::plane_homography_from_pinhole(cam, kPlaneHeightM));
  CameraFrame frame;
  frame.image = test::grey_image(640, 480);
  EXPECT_FALSE(source.measure(frame).has_value());
  EXPECT_FALSE(source.last_pixel().has_value());
}

}  // namespace
}  // namespace lfsim::control
