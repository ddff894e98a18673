// `lfsim detect`: find the identifier's centre in image files (PNG, JPEG, PPM, ...).
#include "command.hpp"
#include "common.hpp"

#include "lfsim/vision/detector.hpp"
#include "lfsim/vision/image_file.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <set>
#include <string>
#include <system_error>
#include <vector>

namespace lfsim::cli {
namespace {

namespace fs = std::filesystem;

struct DetectOptions {
  std::string mode = "refined";
  std::string family;  // apriltag | aruco: the tag family ("" = tag36h11 | DICT_4X4_50)
  int tag_id = 0;      // apriltag | aruco: the one id reported
  bool json = false;
  std::string draw_dir;
  std::vector<std::string> images;
};

double round3(double x) { return std::round(x * 1000.0) / 1000.0; }

// Annotated copy: ROI rectangle, a cross at the sub-pixel centre (cv::line with 4
// fractional bits), and a label.
cv::Mat annotate(const cv::Mat& img, const vision::Detection& d, const std::string& mode) {
  cv::Mat out = img.clone();
  const cv::Scalar white(255, 255, 255), black(0, 0, 0);
  if (d.found) {
    if (d.roi.area() > 0) cv::rectangle(out, d.roi, white, 1);
    constexpr int kShift = 4;
    const double s = 1 << kShift;
    const cv::Point c(static_cast<int>(std::lround(d.u * s)), static_cast<int>(std::lround(d.v * s)));
    const int arm = static_cast<int>(6 * s);
    for (const cv::Scalar& col : {black, white}) {
      const int t = col == black ? 3 : 1;
      cv::line(out, c - cv::Point(arm, 0), c + cv::Point(arm, 0), col, t, cv::LINE_AA, kShift);
      cv::line(out, c - cv::Point(0, arm), c + cv::Point(0, arm), col, t, cv::LINE_AA, kShift);
    }
  }
  char label[128];
  if (d.found)
    std::snprintf(label, sizeof label, "%s: (%.2f, %.2f) marks %d", mode.c_str(), d.u, d.v, d.marks);
  else
    std::snprintf(label, sizeof label, "%s: not found", mode.c_str());
  cv::putText(out, label, {6, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, black, 3, cv::LINE_AA);
  cv::putText(out, label, {6, 18}, cv::FONT_HERSHEY_SIMPLEX, 0.5, white, 1, cv::LINE_AA);
  return out;
}

// Where the annotated copy of `image` goes: DIR/<stem>.detect.png, with -2, -3, ...
// appended when two inputs share a stem.
fs::path draw_path(const fs::path& dir, const std::string& image, std::set<std::string>& used) {
  const std::string stem = fs::path(image).stem().string();
  std::string name = stem + ".detect.png";
  for (int n = 2; used.count(name); ++n) name = stem + "-" + std::to_string(n) + ".detect.png";
  used.insert(name);
  return dir / name;
}

int run_detect(const DetectOptions& opt) {
  vision::DetectorConfig cfg;
  cfg.tag.family = opt.family;
  cfg.tag.id = opt.tag_id;
  const auto detector = vision::make_detector(opt.mode, cfg);
  // Every annotated copy is checked before the first image is read and made visible
  // together at the end (a failed write leaves none of them).
  OutputSet outputs;
  std::vector<std::size_t> draw_out;
  if (!opt.draw_dir.empty()) {
    ensure_directory("--draw", opt.draw_dir);
    std::set<std::string> used_names;
    for (const std::string& path : opt.images)
      draw_out.push_back(outputs.add("--draw", draw_path(opt.draw_dir, path, used_names).string()));
  }

  bool any_failed = false;
  std::size_t index = 0;
  if (!opt.json)
    std::printf("%-40s %-6s %10s %10s %6s\n", "image", "found", "u", "v", "marks");
  for (const std::string& path : opt.images) {
    const std::size_t k = index++;
    nlohmann::ordered_json line;
    line["image"] = path;
    std::string error;
    cv::Mat img;
    try {
      img = vision::read_image(path);
    } catch (const std::invalid_argument& e) {
      error = std::string(e.what()).substr(path.size() + 2);  // "PATH: what"
    }

    // One bad image costs its own line; the others still run (exit 1 at the end).
    if (!error.empty()) {
      any_failed = true;
      std::cerr << "lfsim detect: " << path << ": " << error << '\n';
      if (opt.json) {
        line["found"] = false;
        line["error"] = error;
        std::cout << line.dump() << '\n';
      } else {
        std::printf("%-40s %-6s %s\n", path.c_str(), "error", error.c_str());
      }
      continue;
    }

    const vision::Detection d = detector->detect(img);
    if (opt.json) {
      line["found"] = d.found;
      if (d.found) {
        line["u"] = round3(d.u);
        line["v"] = round3(d.v);
        if (d.corners) {
          line["id"] = d.id;
          nlohmann::ordered_json c = nlohmann::ordered_json::array();
          for (const cv::Point2d& p : *d.corners) c.push_back({round3(p.x), round3(p.y)});
          line["corners"] = c;
        }
      }
      line["marks"] = d.marks;
      std::cout << line.dump() << '\n';
    } else if (d.found) {
      std::printf("%-40s %-6s %10.3f %10.3f %6d\n", path.c_str(), "yes", d.u, d.v, d.marks);
    } else {
      std::printf("%-40s %-6s %10s %10s %6d\n", path.c_str(), "no", "-", "-", d.marks);
    }
    if (!opt.draw_dir.empty()) outputs.put_image(draw_out[k], annotate(img, d, opt.mode));
  }
  outputs.commit();
  std::cout.flush();
  return any_failed ? kExitFailed : kExitOk;
}

const Register reg(10, [](CLI::App& root) {
  auto opt = std::make_shared<DetectOptions>();
  CLI::App* app = root.add_subcommand(
      "detect", "Find the red/green identifier's centre in images (PNG, JPEG, PPM)");
  app->add_option("--mode", opt->mode, "Detector: paper (Algorithm 1 exactly), refined "
                                       "(default; sub-pixel, multi-scale, cast-tolerant), "
                                       "opencv_baseline (HSV/contour baseline), apriltag, aruco "
                                       "(fiducial tags, docs/fiducials.md)")
      ->check(CLI::IsMember({"paper", "refined", "opencv_baseline", "apriltag", "aruco"}));
  app->add_option("--family", opt->family, "apriltag | aruco: tag family (default tag36h11 | DICT_4X4_50)");
  app->add_option("--tag-id", opt->tag_id, "apriltag | aruco: the tag id to report (default 0)");
  app->add_flag("--json", opt->json, "One JSON object per image and line");
  app->add_option("--draw", opt->draw_dir, "Write annotated copies into this directory");
  app->add_option("images", opt->images, "Image files")->required();
  return Command{app, [opt] { return run_detect(*opt); }};
});

}  // namespace
}  // namespace lfsim::cli
