// The tag libraries' own family tables, behind names (private to lfsim::vision).
#pragma once

#include <apriltag/apriltag.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <opencv2/aruco/dictionary.hpp>

#include <stdexcept>
#include <string>
#include <vector>

namespace lfsim::vision::detail {

// AprilTag's classic families: a black border square one cell inside a white quiet zone,
// the layout the renderer draws (apriltag_to_image).
struct AprilFamilyEntry {
  std::string name;
  apriltag_family_t* (*create)();
  void (*destroy)(apriltag_family_t*);
};
inline const std::vector<AprilFamilyEntry>& april_family_entries() {
  static const std::vector<AprilFamilyEntry> e{{"tag36h11", &tag36h11_create, &tag36h11_destroy},
                                               {"tag25h9", &tag25h9_create, &tag25h9_destroy},
                                               {"tag16h5", &tag16h5_create, &tag16h5_destroy}};
  return e;
}

// One family instance, owned (a detector must hold its own: apriltag_detector_add_family).
class AprilFamily {
 public:
  explicit AprilFamily(const std::string& name) {
    for (const AprilFamilyEntry& e : april_family_entries()) {
      if (e.name == name) {
        entry_ = &e;
        fam_ = e.create();
        return;
      }
    }
    throw std::invalid_argument("unknown apriltag family '" + name + "'");
  }
  ~AprilFamily() { entry_->destroy(fam_); }
  AprilFamily(const AprilFamily&) = delete;
  AprilFamily& operator=(const AprilFamily&) = delete;
  apriltag_family_t* get() const { return fam_; }

 private:
  const AprilFamilyEntry* entry_ = nullptr;
  apriltag_family_t* fam_ = nullptr;
};

struct ArucoFamilyEntry {
  std::string name;
  cv::aruco::PREDEFINED_DICTIONARY_NAME dictionary;
};
inline const std::vector<ArucoFamilyEntry>& aruco_family_entries() {
  using namespace cv::aruco;
  static const std::vector<ArucoFamilyEntry> e{
      {"DICT_4X4_50", DICT_4X4_50},     {"DICT_4X4_100", DICT_4X4_100},   {"DICT_4X4_250", DICT_4X4_250},
      {"DICT_4X4_1000", DICT_4X4_1000}, {"DICT_5X5_50", DICT_5X5_50},     {"DICT_5X5_100", DICT_5X5_100},
      {"DICT_5X5_250", DICT_5X5_250},   {"DICT_5X5_1000", DICT_5X5_1000}, {"DICT_6X6_50", DICT_6X6_50},
      {"DICT_6X6_100", DICT_6X6_100},   {"DICT_6X6_250", DICT_6X6_250},   {"DICT_6X6_1000", DICT_6X6_1000},
      {"DICT_7X7_50", DICT_7X7_50},     {"DICT_7X7_100", DICT_7X7_100},   {"DICT_7X7_250", DICT_7X7_250},
      {"DICT_7X7_1000", DICT_7X7_1000}, {"DICT_ARUCO_ORIGINAL", DICT_ARUCO_ORIGINAL}};
  return e;
}
inline cv::aruco::PREDEFINED_DICTIONARY_NAME aruco_dictionary(const std::string& name) {
  for (const ArucoFamilyEntry& e : aruco_family_entries())
    if (e.name == name) return e.dictionary;
  throw std::invalid_argument("unknown aruco family '" + name + "'");
}

}  // namespace lfsim::vision::detail
