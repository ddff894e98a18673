#include "lfsim/sim/dataset/coco.hpp"

#include <algorithm>
#include <array>

namespace lfsim::sim::dataset {

nlohmann::json coco_category() {
  // Keypoint numbers in the skeleton are 1-based (COCO): 1 = centre, 2..10 = g00..g22.
  nlohmann::json skeleton = nlohmann::json::array();
  auto g = [](int r, int c) { return 2 + 3 * r + c; };
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 2; ++c) skeleton.push_back({g(r, c), g(r, c + 1)});
  for (int c = 0; c < 3; ++c)
    for (int r = 0; r < 2; ++r) skeleton.push_back({g(r, c), g(r + 1, c)});
  return {{"id", 1},
          {"name", "identifier"},
          {"supercategory", "marker"},
          {"keypoints", {"centre", "g00", "g01", "g02", "g10", "g11", "g12", "g20", "g21", "g22"}},
          {"skeleton", skeleton}};
}

nlohmann::json build_coco(const std::vector<std::pair<std::string, nlohmann::json>>& samples) {
  nlohmann::json images = nlohmann::json::array(), annotations = nlohmann::json::array();
  for (const auto& [file, labels] : samples) {
    const auto index = labels.at("index").get<std::uint64_t>();
    const int w = labels.at("camera").at("width").get<int>();
    const int h = labels.at("camera").at("height").get<int>();
    images.push_back({{"id", index}, {"file_name", file}, {"width", w}, {"height", h}});

    const auto& id = labels.at("identifier");
    if (!id.at("visible").get<bool>()) continue;
    const nlohmann::json* occluded = id.contains("grid_occluded") ? &id["grid_occluded"] : nullptr;

    std::array<std::array<double, 2>, 10> pts;
    std::array<bool, 10> hidden{};
    pts[0] = {id["centre_px"][0].get<double>(), id["centre_px"][1].get<double>()};
    for (std::size_t k = 0; k < 9; ++k) {
      pts[k + 1] = {id["grid_px"][k][0].get<double>(), id["grid_px"][k][1].get<double>()};
      if (occluded) hidden[k + 1] = (*occluded)[k].get<bool>();
    }
    hidden[0] = hidden[5];  // the centre is grid point g11

    double x0 = w, y0 = h, x1 = 0, y1 = 0;
    for (std::size_t k = 1; k < 10; ++k) {
      x0 = std::min(x0, pts[k][0] + 0.5);
      y0 = std::min(y0, pts[k][1] + 0.5);
      x1 = std::max(x1, pts[k][0] + 0.5);
      y1 = std::max(y1, pts[k][1] + 0.5);
    }
    x0 = std::clamp(x0, 0.0, double(w));
    x1 = std::clamp(x1, 0.0, double(w));
    y0 = std::clamp(y0, 0.0, double(h));
    y1 = std::clamp(y1, 0.0, double(h));
    if (!(x1 > x0 && y1 > y0)) continue;

    nlohmann::json kp = nlohmann::json::array();
    int labelled = 0;
    for (std::size_t k = 0; k < 10; ++k) {
      const double x = pts[k][0] + 0.5, y = pts[k][1] + 0.5;
      const bool inside = x >= 0.0 && x < w && y >= 0.0 && y < h;
      if (!inside) {
        kp.insert(kp.end(), {0.0, 0.0, 0});
        continue;
      }
      kp.insert(kp.end(), {x, y, hidden[k] ? 1 : 2});
      ++labelled;
    }
    annotations.push_back({{"id", index + 1},
                           {"image_id", index},
                           {"category_id", 1},
                           {"bbox", {x0, y0, x1 - x0, y1 - y0}},
                           {"area", (x1 - x0) * (y1 - y0)},
                           {"iscrowd", 0},
                           {"keypoints", kp},
                           {"num_keypoints", labelled}});
  }
  return {{"info", {{"description", "lfsim synthetic leader-follower identifier dataset"}}},
          {"licenses", nlohmann::json::array()},
          {"images", images},
          {"annotations", annotations},
          {"categories", {coco_category()}}};
}

}  // namespace lfsim::sim::dataset
