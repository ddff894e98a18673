// The OpenCV baseline: what a user would write without this library (HSV thresholds,
// contours, the closest red/green pair). Kept deliberately conventional; it is the yardstick
// for speed in lfsim_bench and for false positives in the tests.
#include "lfsim/vision/detector.hpp"

#include <opencv2/imgproc.hpp>

#include <limits>
#include <vector>

namespace lfsim::vision {

namespace {

std::vector<cv::Point2d> centroids(const cv::Mat& mask) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  std::vector<cv::Point2d> out;
  for (const auto& c : contours) {
    const cv::Moments m = cv::moments(c);
    if (m.m00 < 8.0) continue;  // px^2; specks
    out.emplace_back(m.m10 / m.m00, m.m01 / m.m00);
  }
  return out;
}

}  // namespace

Detection detect_opencv_baseline(const cv::Mat& bgr8) {
  cv::Mat hsv, red_lo, red_hi, red, green;
  cv::cvtColor(bgr8, hsv, cv::COLOR_BGR2HSV);
  // OpenCV's 8-bit hue is 0..180; red wraps around 0.
  cv::inRange(hsv, cv::Scalar(0, 100, 50), cv::Scalar(10, 255, 255), red_lo);
  cv::inRange(hsv, cv::Scalar(170, 100, 50), cv::Scalar(180, 255, 255), red_hi);
  cv::bitwise_or(red_lo, red_hi, red);
  cv::inRange(hsv, cv::Scalar(40, 80, 40), cv::Scalar(85, 255, 255), green);
  const auto reds = centroids(red), greens = centroids(green);
  Detection det;
  det.candidates = static_cast<int>(reds.size() + greens.size());
  double best = std::numeric_limits<double>::infinity();
  for (const auto& r : reds)
    for (const auto& g : greens) {
      const double d = cv::norm(r - g);
      if (d < best) {
        best = d;
        det.found = true;
        det.u = 0.5 * (r.x + g.x);
        det.v = 0.5 * (r.y + g.y);
        det.marks = 2;
      }
    }
  return det;
}

}  // namespace lfsim::vision
