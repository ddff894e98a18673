// The identifier's look (leader.identifier's frame_colour, inks, block_aspect, material)
// and the leader body's colour: each changes the pixels it should and no others, the
// labels stay on the rendered checker, and Renderer::set_leader_look equals a fresh
// renderer. Under one ambient light of 6500 K and intensity 1 the radiance is the albedo.
#include "render_test_util.hpp"

#include "lfsim/sim/camera/cmos.hpp"
#include "lfsim/sim/geometry.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <optional>
#include <stdexcept>

namespace lfsim::sim {
namespace {

// Radiance = albedo x colour_temperature_rgb(6500) = albedo, to float rounding.
constexpr double kAlbedoTol = 1e-3;

Scene lit_scene(int w = 320, int h = 240) {
  Scene s = test::small_scene(w, h, 0.9);
  s.lighting.lights = {Light{"ambient", {0, 0, -1}, {0, 0, 2.5}, 1.0, 6500.0}};
  s.leader.identifier.border_m = 0.02;  // a ring several pixels wide
  s.leader.colour = {0.3, 0.5, 0.7};    // unlike any frame or ink
  return s;
}

bool same_bytes(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && a.isContinuous() && b.isContinuous() &&
         std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

// A world point in distorted output pixels, through the frame's labels.
Eigen::Vector2d px(const FrameLabels& l, const Eigen::Vector3d& p_world) {
  const Eigen::Vector4d pc = l.T_camera_world * p_world.homogeneous();
  return *project_camera_point(l.intrinsics, pc.head<3>());
}

cv::Vec3f at(const cv::Mat& radiance, const Eigen::Vector2d& p) {
  return radiance.at<cv::Vec3f>(static_cast<int>(std::lround(p.y())), static_cast<int>(std::lround(p.x())));
}

void expect_albedo(const cv::Vec3f& c, const Eigen::Vector3d& albedo, double tol = kAlbedoTol) {
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(c[k], albedo[k], tol) << "channel " << k;
}

// The centre of block (row, col) of the checker, both 0..1, top left first as seen from behind.
Eigen::Vector2d block_centre(const FrameLabels& l, int row, int col) {
  const auto& g = *l.grid_px;
  const auto i = static_cast<std::size_t>(3 * row + col);
  return 0.25 * (g[i] + g[i + 1] + g[i + 3] + g[i + 4]);
}

TEST(Appearance, FrameColourIsTheRingAroundTheChecker) {
  const cv::Mat white_blocks = [] {
    Scene s = lit_scene();
    Renderer r(s);
    return r.render(test::start_state(s)).radiance.clone();
  }();
  struct Case {
    const char* name;
    std::optional<Eigen::Vector3d> albedo;  // nullopt: no frame, the body shows
  };
  for (const Case& c : {Case{"white", Eigen::Vector3d::Constant(0.85)}, Case{"black", Eigen::Vector3d::Constant(0.021)},
                       Case{"grey", Eigen::Vector3d::Constant(0.18)}, Case{"none", std::nullopt}}) {
    SCOPED_TRACE(c.name);
    Scene s = lit_scene();
    s.leader.identifier.frame_colour = c.name;
    Renderer r(s);
    const RenderOutput& out = r.render(test::start_state(s));
    const IdentifierGeometry g = identifier_geometry(s.leader.start, s.leader);
    const double half_ring = 0.5 * s.leader.identifier.border_m;
    // Mid-ring left, right and below the checker (the body is behind all three).
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(g.centre - (g.block_w_m + half_ring) * g.right),
                                     Eigen::Vector3d(g.centre + (g.block_w_m + half_ring) * g.right),
                                     Eigen::Vector3d(g.centre - (g.block_m + half_ring) * g.up)}) {
      expect_albedo(at(out.radiance, px(out.labels, p)),
                    c.albedo ? *c.albedo : Eigen::Vector3d(s.leader.colour[0], s.leader.colour[1], s.leader.colour[2]));
    }
    // The blocks are the same whatever the frame.
    for (int b = 0; b < 4; ++b) {
      const Eigen::Vector2d q = block_centre(out.labels, b / 2, b % 2);
      EXPECT_EQ(at(out.radiance, q), at(white_blocks, q));
    }
  }
}

TEST(Appearance, PrintInksAreTheDocumentedAlbedosThroughTheIdealCamera) {
  struct Case {
    const char* inks;
    Eigen::Vector3d red, green;  // docs/rendering.md, "The identifier's look"
  };
  const Case cases[] = {Case{"primary", {0.70, 0.04, 0.04}, {0.05, 0.50, 0.08}},
                        Case{"print", {0.676, 0.012, 0.017}, {0.0, 0.275, 0.059}}};
  std::array<cv::Vec3f, 2> red_seen, green_seen;
  for (std::size_t i = 0; i < 2; ++i) {
    const Case& c = cases[i];
    SCOPED_TRACE(c.inks);
    Scene s = lit_scene();
    s.leader.identifier.inks = c.inks;
    Renderer r(s);
    const RenderOutput& out = r.render(test::start_state(s));
    // Top row green | red, bottom row red | green, as seen from behind.
    const Eigen::Vector2d tl = block_centre(out.labels, 0, 0), tr = block_centre(out.labels, 0, 1);
    const Eigen::Vector2d bl = block_centre(out.labels, 1, 0), br = block_centre(out.labels, 1, 1);
    expect_albedo(at(out.radiance, tl), c.green);
    expect_albedo(at(out.radiance, br), c.green);
    expect_albedo(at(out.radiance, tr), c.red);
    expect_albedo(at(out.radiance, bl), c.red);
    red_seen[i] = at(out.radiance, tr);
    green_seen[i] = at(out.radiance, tl);
    // The ideal camera sRGB-encodes the radiance (docs/camera.md: within 1 level); B,G,R out.
    CmosCamera camera(cmos_preset("ideal"), 1);
    const cv::Mat image = camera.capture(out.radiance, 0.0, 0);
    const cv::Mat expected = test::srgb8(out.radiance);
    for (const Eigen::Vector2d& q : {tl, tr}) {
      const cv::Vec3b got = image.at<cv::Vec3b>(static_cast<int>(std::lround(q.y())), static_cast<int>(std::lround(q.x())));
      const cv::Vec3b want =
          expected.at<cv::Vec3b>(static_cast<int>(std::lround(q.y())), static_cast<int>(std::lround(q.x())));
      for (int k = 0; k < 3; ++k) EXPECT_LE(std::abs(int(got[2 - k]) - int(want[k])), 1) << "channel " << k;
    }
  }
  // The printed inks are duller: a darker red, a green half as bright.
  EXPECT_LT(red_seen[1][0], red_seen[0][0] - 0.02f);
  EXPECT_LT(green_seen[1][1], 0.6f * green_seen[0][1]);
}

// A pixel is covered by a quad when its centre is (no multisampling, the pattern
// point-sampled: camera.pattern_filter none), so the first and last pixels of a block
// along a row lie within 1 px of the labelled edges. The box-filtered edges, blends of
// the two sides, are checked by their saddle (image_test.cpp).
constexpr double kEdgeTolPx = 1.0;

TEST(Appearance, BlockAspectKeepsTheLabelledGridOnTheRenderedEdges) {
  for (double aspect : {0.5, 2.0}) {
    SCOPED_TRACE(aspect);
    Scene s = lit_scene();
    s.leader.identifier.block_aspect = aspect;
    s.camera.pattern_filter = "none";
    Renderer r(s);
    const RenderOutput& out = r.render(test::start_state(s));
    const auto& g = *out.labels.grid_px;
    auto green = [](const cv::Vec3f& c) { return c[1] > 0.3f && c[0] < 0.2f; };
    auto red = [](const cv::Vec3f& c) { return c[0] > 0.5f && c[1] < 0.2f; };
    // The top row's middle scan line; along it the edges grid[0]-grid[3] (left),
    // grid[1]-grid[4] (green | red) and grid[2]-grid[5] (right), interpolated to the line.
    const int v = static_cast<int>(std::lround(0.5 * (g[0].y() + g[3].y())));
    auto edge_x = [&](std::size_t top) {
      const Eigen::Vector2d a = g[top], b = g[top + 3];
      return a.x() + (b.x() - a.x()) * (v - a.y()) / (b.y() - a.y());
    };
    int first_green = -1, last_green = -1, first_red = -1, last_red = -1;
    for (int u = 0; u < out.radiance.cols; ++u) {
      const cv::Vec3f c = out.radiance.at<cv::Vec3f>(v, u);
      if (green(c)) {
        if (first_green < 0) first_green = u;
        last_green = u;
      }
      if (red(c)) {
        if (first_red < 0) first_red = u;
        last_red = u;
      }
    }
    ASSERT_GE(first_green, 0);
    ASSERT_GE(first_red, 0);
    EXPECT_NEAR(first_green, edge_x(0), kEdgeTolPx);
    EXPECT_NEAR(last_green + 0.5, edge_x(1), kEdgeTolPx);
    EXPECT_NEAR(first_red - 0.5, edge_x(1), kEdgeTolPx);
    EXPECT_NEAR(last_red, edge_x(2), kEdgeTolPx);
    // The top-left block's column: its top edge is the grid's top row.
    const int u = static_cast<int>(std::lround(0.5 * (g[0].x() + g[1].x())));
    int top = -1;
    for (int row = 0; row < out.radiance.rows && top < 0; ++row)
      if (green(out.radiance.at<cv::Vec3f>(row, u))) top = row;
    EXPECT_NEAR(top, 0.5 * (g[0].y() + g[1].y()), kEdgeTolPx);
    // The checker is `aspect` times as wide as high (seen almost head-on: within 5 %).
    EXPECT_NEAR((g[2] - g[0]).norm() / (g[6] - g[0]).norm(), aspect, 0.05 * aspect);
  }
}

TEST(Appearance, GlossyAddsAHighlightWhereThePlateMirrorsTheLight) {
  // Camera at (0.15, 0, 0.25), plate in x = 0.75 (leader 0.9 ahead, 0.15 to its back),
  // centre z 0.15: a point light at the camera's mirror ray, (0.45, 0, 0.1), is mirrored
  // into the camera at the plate's centre.
  Scene s = lit_scene();
  s.lighting.lights = {Light{"ambient", {0, 0, -1}, {0, 0, 2.5}, 0.3, 6500.0},
                       Light{"point", {0, 0, -1}, {0.45, 0.0, 0.10}, 0.05, 6500.0}};
  s.leader.identifier.shininess = 300.0;
  Renderer matte(s);
  const cv::Mat m = matte.render(test::start_state(s)).radiance.clone();
  s.leader.identifier.material = "glossy";
  Renderer glossy(s);
  const RenderOutput& out = glossy.render(test::start_state(s));
  const cv::Mat gl = out.radiance;
  // The plate's image, frame included, with a pixel of margin.
  const IdentifierGeometry g = identifier_geometry(s.leader.start, s.leader);
  const double ox = g.block_w_m + s.leader.identifier.border_m, oy = g.block_m + s.leader.identifier.border_m;
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(1e9), hi = -lo;
  for (double a : {-ox, ox}) {
    for (double b : {-oy, oy}) {
      const Eigen::Vector2d q = px(out.labels, g.centre + a * g.right + b * g.up);
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  }
  const cv::Rect2d plate(lo.x() - 1.5, lo.y() - 1.5, hi.x() - lo.x() + 3, hi.y() - lo.y() + 3);
  double peak = 0.0;
  cv::Point peak_at;
  int outside_differs = 0, darker = 0;
  for (int v = 0; v < m.rows; ++v) {
    for (int u = 0; u < m.cols; ++u) {
      const cv::Vec3f a = m.at<cv::Vec3f>(v, u), b = gl.at<cv::Vec3f>(v, u);
      if (!plate.contains(cv::Point2d(u, v))) {
        outside_differs += a != b;
        continue;
      }
      for (int k = 0; k < 3; ++k) darker += b[k] < a[k] - 1e-6f;
      if (b[1] - a[1] > peak) {
        peak = b[1] - a[1];
        peak_at = {u, v};
      }
    }
  }
  EXPECT_EQ(outside_differs, 0);  // the rest of the image is the matte one, bit for bit
  EXPECT_EQ(darker, 0);           // the lobe only adds
  // At the peak k_s (s + 8) / 8 E = 0.3 x 38.5 x (0.05 x 0.99 / 0.0925) = 6.2; at least
  // 0.5 of it is left on the pixel nearest the peak.
  EXPECT_GT(peak, 0.5);
  constexpr double kHighlightTolPx = 3.0;  // the lobe's peak also weighs n.l, which varies
  EXPECT_NEAR(peak_at.x, out.labels.centre_px->x(), kHighlightTolPx);
  EXPECT_NEAR(peak_at.y, out.labels.centre_px->y(), kHighlightTolPx);
}

TEST(Appearance, SetLeaderLookEqualsAFreshRenderer) {
  const Scene base = lit_scene(160, 120);
  struct Look {
    const char* name;
    std::array<double, 3> colour;
    IdentifierConfig id;
  };
  auto look = [&](const char* name, auto change) {
    Look l{name, base.leader.colour, base.leader.identifier};
    change(l);
    return l;
  };
  const Look looks[] = {
      look("black print", [](Look& l) { l.id.frame_colour = "black", l.id.inks = "print"; }),
      look("no frame, wide", [](Look& l) { l.id.frame_colour = "none", l.id.block_aspect = 2.0; }),
      look("glossy", [](Look& l) { l.id.material = "glossy", l.id.specular = 0.6; }),
      look("red body", [](Look& l) { l.colour = {0.7, 0.05, 0.05}; }),
      look("back to the scene's", [](Look&) {}),
  };
  Renderer r(base);
  for (const Look& l : looks) {
    SCOPED_TRACE(l.name);
    Scene changed = base;
    changed.leader.colour = l.colour;
    changed.leader.identifier = l.id;
    r.set_leader_look(l.colour, l.id);
    const RenderOutput& a = r.render(test::start_state(base));
    const cv::Mat ia = a.radiance.clone();
    const nlohmann::json la = a.labels.to_json();
    Renderer fresh(changed);
    const RenderOutput& b = fresh.render(test::start_state(changed));
    EXPECT_TRUE(same_bytes(ia, b.radiance));
    EXPECT_EQ(la, b.labels.to_json());
    EXPECT_EQ(la["appearance"]["identifier"]["frame_colour"], l.id.frame_colour);
    EXPECT_EQ(la["appearance"]["identifier"]["block_aspect"], l.id.block_aspect);
    EXPECT_EQ(la["appearance"]["leader_colour"], l.colour);
  }
  // An unknown name (a struct built in code) throws and leaves the renderer as it was.
  const cv::Mat before = r.render(test::start_state(base)).radiance.clone();
  IdentifierConfig bad = base.leader.identifier;
  bad.inks = "sepia";
  EXPECT_THROW(r.set_leader_look(base.leader.colour, bad), std::invalid_argument);
  EXPECT_TRUE(same_bytes(before, r.render(test::start_state(base)).radiance));
}

}  // namespace
}  // namespace lfsim::sim
