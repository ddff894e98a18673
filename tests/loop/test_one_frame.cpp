// A run for one frame (RunOptions::only_frame, used by `lfsim render --frame N`) gives the
// same frame as a full run, byte for byte, while skipping what cannot reach it.
#include "lfsim/harness/simulation.hpp"
#include "lfsim/sim/scene.hpp"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <initializer_list>
#include <string>
#include <vector>

namespace lfsim::harness {
namespace {

constexpr std::int64_t kFrame = 24;

sim::Scene scene(std::initializer_list<std::string> sets) {
  std::vector<sim::Override> o;
  for (const char* s : {"camera.width=160", "camera.height=120", "duration=1.5"}) o.push_back(sim::parse_override(s));
  for (const std::string& s : sets) o.push_back(sim::parse_override(s));
  return sim::default_scene(o);
}

struct Captured {
  cv::Mat image;
  control::FrameRecord record;
  int calls = 0;
};

Captured run(const sim::Scene& s, std::int64_t only_frame) {
  Captured c;
  RunOptions opts;
  opts.only_frame = only_frame;
  opts.on_frame = [&](const FrameView& v) {
    const std::int64_t index = only_frame >= 0 ? only_frame : c.calls;
    ++c.calls;
    if (index != kFrame) return;
    c.image = v.image.clone();
    c.record = v.record;
  };
  Simulation sim(s);
  sim.run(opts);
  return c;
}

struct Case {
  const char* name;
  std::initializer_list<std::string> sets;
  bool detects;  // whether the one-frame run still runs the detector
};

TEST(OneFrame, EqualsTheSameFrameOfAFullRun) {
  const Case cases[] = {
      {"following: nothing can be skipped", {}, true},
      {"parked: no calibration, no detection", {"controller.type=parked"}, false},
      {"parked, no auto-exposure: no earlier images either",
       {"controller.type=parked", "cmos.auto_exposure.enabled=false"}, false},
  };
  for (const Case& k : cases) {
    SCOPED_TRACE(k.name);
    const sim::Scene s = scene(k.sets);
    const Captured full = run(s, -1);
    const Captured one = run(s, kFrame);
    ASSERT_FALSE(full.image.empty());
    ASSERT_FALSE(one.image.empty());
    EXPECT_EQ(one.calls, 1);
    EXPECT_EQ(cv::norm(full.image, one.image, cv::NORM_INF), 0.0);
    EXPECT_DOUBLE_EQ(one.record.follower.x, full.record.follower.x);
    EXPECT_DOUBLE_EQ(one.record.follower.y, full.record.follower.y);
    EXPECT_DOUBLE_EQ(one.record.leader.theta, full.record.leader.theta);
    EXPECT_TRUE(full.record.found);  // the default scene's leader is in view at frame 24
    EXPECT_EQ(one.record.found, k.detects);
  }
}

}  // namespace
}  // namespace lfsim::harness
