#include "lfsim/sim/dataset/coco.hpp"

#include "lfsim/sim/dataset/label_schema.hpp"

#include <opencv2/calib3d.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>

namespace lfsim::sim::dataset {
namespace {

using nlohmann::json;
using Point = std::array<double, 2>;

constexpr int kOutlineVerticesPerSide = 4;

// Sutherland-Hodgman against one half-plane: keeps the points with inside(p).
template <class Inside, class Cross>
std::vector<Point> clip(const std::vector<Point>& poly, Inside inside, Cross cross) {
  std::vector<Point> out;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Point& a = poly[i];
    const Point& b = poly[(i + 1) % poly.size()];
    const bool ia = inside(a), ib = inside(b);
    if (ia) out.push_back(a);
    if (ia != ib) out.push_back(cross(a, b));
  }
  return out;
}

// The polygon clipped to [0, w] x [0, h] (convex clip region, so the result is one polygon).
std::vector<Point> clip_to_image(std::vector<Point> poly, double w, double h) {
  for (int axis = 0; axis < 2; ++axis) {
    const double hi = axis == 0 ? w : h;
    for (const double bound : {0.0, hi}) {
      const bool low = bound == 0.0;
      poly = clip(
          poly, [&](const Point& p) { return low ? p[axis] >= bound : p[axis] <= bound; },
          [&](const Point& a, const Point& b) {
            const double t = (bound - a[axis]) / (b[axis] - a[axis]);
            Point p{a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])};
            p[axis] = bound;
            return p;
          });
      if (poly.empty()) return poly;
    }
  }
  return poly;
}

// Shoelace formula; positive for either orientation.
double polygon_area(const std::vector<Point>& poly) {
  double twice = 0.0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Point& a = poly[i];
    const Point& b = poly[(i + 1) % poly.size()];
    twice += a[0] * b[1] - b[0] * a[1];
  }
  return std::abs(twice) / 2.0;
}

// A rectangle on a plane seen by the camera, as an outline in our pixel convention
// (distorted). `plane`: points at plane coordinates (a, b), `distorted`: their pixels.
// Undistorted to normalised camera coordinates they are related to (a, b) by a
// homography (a plane seen by a pinhole), fitted to all of them (exact for four). The
// rectangle |a| <= ex, |b| <= ey has its vertices mapped through the homography and
// distorted again, so that the outline bends as the image does. nullopt when a vertex
// would lie behind the camera: the caller falls back to the points' own outline.
std::optional<std::vector<Point>> outline_on_plane(const json& labels, const std::vector<cv::Point2d>& plane,
                                                   const std::vector<cv::Point2d>& distorted, double ex, double ey) {
  std::vector<double> k;
  read_matrix(labels["camera"]["K"], 3, 3, k);
  const cv::Matx33d K(k[0], k[1], k[2], k[3], k[4], k[5], k[6], k[7], k[8]);
  std::vector<double> dist;
  for (const auto& d : labels["camera"]["dist"]) dist.push_back(d.get<double>());

  std::vector<cv::Point2d> normalised;
  cv::undistortPoints(distorted, normalised, K, dist, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-12));
  const cv::Mat H = cv::findHomography(plane, normalised, 0);
  if (H.empty()) return std::nullopt;

  // Clockwise on the image (rows grow downwards): top edge left to right, and so on.
  const std::array<Point, 4> corner{{{-ex, -ey}, {ex, -ey}, {ex, ey}, {-ex, ey}}};
  std::vector<cv::Point3d> rays;
  for (int side = 0; side < 4; ++side) {
    const Point& a = corner[side];
    const Point& b = corner[(side + 1) % 4];
    for (int s = 0; s < kOutlineVerticesPerSide; ++s) {
      const double t = static_cast<double>(s) / kOutlineVerticesPerSide;
      const double x = a[0] + t * (b[0] - a[0]), y = a[1] + t * (b[1] - a[1]);
      const cv::Vec3d q = cv::Matx33d(H) * cv::Vec3d(x, y, 1.0);
      if (!(q[2] > 0.0)) return std::nullopt;
      rays.emplace_back(q[0] / q[2], q[1] / q[2], 1.0);
    }
  }
  std::vector<cv::Point2d> px;
  cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, dist, px);
  std::vector<Point> out;
  for (const auto& p : px) out.push_back({p.x, p.y});
  return out;
}

// The checker plate's outline. The grid points lie on the plate's plane at checker
// coordinates (a, b) = (col - 1, row - 1) in units of the block width and height. The
// plate's edge is at |a| = 1 + border / block width, |b| = 1 + border / block height (no
// frame: the checker's edge).
std::optional<std::vector<Point>> plate_outline(const json& labels, const std::array<Point, kKeypoints>& grid) {
  double ex = 1.0, ey = 1.0;
  if (labels.contains("appearance") && labels["appearance"].contains("identifier")) {
    const json& id = labels["appearance"]["identifier"];
    const double block_h = id.at("block_size_m").get<double>();
    const double block_w = block_h * id.at("block_aspect").get<double>();
    const double border = id.at("frame_colour").get<std::string>() == "none" ? 0.0 : id.at("border_m").get<double>();
    if (block_h > 0.0 && block_w > 0.0) {
      ex += border / block_w;
      ey += border / block_h;
    }
  }
  std::vector<cv::Point2d> distorted, plane;
  for (std::size_t i = 0; i < kKeypoints; ++i) {
    distorted.emplace_back(grid[i][0], grid[i][1]);
    plane.emplace_back(static_cast<double>(i % 3) - 1.0, static_cast<double>(i / 3) - 1.0);
  }
  return outline_on_plane(labels, plane, distorted, ex, ey);
}

// The rest of an annotation, shared by the kinds: `outline` and `points` in our pixel
// convention, `hidden` per point (geometry covers it).
std::optional<IdentifierAnnotation> finish_annotation(MarkerKind kind, std::vector<Point> outline,
                                                      const std::vector<Point>& points, const std::vector<bool>& hidden,
                                                      int w, int h) {
  for (Point& p : outline) p = {p[0] + 0.5, p[1] + 0.5};
  outline = clip_to_image(std::move(outline), w, h);
  IdentifierAnnotation a;
  a.kind = kind;
  a.area = outline.size() >= 3 ? polygon_area(outline) : 0.0;
  if (!(a.area > 0.0)) return std::nullopt;
  double x0 = w, y0 = h, x1 = 0, y1 = 0;
  for (const Point& p : outline) {
    x0 = std::min(x0, p[0]);
    y0 = std::min(y0, p[1]);
    x1 = std::max(x1, p[0]);
    y1 = std::max(y1, p[1]);
  }
  a.bbox = {x0, y0, x1 - x0, y1 - y0};
  a.outline = std::move(outline);

  a.keypoints.resize(points.size());
  for (std::size_t k = 0; k < points.size(); ++k) {
    const double x = points[k][0] + 0.5, y = points[k][1] + 0.5;
    const bool inside = x >= 0.0 && x < w && y >= 0.0 && y < h;
    if (!inside) {
      a.keypoints[k] = {0.0, 0.0, 0.0};
      continue;
    }
    a.keypoints[k] = {x, y, hidden[k] ? 1.0 : 2.0};
    ++a.labelled;
  }
  return a;
}

// Where a tag's keypoint k (top-left, top-right, bottom-right, bottom-left as printed)
// is in its labels' corners_px, which hold each library's own order
// (lfsim/vision/fiducial.hpp): apriltag bottom-left, bottom-right, top-right, top-left;
// aruco top-left, top-right, bottom-right, bottom-left.
std::size_t tag_corner_index(MarkerKind kind, std::size_t k) { return kind == MarkerKind::apriltag ? 3 - k : k; }

std::optional<IdentifierAnnotation> tag_annotation(const json& labels, MarkerKind kind) {
  const int w = labels.at("camera").at("width").get<int>();
  const int h = labels.at("camera").at("height").get<int>();
  const json& id = labels.at("identifier");
  const json& tag = id.at("tag");
  if (!id.at("visible").get<bool>() || !tag.at("corners_px").is_array() || !id.at("centre_px").is_array())
    return std::nullopt;
  // --missing-points zeros writes corners behind the camera as zeros, every corner v = 0.
  if (tag.contains("corners_visibility") &&
      std::all_of(tag["corners_visibility"].begin(), tag["corners_visibility"].end(), [](const json& v) { return v == 0; }))
    return std::nullopt;
  std::vector<Point> points;
  std::vector<bool> hidden;
  std::vector<cv::Point2d> distorted, plane;
  // Plane coordinates of the black square as printed, in units of its half side, b down.
  const std::array<Point, 4> printed{{{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}};
  for (std::size_t k = 0; k < 4; ++k) {
    const std::size_t i = tag_corner_index(kind, k);
    const json& c = tag["corners_px"][i];
    points.push_back({c[0].get<double>(), c[1].get<double>()});
    hidden.push_back(tag.contains("corners_occluded") && tag["corners_occluded"][i].get<bool>());
    distorted.emplace_back(points.back()[0], points.back()[1]);
    plane.emplace_back(printed[k][0], printed[k][1]);
  }
  // The tag's centre is the checker's: grid point g11, tested for occlusion as such.
  points.push_back({id["centre_px"][0].get<double>(), id["centre_px"][1].get<double>()});
  hidden.push_back(id.contains("grid_occluded") && id["grid_occluded"][4].get<bool>());

  std::optional<std::vector<Point>> square;
  try {
    square = outline_on_plane(labels, plane, distorted, 1.0, 1.0);
  } catch (const cv::Exception&) {
    // No camera in the labels (see identifier_annotation): the corners stand in.
  }
  std::vector<Point> outline = square ? std::move(*square) : std::vector<Point>(points.begin(), points.begin() + 4);
  return finish_annotation(kind, std::move(outline), points, hidden, w, h);
}

}  // namespace

// Measured by lfsim_eval_keypoint_sigmas on 1000 samples of scenes/dataset-randomised.yaml
// (722 annotations used), pooled by kind (docs/datasets.md, "OKS sigmas"):
// g00 g01 g02 / g10 g11 g12 / g20 g21 g22.
const std::array<double, kKeypoints> kKeypointOksSigmas = {0.0202, 0.0157, 0.0202, 0.0157, 0.0087,
                                                           0.0157, 0.0202, 0.0157, 0.0202};

// Measured the same way on 500 samples each of the randomised scene as apriltag and aruco
// (284 annotations used), corners pooled over both kinds, then the centre taken as the
// refined corners' diagonals' intersection (docs/datasets.md, "OKS sigmas"):
// top-left, top-right, bottom-right, bottom-left, centre.
const std::array<double, kTagKeypoints> kTagKeypointOksSigmas = {0.0107, 0.0107, 0.0107, 0.0107, 0.0025};

const std::array<const char*, kKeypoints>& keypoint_names() {
  static const std::array<const char*, kKeypoints> names{"g00", "g01", "g02", "g10", "g11",
                                                         "g12", "g20", "g21", "g22"};
  return names;
}

MarkerKind marker_kind(const json& labels) {
  const json& id = labels.at("identifier");
  if (!id.contains("tag")) return MarkerKind::checker;
  return id["tag"].at("kind").get<std::string>() == "aruco" ? MarkerKind::aruco : MarkerKind::apriltag;
}

const KeypointSchema& keypoint_schema(MarkerKind kind) {
  static const std::array<KeypointSchema, 3> schemas = [] {
    std::array<KeypointSchema, 3> s;
    KeypointSchema& c = s[0];
    c.category_id = 1;
    c.name = "identifier";
    c.keypoints.assign(keypoint_names().begin(), keypoint_names().end());
    c.oks_sigmas.assign(kKeypointOksSigmas.begin(), kKeypointOksSigmas.end());
    // The grid lines; keypoint numbers are 1-based (COCO): 1..9 = g00..g22.
    auto g = [](int r, int col) { return 1 + 3 * r + col; };
    for (int r = 0; r < 3; ++r)
      for (int col = 0; col < 2; ++col) c.skeleton.push_back({g(r, col), g(r, col + 1)});
    for (int col = 0; col < 3; ++col)
      for (int r = 0; r < 2; ++r) c.skeleton.push_back({g(r, col), g(r + 1, col)});
    // A horizontal flip swaps the columns: g00 <-> g02, g10 <-> g12, g20 <-> g22.
    for (int k = 0; k < static_cast<int>(kKeypoints); ++k) c.flip_idx.push_back(3 * (k / 3) + 2 - k % 3);
    for (int t = 1; t <= 2; ++t) {
      KeypointSchema& a = s[static_cast<std::size_t>(t)];
      a.category_id = 1 + t;
      a.name = t == 1 ? "apriltag" : "aruco";
      a.keypoints = {"top_left", "top_right", "bottom_right", "bottom_left", "centre"};
      a.oks_sigmas.assign(kTagKeypointOksSigmas.begin(), kTagKeypointOksSigmas.end());
      a.skeleton = {{1, 2}, {2, 3}, {3, 4}, {4, 1}};  // the black square's sides
      a.flip_idx = {1, 0, 3, 2, 4};                    // left and right swap
    }
    return s;
  }();
  return schemas[static_cast<std::size_t>(kind)];
}

std::optional<IdentifierAnnotation> identifier_annotation(const json& labels) {
  const MarkerKind kind = marker_kind(labels);
  if (kind != MarkerKind::checker) return tag_annotation(labels, kind);
  const int w = labels.at("camera").at("width").get<int>();
  const int h = labels.at("camera").at("height").get<int>();
  const json& id = labels.at("identifier");
  if (!id.at("visible").get<bool>() || !id.at("grid_px").is_array()) return std::nullopt;
  // --missing-points zeros writes a grid behind the camera as zeros, every point v = 0.
  if (id.contains("grid_visibility") &&
      std::all_of(id["grid_visibility"].begin(), id["grid_visibility"].end(), [](const json& v) { return v == 0; }))
    return std::nullopt;
  const json* occluded = id.contains("grid_occluded") ? &id["grid_occluded"] : nullptr;

  std::array<Point, kKeypoints> grid;
  for (std::size_t k = 0; k < kKeypoints; ++k) grid[k] = {id["grid_px"][k][0].get<double>(), id["grid_px"][k][1].get<double>()};

  std::vector<Point> outline;
  std::optional<std::vector<Point>> plate;
  try {
    plate = plate_outline(labels, grid);
  } catch (const cv::Exception&) {
    // Labels that pass the schema but describe no camera (a zero focal length in a file
    // dataset-check reads): the checker's corners stand in for the outline.
  }
  if (plate) {
    outline = std::move(*plate);
  } else {
    for (std::size_t k : {0, 2, 8, 6}) outline.push_back(grid[k]);
  }
  std::vector<bool> hidden(kKeypoints, false);
  for (std::size_t k = 0; k < kKeypoints && occluded; ++k) hidden[k] = (*occluded)[k].get<bool>();
  return finish_annotation(kind, std::move(outline), std::vector<Point>(grid.begin(), grid.end()), hidden, w, h);
}

json coco_category(MarkerKind kind) {
  const KeypointSchema& s = keypoint_schema(kind);
  json skeleton = json::array();
  for (const auto& e : s.skeleton) skeleton.push_back({e[0], e[1]});
  json names = json::array();
  for (const char* n : s.keypoints) names.push_back(n);
  return {{"id", s.category_id},
          {"name", s.name},
          {"supercategory", "marker"},
          {"keypoints", names},
          {"skeleton", skeleton},
          {"kpt_oks_sigmas", s.oks_sigmas}};
}

json build_coco(const std::vector<std::pair<std::string, json>>& samples) {
  json images = json::array(), annotations = json::array();
  std::set<MarkerKind> kinds;
  for (const auto& [file, labels] : samples) {
    const auto index = labels.at("index").get<std::uint64_t>();
    const int w = labels.at("camera").at("width").get<int>();
    const int h = labels.at("camera").at("height").get<int>();
    images.push_back({{"id", index}, {"file_name", file}, {"width", w}, {"height", h}});
    kinds.insert(marker_kind(labels));
    const std::optional<IdentifierAnnotation> a = identifier_annotation(labels);
    if (!a) continue;
    json kp = json::array(), polygon = json::array();
    for (const auto& p : a->keypoints) kp.insert(kp.end(), {p[0], p[1], static_cast<int>(p[2])});
    for (const Point& p : a->outline) polygon.insert(polygon.end(), {p[0], p[1]});
    annotations.push_back({{"id", index + 1},
                           {"image_id", index},
                           {"category_id", keypoint_schema(a->kind).category_id},
                           {"segmentation", json::array({polygon})},
                           {"bbox", a->bbox},
                           {"area", a->area},
                           {"iscrowd", 0},
                           {"keypoints", kp},
                           {"num_keypoints", a->labelled}});
  }
  if (kinds.empty()) kinds.insert(MarkerKind::checker);
  json categories = json::array();
  for (const MarkerKind k : kinds) categories.push_back(coco_category(k));  // enum order = id order
  return {{"info", {{"description", "lfsim synthetic leader-follower identifier dataset"}}},
          {"licenses", json::array()},
          {"images", images},
          {"annotations", annotations},
          {"categories", categories}};
}

std::string yolo_label_text(const json& labels) {
  const std::optional<IdentifierAnnotation> a = identifier_annotation(labels);
  if (!a) return "";
  const double w = labels["camera"]["width"].get<double>(), h = labels["camera"]["height"].get<double>();
  // %.6f: 1e-6 of a 10000-pixel image is 0.01 px. The values are already in [0, 1]
  // (outline and keypoints are inside the image, v = 0 points at 0, 0).
  std::string line = "0";
  char buf[64];
  const auto put = [&](double v) {
    std::snprintf(buf, sizeof buf, " %.6f", std::clamp(v, 0.0, 1.0));
    line += buf;
  };
  put((a->bbox[0] + a->bbox[2] / 2.0) / w);
  put((a->bbox[1] + a->bbox[3] / 2.0) / h);
  put(a->bbox[2] / w);
  put(a->bbox[3] / h);
  for (const auto& p : a->keypoints) {
    put(p[0] / w);
    put(p[1] / h);
    line += p[2] == 0.0 ? " 0" : p[2] == 1.0 ? " 1" : " 2";
  }
  return line + "\n";
}

MarkerKind yolo_kind(const std::vector<std::pair<std::uint64_t, MarkerKind>>& kinds) {
  if (kinds.empty()) return MarkerKind::checker;
  for (const auto& [index, kind] : kinds)
    if (kind != kinds.front().second)
      throw std::runtime_error(std::string("yolo: sample ") + std::to_string(kinds.front().first) + " shows " +
                               keypoint_schema(kinds.front().second).name + ", sample " + std::to_string(index) +
                               " " + keypoint_schema(kind).name +
                               "; YOLO pose has one kpt_shape per dataset (write --format coco, one category per kind)");
  return kinds.front().second;
}

std::string yolo_dataset_yaml(MarkerKind kind) {
  const KeypointSchema& s = keypoint_schema(kind);
  std::string flip, names;
  for (std::size_t k = 0; k < s.flip_idx.size(); ++k) flip += (k ? ", " : "") + std::to_string(s.flip_idx[k]);
  for (std::size_t k = 0; k < s.keypoints.size(); ++k) names += std::string(k ? " " : "") + s.keypoints[k];
  const std::string what = kind == MarkerKind::checker ? " (the checker's 3x3 grid, row by row)"
                                                       : " (the tag's black square as printed, then its centre)";
  return "# lfsim identifier keypoints, Ultralytics YOLO pose format (docs/datasets.md, \"yolo\").\n"
         "# No `path`: the folder of this file is the dataset root. train and val are the\n"
         "# same images; split them (e.g. by index) for a held-out set. Keypoints, in order:\n"
         "# " + names + what + ".\n"
         "train: images\n"
         "val: images\n"
         "kpt_shape: [" + std::to_string(s.keypoints.size()) + ", 3]\n"
         "flip_idx: [" + flip + "]\n"
         "names:\n"
         "  0: " + s.name + "\n";
}

}  // namespace lfsim::sim::dataset
