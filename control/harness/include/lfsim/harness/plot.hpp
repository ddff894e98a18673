// Minimal 2D plots drawn with OpenCV, for the PNG figures the CLI and the campaign report
// write (trajectories, errors over time, calibration scatter, heat maps, bars).
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace lfsim::harness {

struct Series {
  std::string label;
  std::vector<double> x, y;
  cv::Scalar colour{0, 0, 0};  // B, G, R
  bool points = false;         // markers instead of a polyline
  // A polyline breaks wherever y (or x) is NaN, so gaps show as gaps.
};

struct PlotSpec {
  std::string title, x_label, y_label;
  int width = 900, height = 600;  // px
  bool equal_aspect = false;      // same scale on both axes (trajectories)
};

// Draws the series with axes, ticks, grid and a legend.
cv::Mat plot_lines(const PlotSpec& spec, const std::vector<Series>& series);

// A heat map of `values` (rows = y bins top to bottom as given, cols = x bins), 0..1,
// each cell annotated with its value; NaN cells drawn grey.
cv::Mat plot_heatmap(const std::string& title, const std::vector<std::string>& x_ticks,
                     const std::vector<std::string>& y_ticks, const std::string& x_label,
                     const std::string& y_label, const std::vector<std::vector<double>>& values);

// One bar per label, heights `values` (NaN: no bar), on a 0 .. `y_max` axis, each bar
// annotated with its value.
cv::Mat plot_bars(const std::string& title, const std::vector<std::string>& labels, const std::vector<double>& values,
                  const std::string& y_label, double y_max);

}  // namespace lfsim::harness
