// Fiducial tags beside the colour identifier: AprilTag (libapriltag 3) and ArUco (OpenCV's
// aruco module). The families and their bitmaps come from the libraries' own tables; no
// code of a tag is written here. docs/fiducials.md describes the layout and conventions.
//
// Layout of a tag's bitmap (tag_bitmap): n x n cells, row 0 at the top as the tag is
// printed, 0 = black, 255 = white. A ring of white cells (the quiet zone) surrounds the
// black border square of black_cells x black_cells cells, which holds the code. For
// AprilTag's classic families this is apriltag_to_image() itself (tag36h11: n = 10,
// black_cells = 8); for ArUco it is cv::aruco::drawMarker() at one pixel per cell with a
// one-cell border, padded with one white cell (DICT_4X4_50: n = 8, black_cells = 6).
//
// Corner order (TagCorners): each library's own, of the black border square's outer
// corners as the tag is printed (image v down):
//   apriltag: bottom-left, bottom-right, top-right, top-left (apriltag_detection_t::p,
//             counter-clockwise on screen)
//   aruco:    top-left, top-right, bottom-right, bottom-left (detectMarkers' corners,
//             clockwise on screen)
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <string>
#include <vector>

namespace lfsim::vision {

enum class TagKind { apriltag, aruco };

// "apriltag" | "aruco"; throws std::invalid_argument on another name, listing the allowed ones.
TagKind tag_kind(const std::string& name);
std::string tag_kind_name(TagKind kind);

struct TagFamily {
  std::string name;  // "tag36h11", "DICT_4X4_50", ...
  TagKind kind = TagKind::apriltag;
  int ids = 0;          // 1; codes in the family: ids 0 .. ids - 1 (from the library's table)
  int cells = 0;        // 1; n, the bitmap's side in cells, quiet zone included
  int black_cells = 0;  // 1; side of the black border square in cells
};

// Every family lfsim draws and detects, apriltag first, in a fixed order.
const std::vector<TagFamily>& tag_families();
// The names of tag_families() of one kind, or of both.
std::vector<std::string> tag_family_names(TagKind kind);
std::vector<std::string> tag_family_names();
// The family a scene gets when it names none: tag36h11 (apriltag), DICT_4X4_50 (aruco).
std::string default_tag_family(TagKind kind);
// Throws std::invalid_argument for a family unknown to `kind`, listing the allowed ones.
const TagFamily& tag_family(TagKind kind, const std::string& name);

// CV_8UC1, family.cells square, 0 / 255 (layout above). Throws std::invalid_argument for an
// id outside [0, family.ids).
cv::Mat tag_bitmap(TagKind kind, const std::string& family, int id);

// The black border square's four outer corners, in the kind's corner order (above).
using TagCorners = std::array<cv::Point2d, 4>;

}  // namespace lfsim::vision
