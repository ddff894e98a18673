// Private helpers shared by the detector sources.
#pragma once

#include "lfsim/vision/detector.hpp"

#include <cstdint>

namespace lfsim::vision::detail {

inline const std::uint8_t* px(const cv::Mat& bgr8, int i, int j) {
  return bgr8.ptr<std::uint8_t>(j) + 3 * i;
}

// P_mark (paper, Section II) at grid point (i, j) = (column, row) with offset k, for any
// classifier `cls(const uint8_t* bgr) -> PixelClass`. The caller guarantees that
// 0 <= i, i + k < cols and 0 <= j - k, j < rows. The tests run in the paper's order so
// that the cheap rejection (first point not red) decides most grid points.
template <class Classifier>
bool p_mark_unchecked(const cv::Mat& bgr8, const Classifier& cls, int i, int j, int k) {
  return cls(px(bgr8, i, j)) == PixelClass::red && cls(px(bgr8, i + k, j)) == PixelClass::green &&
         cls(px(bgr8, i + k, j - k)) == PixelClass::red &&
         cls(px(bgr8, i, j - k)) == PixelClass::green;
}

Detection detect_paper(const cv::Mat& bgr8, const DetectorConfig& cfg);
Detection detect_refined(const cv::Mat& bgr8, const DetectorConfig& cfg);
void validate(const cv::Mat& bgr8, const DetectorConfig& cfg);
// The fiducial detectors (fiducial/tag_detector.cpp). Throws std::invalid_argument for a bad cfg.
std::unique_ptr<IdentifierDetector> make_tag_detector(TagKind kind, const TagDetectorConfig& cfg);

}  // namespace lfsim::vision::detail
