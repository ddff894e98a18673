// Recommended OKS sigmas of the checker's 9 keypoints and a tag's 5 (docs/datasets.md, "OKS sigmas"),
// from a COCO dataset written by `lfsim dataset --format coco`.
//
// COCO's sigmas are the spread of human annotators' clicks around the true point, over
// the object's scale s = sqrt(area). lfsim's labels are exact (projected geometry); what
// limits a keypoint is how sharply the image locates it. So the reference here is an
// image-based localiser, independent of the labels: cv::cornerSubPix on red minus green
// (where every grid point is a feature: the centre a saddle, the edge midpoints
// T-junctions of the two inks and the frame, the outer corners L-corners; in grey the
// inks' edges can all but vanish), blurred by a 1 px Gaussian as lfsim_eval_render_edges
// does, so that its gradient weights are not biased by a sharp step; started at the
// label, with a window of a quarter of the shortest grid step. Its offset from the label, d (px), over s gives
// per keypoint k
//
//     sigma_k = sqrt( sum over samples of |d / s|^2 / (2 n) )
//
// the per-axis RMS of the normalised offset, the same quantity as COCO's per-axis
// annotator spread. With kappa = 2 sigma (pycocotools' computeOks), a point off by that
// typical amount scores exp(-1/4) = 0.78. A search that runs off by more than half a
// grid step (it found another edge) is counted as failed and left out.
//
// The plate's four corners are alike, and so are its four edge midpoints, whatever the
// pose and light: the recommended sigmas pool each kind (corners, edge midpoints, centre),
// sqrt of the mean of sigma_k^2 over the kind, so that no point carries its sample's noise.
//
// A tag's annotations (categories apriltag and aruco: top-left, top-right, bottom-right,
// bottom-left, centre) are measured the same way on grey (the mean of the channels), 1 px
// blur: each outer corner of the black square is an L-corner against the white quiet
// zone, refined with a window of half a code cell of tag36h11 (a sixteenth of the
// square's side, at least 2 px, so squares of 32 px and more), failed beyond two
// windows. The centre is no image feature of its own: it is taken where detectors take
// it, the intersection of the refined corners' diagonals (the projective centre), and its
// offset from the label measured (left out when a corner failed).
//
//   lfsim_eval_keypoint_sigmas DIR
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace {

int tags_used = 0;

// The tags' sigmas (categories 2 and 3); returns non-zero when an image does not decode.
int measure_tags(const std::string& dir, const nlohmann::json& coco, const std::map<std::uint64_t, std::string>& files) {
  constexpr int kK = 5;  // top-left, top-right, bottom-right, bottom-left, centre
  std::array<double, kK> sum_sq{};
  std::array<int, kK> n{}, failed{};
  std::array<std::vector<double>, kK> offsets_px;
  for (const auto& a : coco["annotations"]) {
    const int category = a["category_id"].get<int>();
    if ((category != 2 && category != 3) || a["num_keypoints"].get<int>() != kK) continue;
    const auto& kp = a["keypoints"];
    bool all_visible = true;
    for (int k = 0; k < kK; ++k) all_visible = all_visible && kp[3 * k + 2].get<int>() == 2;
    if (!all_visible) continue;
    std::array<cv::Point2d, kK> label;
    for (int k = 0; k < kK; ++k) label[k] = {kp[3 * k].get<double>() - 0.5, kp[3 * k + 1].get<double>() - 0.5};
    double side = 1e30;
    for (int k = 0; k < 4; ++k) side = std::min(side, cv::norm(label[(k + 1) % 4] - label[k]));
    const int win = static_cast<int>(std::floor(side / 16.0));
    if (win < 2) continue;
    const std::string& file = files.at(a["image_id"].get<std::uint64_t>());
    const cv::Mat bgr = cv::imread(dir + "/images/" + file);
    if (bgr.empty()) {
      std::fprintf(stderr, "%s: cannot decode\n", file.c_str());
      return 1;
    }
    cv::Mat grey, f, blurred;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    grey.convertTo(f, CV_32F);
    cv::GaussianBlur(f, blurred, cv::Size(0, 0), 1.0);
    const double s = std::sqrt(a["area"].get<double>());
    ++tags_used;
    std::array<cv::Point2d, 4> refined;
    bool all_found = true;
    for (int k = 0; k < 4; ++k) {
      std::vector<cv::Point2f> p{cv::Point2f(static_cast<float>(label[k].x), static_cast<float>(label[k].y))};
      cv::cornerSubPix(blurred, p, cv::Size(win, win), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 100, 1e-4));
      refined[k] = {p[0].x, p[0].y};
      const double dx = p[0].x - label[k].x, dy = p[0].y - label[k].y;
      if (std::hypot(dx, dy) > 2.0 * win) {
        ++failed[k];
        all_found = false;
        continue;
      }
      sum_sq[k] += (dx * dx + dy * dy) / (s * s);
      ++n[k];
      offsets_px[k].push_back(std::hypot(dx, dy));
    }
    if (!all_found) {
      ++failed[4];
      continue;
    }
    // Diagonals top-left -> bottom-right and top-right -> bottom-left, as lines
    // l = p x q in homogeneous coordinates; they meet at l1 x l2.
    const auto h = [](const cv::Point2d& p) { return cv::Vec3d(p.x, p.y, 1.0); };
    const cv::Vec3d c = h(refined[0]).cross(h(refined[2])).cross(h(refined[1]).cross(h(refined[3])));
    if (std::abs(c[2]) < 1e-12) continue;
    const double dx = c[0] / c[2] - label[4].x, dy = c[1] / c[2] - label[4].y;
    sum_sq[4] += (dx * dx + dy * dy) / (s * s);
    ++n[4];
    offsets_px[4].push_back(std::hypot(dx, dy));
  }
  if (tags_used == 0) return 0;
  static const char* names[kK] = {"top_left", "top_right", "bottom_right", "bottom_left", "centre"};
  std::printf("%d tag annotations with all 5 keypoints visible and a side of at least 32 px\n", tags_used);
  std::printf("keypoint          n  failed  median |d| px  sigma\n");
  double corner_sq = 0.0, corner_n = 0.0;
  for (int k = 0; k < kK; ++k) {
    auto& v = offsets_px[k];
    std::sort(v.begin(), v.end());
    const double median = v.empty() ? 0.0 : v[v.size() / 2];
    const double sigma = n[k] ? std::sqrt(sum_sq[k] / (2.0 * n[k])) : 0.0;
    std::printf("%-13s %6d  %6d  %13.3f  %.4f\n", names[k], n[k], failed[k], median, sigma);
    if (k < 4) {
      corner_sq += sum_sq[k];
      corner_n += n[k];
    }
  }
  const double corner = corner_n > 0.0 ? std::sqrt(corner_sq / (2.0 * corner_n)) : 0.0;
  const double centre = n[4] ? std::sqrt(sum_sq[4] / (2.0 * n[4])) : 0.0;
  std::printf("tag kpt_oks_sigmas (pooled: corners, centre) = [%.4f, %.4f, %.4f, %.4f, %.4f]\n", corner, corner, corner,
              corner, centre);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: lfsim_eval_keypoint_sigmas DIR (a dataset written with --format coco)\n");
    return 2;
  }
  const std::string dir = argv[1];
  std::ifstream in(dir + "/annotations.json");
  if (!in) {
    std::fprintf(stderr, "%s/annotations.json: cannot read\n", dir.c_str());
    return 2;
  }
  nlohmann::json coco;
  try {
    coco = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s/annotations.json: %s\n", dir.c_str(), e.what());
    return 2;
  }
  std::map<std::uint64_t, std::string> files;
  for (const auto& im : coco["images"]) files[im["id"].get<std::uint64_t>()] = im["file_name"].get<std::string>();

  if (measure_tags(dir, coco, files) != 0) return 1;

  constexpr int kK = 9;
  std::array<double, kK> sum_sq{};
  std::array<int, kK> n{}, failed{};
  std::array<std::vector<double>, kK> offsets_px;
  int used = 0;
  for (const auto& a : coco["annotations"]) {
    const auto& kp = a["keypoints"];
    if (a["category_id"].get<int>() != 1 || a["num_keypoints"].get<int>() != kK) continue;  // every point inside the image
    bool all_visible = true;
    for (int k = 0; k < kK; ++k) all_visible = all_visible && kp[3 * k + 2].get<int>() == 2;
    if (!all_visible) continue;
    const cv::Mat bgr = cv::imread(dir + "/images/" + files.at(a["image_id"].get<std::uint64_t>()));
    if (bgr.empty()) {
      std::fprintf(stderr, "%s: cannot decode\n", files.at(a["image_id"].get<std::uint64_t>()).c_str());
      return 1;
    }
    cv::Mat f, blurred;
    bgr.convertTo(f, CV_32FC3);
    std::vector<cv::Mat> ch;
    cv::split(f, ch);
    cv::GaussianBlur(ch[2] - ch[1], blurred, cv::Size(0, 0), 1.0);
    // Labels in lfsim's pixel convention (pixel centres at integers), as cornerSubPix has it.
    std::array<cv::Point2d, kK> label;
    for (int k = 0; k < kK; ++k) label[k] = {kp[3 * k].get<double>() - 0.5, kp[3 * k + 1].get<double>() - 0.5};
    double step = 1e30;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        const int i = 3 * r + c;
        if (c < 2) step = std::min(step, cv::norm(label[i + 1] - label[i]));
        if (r < 2) step = std::min(step, cv::norm(label[i + 3] - label[i]));
      }
    const int win = static_cast<int>(std::floor(step / 4.0));
    if (win < 2) continue;  // too small to localise anything
    const double s = std::sqrt(a["area"].get<double>());
    ++used;
    for (int k = 0; k < kK; ++k) {
      std::vector<cv::Point2f> p{cv::Point2f(static_cast<float>(label[k].x), static_cast<float>(label[k].y))};
      cv::cornerSubPix(blurred, p, cv::Size(win, win), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 100, 1e-4));
      const double dx = p[0].x - label[k].x, dy = p[0].y - label[k].y;
      const double d = std::hypot(dx, dy);
      if (d > step / 2.0) {
        ++failed[k];
        continue;
      }
      sum_sq[k] += (dx * dx + dy * dy) / (s * s);
      ++n[k];
      offsets_px[k].push_back(d);
    }
  }
  static const char* names[kK] = {"g00", "g01", "g02", "g10", "g11", "g12", "g20", "g21", "g22"};
  if (used == 0 && tags_used > 0) return 0;  // a tag dataset
  std::printf("%d annotations with all 9 keypoints visible and a grid step of at least 8 px\n", used);
  std::printf("keypoint      n  failed  median |d| px  sigma\n");
  std::string list;
  for (int k = 0; k < kK; ++k) {
    auto& v = offsets_px[k];
    std::sort(v.begin(), v.end());
    const double median = v.empty() ? 0.0 : v[v.size() / 2];
    const double sigma = n[k] ? std::sqrt(sum_sq[k] / (2.0 * n[k])) : 0.0;
    std::printf("%-8s %6d  %6d  %13.3f  %.4f\n", names[k], n[k], failed[k], median, sigma);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%s%.4f", k ? ", " : "", sigma);
    list += buf;
  }
  std::printf("per keypoint: [%s]\n", list.c_str());
  // Pooled by kind: corners g00 g02 g20 g22, edge midpoints g01 g10 g12 g21, centre g11.
  const std::array<int, kK> kind{0, 1, 0, 1, 2, 1, 0, 1, 0};
  std::array<double, 3> sq{}, cnt{};
  for (int k = 0; k < kK; ++k) {
    sq[kind[k]] += sum_sq[k];
    cnt[kind[k]] += n[k];
  }
  std::string pooled;
  for (int k = 0; k < kK; ++k) {
    const int c = kind[k];
    char buf[32];
    std::snprintf(buf, sizeof buf, "%s%.4f", k ? ", " : "", cnt[c] > 0.0 ? std::sqrt(sq[c] / (2.0 * cnt[c])) : 0.0);
    pooled += buf;
  }
  std::printf("kpt_oks_sigmas (pooled: corners, edge midpoints, centre) = [%s]\n", pooled.c_str());
  return used > 0 || tags_used > 0 ? 0 : 1;
}
