#include "lfsim/sim/geometry.hpp"
#include "lfsim/core/angles.hpp"

#include <cmath>

namespace lfsim::sim {

double half_length(const RobotConfig& cfg) { return 0.5 * cfg.footprint[0]; }

Eigen::Isometry3d follower_frame_world(const Pose2& follower, const RobotConfig& follower_cfg) {
  const double c = std::cos(follower.theta), s = std::sin(follower.theta);
  const Eigen::Vector3d fwd(c, s, 0.0), right(s, -c, 0.0), up(0.0, 0.0, 1.0);
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear().col(0) = right;  // F's X
  T.linear().col(1) = fwd;    // F's Y
  T.linear().col(2) = up;     // F's Z
  T.translation() = Eigen::Vector3d(follower.x, follower.y, 0.0) + half_length(follower_cfg) * fwd;
  return T;
}

Eigen::Isometry3d camera_pose_world(const Pose2& follower, const RobotConfig& follower_cfg) {
  const CameraMount& m = follower_cfg.camera;
  const double yaw = m.yaw_deg * kPi / 180.0, tilt = m.tilt_deg * kPi / 180.0;
  // Camera axes in F. Optical axis d: +Y yawed left by `yaw`, then pitched down by
  // `tilt`; x_c = the yawed right vector (pitch is about x_c, so it stays horizontal);
  // y_c = z_c x x_c completes a right-handed frame and points down-ish.
  const Eigen::Vector3d z_c(-std::sin(yaw) * std::cos(tilt), std::cos(yaw) * std::cos(tilt),
                            -std::sin(tilt));
  const Eigen::Vector3d x_c(std::cos(yaw), std::sin(yaw), 0.0);
  const Eigen::Vector3d y_c = z_c.cross(x_c);
  Eigen::Isometry3d T_F_C = Eigen::Isometry3d::Identity();
  T_F_C.linear().col(0) = x_c;
  T_F_C.linear().col(1) = y_c;
  T_F_C.linear().col(2) = z_c;
  T_F_C.translation() = Eigen::Vector3d(m.lateral_m, m.forward_m, m.height_m);
  return follower_frame_world(follower, follower_cfg) * T_F_C;
}

namespace {
// A tag's layout without its bitmap (the family's table is read once, the bitmap is not made).
TagLayout tag_cells(const IdentifierConfig& id) {
  TagLayout t;
  t.kind = vision::tag_kind(id.kind);
  t.family = vision::tag_family(t.kind, id.family.empty() ? vision::default_tag_family(t.kind) : id.family);
  t.id = id.tag_id;
  t.cell_m = id.tag_size_m > 0.0 ? id.tag_size_m / t.family.black_cells : 2.0 * id.block_size_m / t.family.cells;
  t.half_side_m = 0.5 * t.cell_m * t.family.cells;
  t.black_half_m = 0.5 * t.cell_m * t.family.black_cells;
  return t;
}
}  // namespace

IdentifierGeometry identifier_geometry(const Pose2& leader, const RobotConfig& leader_cfg) {
  const IdentifierConfig& id = leader_cfg.identifier;
  const double c = std::cos(leader.theta), s = std::sin(leader.theta);
  const Eigen::Vector3d fwd(c, s, 0.0);
  IdentifierGeometry g;
  g.right = Eigen::Vector3d(s, -c, 0.0);
  g.up = Eigen::Vector3d::UnitZ();
  g.normal = -fwd;
  g.block_m = id.block_size_m;
  g.block_w_m = id.block_aspect * id.block_size_m;
  if (id.kind != "checker") g.block_m = g.block_w_m = tag_cells(id).half_side_m;
  const double back = half_length(leader_cfg) + id.back_offset_m;
  g.centre = Eigen::Vector3d(leader.x, leader.y, id.centre_height_m) - back * fwd;
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 3; ++col) {
      g.grid[static_cast<std::size_t>(3 * r + col)] =
          g.centre + (col - 1) * g.block_w_m * g.right + (1 - r) * g.block_m * g.up;
    }
  }
  return g;
}

std::optional<TagLayout> tag_layout(const IdentifierConfig& id) {
  if (id.kind == "checker") return std::nullopt;
  TagLayout t = tag_cells(id);
  t.bitmap = vision::tag_bitmap(t.kind, t.family.name, id.tag_id);
  return t;
}

std::array<Eigen::Vector3d, 4> tag_corners_world(const IdentifierGeometry& g, const TagLayout& t) {
  const double h = t.black_half_m;
  auto P = [&](double right, double up) { return Eigen::Vector3d(g.centre + right * h * g.right + up * h * g.up); };
  if (t.kind == vision::TagKind::apriltag) return {P(-1, -1), P(1, -1), P(1, 1), P(-1, 1)};
  return {P(-1, 1), P(1, 1), P(1, -1), P(-1, -1)};
}

Eigen::Vector3d identifier_centre_world(const Pose2& leader, const RobotConfig& leader_cfg) {
  return identifier_geometry(leader, leader_cfg).centre;
}

}  // namespace lfsim::sim
