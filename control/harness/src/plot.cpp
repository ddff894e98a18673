#include "lfsim/harness/plot.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>

namespace lfsim::harness {
namespace {

constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;

struct Bounds {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  void finish() {
    if (!std::isfinite(lo)) lo = 0.0, hi = 1.0;
    if (hi - lo < 1e-9) lo -= 0.5, hi += 0.5;
    const double pad = 0.05 * (hi - lo);
    lo -= pad;
    hi += pad;
  }
};

// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `n` ticks.
double tick_step(double span, int n) {
  const double raw = span / n;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) return m * p;
  return 10.0 * p;
}

std::string fmt(double v, double step) {
  char buf[32];
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  std::snprintf(buf, sizeof buf, "%.*f", decimals, std::abs(v) < step * 1e-6 ? 0.0 : v);
  return buf;
}

void put_text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.45,
              cv::Scalar colour = {0, 0, 0}) {
  cv::putText(img, s, at, kFont, scale, colour, 1, cv::LINE_AA);
}

}  // namespace

cv::Mat plot_lines(const PlotSpec& spec, const std::vector<Series>& series) {
  cv::Mat img(spec.height, spec.width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 70, right = 20, top = 40, bottom = 55;
  const cv::Rect area(left, top, spec.width - left - right, spec.height - top - bottom);

  Bounds bx, by;
  for (const Series& s : series) {
    for (double v : s.x) bx.add(v);
    for (double v : s.y) by.add(v);
  }
  bx.finish();
  by.finish();
  if (spec.equal_aspect) {
    // Widen the tighter axis so one metre is the same length on both.
    const double sx = (bx.hi - bx.lo) / area.width, sy = (by.hi - by.lo) / area.height;
    const double s = std::max(sx, sy);
    const double cx = 0.5 * (bx.lo + bx.hi), cy = 0.5 * (by.lo + by.hi);
    bx.lo = cx - 0.5 * s * area.width, bx.hi = cx + 0.5 * s * area.width;
    by.lo = cy - 0.5 * s * area.height, by.hi = cy + 0.5 * s * area.height;
  }
  auto to_px = [&](double x, double y) {
    return cv::Point2d(area.x + (x - bx.lo) / (bx.hi - bx.lo) * area.width,
                       area.y + area.height - (y - by.lo) / (by.hi - by.lo) * area.height);
  };

  // Grid and ticks.
  const double stx = tick_step(bx.hi - bx.lo, 8), sty = tick_step(by.hi - by.lo, 6);
  for (double x = std::ceil(bx.lo / stx) * stx; x <= bx.hi; x += stx) {
    const cv::Point2d p = to_px(x, by.lo);
    cv::line(img, {static_cast<int>(p.x), area.y}, {static_cast<int>(p.x), area.y + area.height},
             {225, 225, 225}, 1);
    const std::string t = fmt(x, stx);
    put_text(img, t, {static_cast<int>(p.x) - 4 * static_cast<int>(t.size()), area.y + area.height + 18});
  }
  for (double y = std::ceil(by.lo / sty) * sty; y <= by.hi; y += sty) {
    const cv::Point2d p = to_px(bx.lo, y);
    cv::line(img, {area.x, static_cast<int>(p.y)}, {area.x + area.width, static_cast<int>(p.y)},
             {225, 225, 225}, 1);
    put_text(img, fmt(y, sty), {5, static_cast<int>(p.y) + 5});
  }
  cv::rectangle(img, area, {0, 0, 0}, 1);

  // Data, clipped to the plot area.
  cv::Mat roi = img(area);
  const cv::Point2d off(area.x, area.y);
  for (const Series& s : series) {
    const std::size_t n = std::min(s.x.size(), s.y.size());
    std::vector<cv::Point> run;
    auto flush = [&] {
      if (run.size() > 1) cv::polylines(roi, run, false, s.colour, 2, cv::LINE_AA);
      run.clear();
    };
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) {
        flush();
        continue;
      }
      const cv::Point2d p = to_px(s.x[i], s.y[i]) - off;
      const cv::Point q(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
      if (s.points)
        cv::circle(roi, q, 3, s.colour, cv::FILLED, cv::LINE_AA);
      else
        run.push_back(q);
    }
    flush();
  }

  // Labels and legend.
  put_text(img, spec.title, {left, 25}, 0.6);
  put_text(img, spec.x_label, {area.x + area.width / 2 - 40, spec.height - 12}, 0.5);
  put_text(img, spec.y_label, {5, top - 10}, 0.5);
  int ly = area.y + 18;
  for (const Series& s : series) {
    if (s.label.empty()) continue;
    const int lx = area.x + area.width - 230;
    cv::line(img, {lx, ly - 5}, {lx + 25, ly - 5}, s.colour, 3);
    put_text(img, s.label, {lx + 32, ly});
    ly += 20;
  }
  return img;
}

cv::Mat plot_heatmap(const std::string& title, const std::vector<std::string>& x_ticks,
                     const std::vector<std::string>& y_ticks, const std::string& x_label,
                     const std::string& y_label, const std::vector<std::vector<double>>& values) {
  const int rows = static_cast<int>(values.size());
  const int cols = rows ? static_cast<int>(values[0].size()) : 0;
  const int cell = 64, left = 90, top = 45, bottom = 60;
  cv::Mat img(top + rows * cell + bottom, left + cols * cell + 20, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const double v = values[r][c];
      const cv::Rect box(left + c * cell, top + r * cell, cell, cell);
      cv::Scalar colour(180, 180, 180);
      if (std::isfinite(v)) {
        // Red (0) -> yellow (0.5) -> green (1), in B, G, R.
        const double t = std::clamp(v, 0.0, 1.0);
        colour = t < 0.5 ? cv::Scalar(40, 80 + 350 * t, 230) : cv::Scalar(40, 230, 230 - 380 * (t - 0.5));
      }
      cv::rectangle(img, box, colour, cv::FILLED);
      cv::rectangle(img, box, {255, 255, 255}, 1);
      char buf[16];
      std::snprintf(buf, sizeof buf, std::isfinite(v) ? "%.2f" : "-", v);
      put_text(img, buf, {box.x + 12, box.y + cell / 2 + 5}, 0.45);
    }
  }
  for (int c = 0; c < cols && c < static_cast<int>(x_ticks.size()); ++c)
    put_text(img, x_ticks[c], {left + c * cell + 6, top + rows * cell + 18}, 0.4);
  for (int r = 0; r < rows && r < static_cast<int>(y_ticks.size()); ++r)
    put_text(img, y_ticks[r], {5, top + r * cell + cell / 2 + 5}, 0.4);
  put_text(img, title, {left, 25}, 0.55);
  put_text(img, x_label, {left, img.rows - 12}, 0.5);
  put_text(img, y_label, {5, top - 8}, 0.45);
  return img;
}

cv::Mat plot_bars(const std::string& title, const std::vector<std::string>& labels, const std::vector<double>& values,
                  const std::string& y_label, double y_max) {
  const int n = static_cast<int>(std::min(labels.size(), values.size()));
  const int bar = 84, left = 60, top = 62, bottom = 50, height = 300;
  cv::Mat img(top + height + bottom, left + std::max(1, n) * bar + 20, CV_8UC3, cv::Scalar(255, 255, 255));
  const double scale = y_max > 0 ? height / y_max : 0.0;
  for (int k = 0; k <= 4; ++k) {  // grid lines at quarters of the axis
    const int y = top + height - static_cast<int>(std::lround(k * height / 4.0));
    cv::line(img, {left, y}, {img.cols - 20, y}, {225, 225, 225}, 1);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", y_max * k / 4.0);
    put_text(img, buf, {5, y + 5}, 0.4);
  }
  for (int i = 0; i < n; ++i) {
    const double v = values[i];
    const int x = left + i * bar;
    if (std::isfinite(v)) {
      const int h = static_cast<int>(std::lround(std::clamp(v, 0.0, y_max) * scale));
      cv::rectangle(img, cv::Rect(x + 10, top + height - h, bar - 20, h), {200, 130, 40}, cv::FILLED);
      char buf[16];
      std::snprintf(buf, sizeof buf, "%.2f", v);
      put_text(img, buf, {x + 14, top + height - h - 6}, 0.4);
    }
    put_text(img, labels[i].substr(0, 12), {x + 4, top + height + 18}, 0.35);
  }
  cv::rectangle(img, cv::Rect(left, top, img.cols - 20 - left, height), {0, 0, 0}, 1);
  put_text(img, title, {left, 22}, 0.55);
  put_text(img, y_label, {5, top - 24}, 0.45);
  return img;
}

}  // namespace lfsim::harness
