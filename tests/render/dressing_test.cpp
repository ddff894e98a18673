// Renderer::set_world_dressing: changing the floor and the distractors in an existing
// renderer gives the same bytes as a renderer built from the changed scene.
#include "render_test_util.hpp"

#include <gtest/gtest.h>

#include <cstring>

namespace lfsim::sim {
namespace {

bool same_bytes(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && a.isContinuous() && b.isContinuous() &&
         std::memcmp(a.data, b.data, a.total() * a.elemSize()) == 0;
}

// The view of the small scene: follower at the origin heading +x, leader 1 m ahead.
struct Dressing {
  Material floor;
  std::vector<Distractor> distractors;
};

Dressing dressed() {
  Dressing d;
  d.floor = {"wood", {0.45, 0.35, 0.25}, 0.5};
  d.distractors = {{"box", {0.7, 0.35, 0.05}, {0.1, 0.1, 0.1}, {0.8, 0.05, 0.05}},
                   {"sphere", {0.9, -0.3, 0.06}, {0.12, 0.12, 0.12}, {0.05, 0.6, 0.08}},
                   {"plate", {1.3, 0.5, 0.1}, {0.01, 0.15, 0.2}, {0.3, 0.3, 0.9}}};
  return d;
}

Scene with(Scene s, const Dressing& d) {
  s.world.floor = d.floor;
  s.distractors = d.distractors;
  return s;
}

// One frame's radiance (a copy) and the labels that the id pass decides.
struct Frame {
  cv::Mat radiance;
  bool visible = false;
  double occluded_fraction = 0.0;
};

Frame frame(Renderer& r, const Scene& s) {
  const RenderOutput& out = r.render(test::start_state(s));
  return {out.radiance.clone(), out.labels.visible, out.labels.occluded_fraction};
}

void expect_same(const Frame& a, const Frame& b) {
  EXPECT_TRUE(same_bytes(a.radiance, b.radiance));
  EXPECT_EQ(a.visible, b.visible);
  EXPECT_EQ(a.occluded_fraction, b.occluded_fraction);
}

TEST(Dressing, ChangedRendererEqualsAFreshOneByteForByte) {
  for (const bool point_light : {false, true}) {
    SCOPED_TRACE(point_light ? "point light (gridded floor)" : "default lights");
    Scene base = test::small_scene(160, 120);
    if (point_light) base.lighting.lights.push_back(Light{"point", {0, 0, -1}, {0.5, 0.0, 1.5}, 0.6, 5500.0});
    const Dressing d = dressed();
    const Scene changed = with(base, d);

    Renderer r(base);
    const Frame before = frame(r, base);
    r.set_world_dressing(d.floor, d.distractors);
    const Frame after = frame(r, changed);
    Renderer fresh(changed);
    expect_same(after, frame(fresh, changed));
    EXPECT_FALSE(same_bytes(before.radiance, after.radiance));

    // And back: the original dressing renders the original bytes again.
    r.set_world_dressing(base.world.floor, base.distractors);
    expect_same(frame(r, base), before);
  }
}

TEST(Dressing, EveryFloorPatternRendersAsInAFreshRenderer) {
  const Scene base = test::small_scene(96, 72);
  Renderer r(base);
  std::vector<cv::Mat> seen;
  for (const char* pattern : {"plain", "tiles", "carpet", "wood"}) {
    SCOPED_TRACE(pattern);
    Dressing d;
    d.floor = {pattern, {0.5, 0.5, 0.45}, 0.25};
    const Scene changed = with(base, d);
    r.set_world_dressing(d.floor, d.distractors);
    const Frame a = frame(r, changed);
    Renderer fresh(changed);
    expect_same(a, frame(fresh, changed));
    for (const cv::Mat& other : seen) EXPECT_FALSE(same_bytes(a.radiance, other));
    seen.push_back(a.radiance);
  }
}

TEST(Dressing, AnOccluderInTheDressingHidesTheIdentifierInTheLabels) {
  const Scene base = test::small_scene(160, 120);
  Renderer r(base);
  EXPECT_TRUE(frame(r, base).visible);
  // The camera (0.25 m up at the follower's front, x = 0.15) looks at the identifier
  // (0.15 m up, at x = 1 - 0.15 = 0.85): a 0.3 m box half-way hides it.
  Dressing d;
  d.floor = base.world.floor;
  d.distractors = {{"box", {0.5, 0.0, 0.15}, {0.05, 0.3, 0.3}, {0.4, 0.4, 0.4}}};
  r.set_world_dressing(d.floor, d.distractors);
  const Frame hidden = frame(r, with(base, d));
  EXPECT_FALSE(hidden.visible);
  EXPECT_EQ(hidden.occluded_fraction, 1.0);
  Renderer fresh(with(base, d));
  expect_same(hidden, frame(fresh, with(base, d)));
}

TEST(Dressing, BadDressingThrowsAndLeavesTheRendererAsItWas) {
  const Scene base = test::small_scene(96, 72);
  Renderer r(base);
  const Frame before = frame(r, base);
  EXPECT_THROW(r.set_world_dressing({"marble", {0.5, 0.5, 0.5}, 0.3}, {}), std::invalid_argument);
  EXPECT_THROW(r.set_world_dressing(base.world.floor, {{"cone", {1, 0, 0.1}, {0.1, 0.1, 0.1}, {1, 0, 0}}}),
               std::invalid_argument);
  expect_same(frame(r, base), before);
}

}  // namespace
}  // namespace lfsim::sim
