// Rigid-body geometry shared by the world, the renderer and the labels: where the
// follower's camera is and where the leader's identifier is, from planar poses.
// Frames: lfsim/core/frames.hpp.
#pragma once

#include "lfsim/core/frames.hpp"
#include "lfsim/sim/world_config.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <opencv2/core.hpp>

#include <array>
#include <optional>

namespace lfsim::sim {

// Distance from a robot's body centre to its front (and rear) edge: footprint[0] / 2.
double half_length(const RobotConfig& cfg);

// The pose of the follower's camera in the world: maps points in the OpenCV camera
// frame C (x right, y down, z forward) into W. The mount is given in the follower
// frame F (origin at the front-edge centre, X right, Y forward, Z up): optical centre
// at (lateral_m, forward_m, height_m); the optical axis starts along +Y, is yawed by
// yaw_deg about Z (positive turns it to the left) and then pitched down by tilt_deg.
Eigen::Isometry3d camera_pose_world(const Pose2& follower, const RobotConfig& follower_cfg);

// The pose of the follower frame F in the world (maps F points into W).
Eigen::Isometry3d follower_frame_world(const Pose2& follower, const RobotConfig& follower_cfg);

// The identifier plate on the leader's back, in the world.
struct IdentifierGeometry {
  Eigen::Vector3d centre;  // m, W: the checker's centre (the saddle point)
  Eigen::Vector3d right;   // unit, W: left-to-right as seen from behind (= leader's right)
  Eigen::Vector3d up;      // unit, W: +z
  Eigen::Vector3d normal;  // unit, W: the plate faces backward (-heading)
  double block_m = 0.0;    // m, height of one block (identifier.block_size_m); a tag: half
                           // its bitmap's side (TagLayout::half_side_m)
  double block_w_m = 0.0;  // m, width of one block (block_aspect x block_m); a tag: = block_m
  // The 3x3 grid points of the 2x2 checker, row by row as seen from behind, top row
  // first, left to right: grid[3*r + c] = centre + (c-1) w right + (1-r) b up.
  std::array<Eigen::Vector3d, 9> grid;
};

// Plate geometry for a leader at `leader`: the plate lies in the vertical plane
// identifier.back_offset_m behind the leader's rear edge (body centre minus
// footprint[0]/2 along the heading), checker centre at identifier.centre_height_m.
IdentifierGeometry identifier_geometry(const Pose2& leader, const RobotConfig& leader_cfg);

// A fiducial tag's layout on the plate (identifier.kind apriltag | aruco; docs/fiducials.md):
// its bitmap (lfsim/vision/fiducial.hpp), square cells of cell_m, centred on the plate's centre.
struct TagLayout {
  vision::TagKind kind = vision::TagKind::apriltag;
  vision::TagFamily family;
  int id = 0;
  cv::Mat bitmap;         // CV_8UC1, family.cells square, 0 = black, 255 = white, row 0 on top
  double cell_m = 0.0;    // m, side of one cell
  double half_side_m = 0.0;  // m, half the bitmap's side (quiet zone included)
  double black_half_m = 0.0; // m, half the black border square's side
};
// nullopt for the checker. Throws std::invalid_argument for an unknown family or id.
std::optional<TagLayout> tag_layout(const IdentifierConfig& id);

// The black border square's outer corners in W, in the library's corner order
// (lfsim/vision/fiducial.hpp): apriltag bottom-left, bottom-right, top-right, top-left;
// aruco top-left, top-right, bottom-right, bottom-left, as seen from behind.
std::array<Eigen::Vector3d, 4> tag_corners_world(const IdentifierGeometry& g, const TagLayout& t);

// The identifier's centre in W (identifier_geometry(...).centre).
Eigen::Vector3d identifier_centre_world(const Pose2& leader, const RobotConfig& leader_cfg);

}  // namespace lfsim::sim
