// Mode `paper`: Algorithm 1 of the paper, exactly (see detector.hpp for conventions).
#include "detect_internal.hpp"

#include <algorithm>
#include <vector>

namespace lfsim::vision::detail {

namespace {

struct Mark {
  double u, v;
};

// All P_mark hits with offset k on the grid {x0 + n step} x {y0 + n step} clipped to `area`
// (grid points themselves must lie in `area`; the probed points only in the image).
void scan(const cv::Mat& bgr8, const PaperClassifier& cls, const cv::Rect& area, int step, int k,
          std::vector<Mark>& out) {
  const int i_end = std::min(area.x + area.width, bgr8.cols - k);
  const int j_begin = std::max(area.y, k);
  const int j_end = std::min(area.y + area.height, bgr8.rows);
  // Keep the grid anchored at the area's corner even when the first rows are skipped.
  int j = area.y;
  if (j < j_begin) j += (j_begin - j + step - 1) / step * step;
  for (; j < j_end; j += step)
    for (int i = area.x; i < i_end; i += step)
      if (p_mark_unchecked(bgr8, cls, i, j, k)) out.push_back({i + 0.5 * k, j - 0.5 * k});
}

}  // namespace

Detection detect_paper(const cv::Mat& bgr8, const DetectorConfig& cfg) {
  const PaperClassifier cls(cfg.colour_factor);
  Detection det;

  // Coarse stage (Algorithm 1, lines 5-9): grid Phi_s of interval k_s, offset k_i = 10.
  std::vector<Mark> coarse;
  scan(bgr8, cls, cv::Rect(0, 0, bgr8.cols, bgr8.rows), cfg.coarse_interval_px,
       cfg.coarse_offset_px, coarse);
  det.candidates = static_cast<int>(coarse.size());

  // Fine stage (lines 10-22): a ROI of at most roi x roi centred on each coarse mark,
  // clipped at the border; a grid of the fine interval with offset k_i = 5 inside it.
  // The ROI with the most fine marks wins (strictly more: the first one keeps a tie).
  const int half = cfg.roi_size_px / 2;
  const cv::Rect image(0, 0, bgr8.cols, bgr8.rows);
  std::vector<Mark> fine, best;
  for (const Mark& c : coarse) {
    const int cu = static_cast<int>(c.u), cv_ = static_cast<int>(c.v);
    const cv::Rect roi = cv::Rect(cu - half, cv_ - half, cfg.roi_size_px, cfg.roi_size_px) & image;
    fine.clear();
    scan(bgr8, cls, roi, cfg.fine_interval_px, cfg.fine_offset_px, fine);
    if (fine.size() > best.size()) {
      best = fine;
      det.roi = roi;
    }
  }
  if (best.empty()) return det;

  // Line 23: the feature point is the mean of the winning ROI's fine marks.
  double su = 0, sv = 0;
  for (const Mark& m : best) {
    su += m.u;
    sv += m.v;
  }
  det.found = true;
  det.marks = static_cast<int>(best.size());
  det.u = su / det.marks;
  det.v = sv / det.marks;
  det.score = det.marks;
  return det;
}

}  // namespace lfsim::vision::detail
