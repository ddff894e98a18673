#include "lfsim/vision/fiducial.hpp"

#include "fiducial/tag_library.hpp"

#include <opencv2/aruco.hpp>
#include <opencv2/imgproc.hpp>

#include <stdexcept>

namespace lfsim::vision {

namespace {

std::string join(const std::vector<std::string>& v) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + v[i];
  return out;
}

std::vector<TagFamily> build_families() {
  std::vector<TagFamily> out;
  for (const detail::AprilFamilyEntry& e : detail::april_family_entries()) {
    const detail::AprilFamily fam(e.name);
    out.push_back({e.name, TagKind::apriltag, static_cast<int>(fam.get()->ncodes), fam.get()->total_width,
                   fam.get()->width_at_border});
  }
  for (const detail::ArucoFamilyEntry& e : detail::aruco_family_entries()) {
    const cv::Ptr<cv::aruco::Dictionary> d = cv::aruco::getPredefinedDictionary(e.dictionary);
    // drawMarker's one-cell black border, then lfsim's one-cell white quiet zone.
    out.push_back({e.name, TagKind::aruco, d->bytesList.rows, d->markerSize + 4, d->markerSize + 2});
  }
  return out;
}

}  // namespace

TagKind tag_kind(const std::string& name) {
  if (name == "apriltag") return TagKind::apriltag;
  if (name == "aruco") return TagKind::aruco;
  throw std::invalid_argument("unknown tag kind '" + name + "' (allowed: apriltag, aruco)");
}

std::string tag_kind_name(TagKind kind) { return kind == TagKind::apriltag ? "apriltag" : "aruco"; }

const std::vector<TagFamily>& tag_families() {
  static const std::vector<TagFamily> families = build_families();
  return families;
}

std::vector<std::string> tag_family_names(TagKind kind) {
  std::vector<std::string> out;
  for (const TagFamily& f : tag_families())
    if (f.kind == kind) out.push_back(f.name);
  return out;
}

std::vector<std::string> tag_family_names() {
  std::vector<std::string> out;
  for (const TagFamily& f : tag_families()) out.push_back(f.name);
  return out;
}

std::string default_tag_family(TagKind kind) { return kind == TagKind::apriltag ? "tag36h11" : "DICT_4X4_50"; }

const TagFamily& tag_family(TagKind kind, const std::string& name) {
  for (const TagFamily& f : tag_families())
    if (f.kind == kind && f.name == name) return f;
  throw std::invalid_argument("unknown " + tag_kind_name(kind) + " family '" + name +
                              "' (allowed: " + join(tag_family_names(kind)) + ")");
}

cv::Mat tag_bitmap(TagKind kind, const std::string& family, int id) {
  const TagFamily& f = tag_family(kind, family);
  if (id < 0 || id >= f.ids) {
    throw std::invalid_argument(family + ": id " + std::to_string(id) + " out of range (allowed 0.." +
                                std::to_string(f.ids - 1) + ")");
  }
  if (kind == TagKind::apriltag) {
    const detail::AprilFamily fam(family);
    image_u8_t* im = apriltag_to_image(fam.get(), id);
    cv::Mat out(im->height, im->width, CV_8UC1);
    for (int r = 0; r < im->height; ++r)
      for (int c = 0; c < im->width; ++c) out.at<unsigned char>(r, c) = im->buf[r * im->stride + c];
    image_u8_destroy(im);
    return out;
  }
  const cv::Ptr<cv::aruco::Dictionary> d = cv::aruco::getPredefinedDictionary(detail::aruco_dictionary(family));
  cv::Mat marker;
  // One pixel per cell: drawMarker copies its bit grid unscaled.
  cv::aruco::drawMarker(d, id, d->markerSize + 2, marker, 1);
  cv::Mat out;
  cv::copyMakeBorder(marker, out, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(255));
  return out;
}

}  // namespace lfsim::vision
