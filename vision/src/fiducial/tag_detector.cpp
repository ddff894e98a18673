// The fiducial detectors behind IdentifierDetector: libapriltag and OpenCV's aruco, each
// with its library's default parameters, reporting only the configured family and id.
#include "detect/detect_internal.hpp"
#include "fiducial/tag_library.hpp"

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace lfsim::vision::detail {

namespace {

void check_image(const cv::Mat& bgr8) {
  if (bgr8.empty()) throw std::invalid_argument("detect: empty image");
  if (bgr8.type() != CV_8UC3)
    throw std::invalid_argument("detect: image must be 8-bit 3-channel BGR (CV_8UC3), got type " +
                                std::to_string(bgr8.type()));
}

// Where the diagonals p0-p2 and p1-p3 cross: the image of the square's centre under any
// homography (a perspective image of the centre is not the corners' mean). Falls back to
// the mean for a degenerate quad.
cv::Point2d diagonal_crossing(const TagCorners& p) {
  const cv::Point2d d1 = p[2] - p[0], d2 = p[3] - p[1], r = p[1] - p[0];
  const double den = d1.x * d2.y - d1.y * d2.x;
  if (std::abs(den) < 1e-12) return 0.25 * (p[0] + p[1] + p[2] + p[3]);
  const double t = (r.x * d2.y - r.y * d2.x) / den;
  return p[0] + t * d1;
}

// Fills the fields every tag detection shares from its corners.
void fill(Detection& d, const TagCorners& corners, int id, int black_cells) {
  d.found = true;
  d.id = id;
  d.corners = corners;
  const cv::Point2d c = diagonal_crossing(corners);
  d.u = c.x;
  d.v = c.y;
  double side = 0;
  double u0 = 1e30, v0 = 1e30, u1 = -1e30, v1 = -1e30;
  for (std::size_t i = 0; i < 4; ++i) {
    side += cv::norm(corners[(i + 1) % 4] - corners[i]);
    u0 = std::min(u0, corners[i].x);
    v0 = std::min(v0, corners[i].y);
    u1 = std::max(u1, corners[i].x);
    v1 = std::max(v1, corners[i].y);
  }
  d.block_px = side / 4.0 / black_cells;  // one cell of the code
  d.roi = cv::Rect(cv::Point(static_cast<int>(std::floor(u0)), static_cast<int>(std::floor(v0))),
                   cv::Point(static_cast<int>(std::ceil(u1)) + 1, static_cast<int>(std::ceil(v1)) + 1));
  d.marks = 1;
}

class AprilTagDetector final : public IdentifierDetector {
 public:
  AprilTagDetector(const TagFamily& family, const TagDetectorConfig& cfg)
      : family_(family), id_(cfg.id), fam_(family.name), td_(apriltag_detector_create()) {
    if (td_ == nullptr) throw std::runtime_error("apriltag: apriltag_detector_create failed");
    apriltag_detector_add_family(td_, fam_.get());
    td_->quad_decimate = static_cast<float>(cfg.quad_decimate);
    td_->nthreads = cfg.nthreads;
  }
  ~AprilTagDetector() override { apriltag_detector_destroy(td_); }
  AprilTagDetector(const AprilTagDetector&) = delete;
  AprilTagDetector& operator=(const AprilTagDetector&) = delete;

  Detection detect(const cv::Mat& bgr8) override {
    check_image(bgr8);
    cv::cvtColor(bgr8, grey_, cv::COLOR_BGR2GRAY);
    image_u8_t im{grey_.cols, grey_.rows, static_cast<int32_t>(grey_.step[0]), grey_.data};
    zarray_t* found = apriltag_detector_detect(td_, &im);
    Detection d;
    d.candidates = zarray_size(found);
    float best_margin = -1;
    for (int i = 0; i < zarray_size(found); ++i) {
      apriltag_detection_t* det = nullptr;
      zarray_get(found, i, &det);
      if (det->id != id_ || det->decision_margin <= best_margin) continue;
      best_margin = det->decision_margin;
      TagCorners p;
      // libapriltag puts pixel (0, 0)'s centre at (0.5, 0.5) (docs/fiducials.md, measured
      // against the labels): shifted to lfsim's convention, centre at (0, 0).
      for (std::size_t k = 0; k < 4; ++k) p[k] = {det->p[k][0] - kPixelOrigin, det->p[k][1] - kPixelOrigin};
      fill(d, p, det->id, family_.black_cells);
      d.score = det->decision_margin;
    }
    apriltag_detections_destroy(found);
    return d;
  }
  std::string name() const override { return "apriltag"; }

  static constexpr double kPixelOrigin = 0.5;  // px

 private:
  TagFamily family_;
  int id_;
  AprilFamily fam_;
  apriltag_detector_t* td_;
  cv::Mat grey_;
};

class ArucoDetector final : public IdentifierDetector {
 public:
  ArucoDetector(const TagFamily& family, const TagDetectorConfig& cfg)
      : family_(family),
        id_(cfg.id),
        dict_(cv::aruco::getPredefinedDictionary(aruco_dictionary(family.name))),
        params_(cv::aruco::DetectorParameters::create()) {
    if (cfg.aruco_subpixel) params_->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  }

  Detection detect(const cv::Mat& bgr8) override {
    check_image(bgr8);
    std::vector<std::vector<cv::Point2f>> corners;
    std::vector<int> ids;
    cv::aruco::detectMarkers(bgr8, dict_, corners, ids, params_);
    Detection d;
    d.candidates = static_cast<int>(ids.size());
    double best = -1;
    for (std::size_t i = 0; i < ids.size(); ++i) {
      if (ids[i] != id_ || corners[i].size() != 4) continue;
      const double area = std::abs(cv::contourArea(corners[i]));
      if (area <= best) continue;  // the largest of several copies
      best = area;
      TagCorners p;
      for (std::size_t k = 0; k < 4; ++k) p[k] = {corners[i][k].x, corners[i][k].y};
      fill(d, p, ids[i], family_.black_cells);
      d.score = area;
    }
    return d;
  }
  std::string name() const override { return "aruco"; }

 private:
  TagFamily family_;
  int id_;
  cv::Ptr<cv::aruco::Dictionary> dict_;
  cv::Ptr<cv::aruco::DetectorParameters> params_;
};

}  // namespace

std::unique_ptr<IdentifierDetector> make_tag_detector(TagKind kind, const TagDetectorConfig& cfg) {
  const std::string kname = tag_kind_name(kind);
  const TagFamily& family = tag_family(kind, cfg.family.empty() ? default_tag_family(kind) : cfg.family);
  if (cfg.id < 0 || cfg.id >= family.ids) {
    throw std::invalid_argument(kname + " detector: id " + std::to_string(cfg.id) + " out of range for " +
                                family.name + " (allowed 0.." + std::to_string(family.ids - 1) + ")");
  }
  if (!(cfg.quad_decimate >= 1.0) || !std::isfinite(cfg.quad_decimate)) {
    throw std::invalid_argument(kname + " detector: quad_decimate must be >= 1, got " +
                                std::to_string(cfg.quad_decimate));
  }
  if (cfg.nthreads < 1 || cfg.nthreads > 64) {
    throw std::invalid_argument(kname + " detector: nthreads must be in 1..64, got " + std::to_string(cfg.nthreads));
  }
  if (kind == TagKind::apriltag) return std::make_unique<AprilTagDetector>(family, cfg);
  return std::make_unique<ArucoDetector>(family, cfg);
}

}  // namespace lfsim::vision::detail
