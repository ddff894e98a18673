// The steppable loop (Simulation::reset / step): the same loop as run(), one camera frame at
// a time. Stepping with the built-in controller to the end gives run()'s frames.csv and
// metrics byte for byte, and the same camera images.
#include "lfsim/control/metrics.hpp"
#include "lfsim/harness/following_run.hpp"
#include "lfsim/harness/simulation.hpp"
#include "lfsim/sim/scene.hpp"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace lfsim::harness {
namespace {

sim::Scene scene(std::initializer_list<std::string> sets = {}) {
  std::vector<sim::Override> o;
  for (const char* s : {"camera.width=160", "camera.height=120", "duration=1.0"}) o.push_back(sim::parse_override(s));
  for (const std::string& s : sets) o.push_back(sim::parse_override(s));
  return sim::default_scene(o);
}

// FNV-1a 64 over an image's bytes, row by row.
std::uint64_t image_hash(const cv::Mat& image, std::uint64_t h = 1469598103934665603ull) {
  for (int r = 0; r < image.rows; ++r) {
    const std::uint8_t* p = image.ptr<std::uint8_t>(r);
    for (std::size_t i = 0; i < image.cols * image.elemSize(); ++i) h = (h ^ p[i]) * 1099511628211ull;
  }
  return h;
}

// metrics.json without the wall-clock entries, which differ between any two runs.
std::string metrics_text(const control::Metrics& m) {
  nlohmann::json j = control::to_json(m);
  j.erase("wall_seconds");
  j.erase("realtime_factor");
  return j.dump();
}

TEST(Step, ToTheEndGivesTheWholeRunsBytes) {
  for (const char* source : {"vision", "oracle"}) {
    SCOPED_TRACE(source);
    const sim::Scene s = scene({std::string("controller.source=") + source});

    std::uint64_t run_images = 1469598103934665603ull;
    RunOptions opts;
    opts.on_frame = [&](const FrameView& v) { run_images = image_hash(v.image, run_images); };
    const FollowingRun whole = run_following(s, opts);

    Simulation stepped(s);
    configure_following(stepped);
    std::uint64_t step_images = 1469598103934665603ull;
    std::int64_t expected_frame = 0;
    for (const Observation* obs = stepped.reset(); obs; obs = stepped.step()) {
      ASSERT_EQ(obs->frame, expected_frame++);
      step_images = image_hash(obs->image, step_images);
    }
    EXPECT_TRUE(stepped.done());
    EXPECT_EQ(stepped.step(), nullptr);
    const RunResult r = stepped.result();
    ASSERT_EQ(r.frames.size(), whole.result.frames.size());
    EXPECT_EQ(static_cast<std::int64_t>(r.frames.size()), expected_frame);
    EXPECT_EQ(control::frames_csv(r.frames), control::frames_csv(whole.result.frames));
    EXPECT_EQ(metrics_text(r.metrics), metrics_text(whole.result.metrics));
    EXPECT_EQ(step_images, run_images);
  }
}

TEST(Step, ObservationIsTheFrameTheLoopSaw) {
  const sim::Scene s = scene({"controller.source=oracle"});
  Simulation sim(s);
  const Observation* obs = sim.reset();
  ASSERT_NE(obs, nullptr);
  const double period = 1.0 / s.camera.rate_hz;
  const double dt_slack = 0.01;  // s, a frame is taken at the first physics step on its time
  constexpr double kSameM = 1e-9;  // m, the labels and the truth compute one point two ways
  for (int k = 0; k < 5; ++k, obs = sim.step()) {
    SCOPED_TRACE(k);
    ASSERT_NE(obs, nullptr);
    EXPECT_EQ(obs->frame, k);
    EXPECT_NEAR(obs->t, k * period, dt_slack);
    EXPECT_EQ(obs->image.cols, 160);
    EXPECT_EQ(obs->image.rows, 120);
    EXPECT_EQ(obs->image.type(), CV_8UC3);
    EXPECT_EQ(obs->labels.frame, k);
    EXPECT_DOUBLE_EQ(obs->truth.t, obs->t);
    EXPECT_NEAR(obs->labels.relative.x(), obs->truth.identifier_follower.x(), kSameM);
    EXPECT_NEAR(obs->labels.relative.y(), obs->truth.identifier_follower.y(), kSameM);
    // The oracle measures the true position with noise whenever the identifier is in view.
    ASSERT_TRUE(obs->measurement.has_value());
    EXPECT_DOUBLE_EQ(obs->measurement->t, obs->t);
  }
  // The records so far: one per frame taken, the last one's command still to come.
  EXPECT_EQ(sim.result().frames.size(), 6u);
}

TEST(Step, CallersCommandDrivesTheFollower) {
  const sim::Scene s = scene({"controller.source=oracle"});
  const auto drive = [&](double v) {
    Simulation sim(s);
    const Observation* obs = sim.reset();
    const lfsim::Pose2 start = obs->truth.follower;
    for (int k = 0; k < 15 && obs; ++k) obs = sim.step(lfsim::Twist2{v, 0.0});
    const RunResult r = sim.result();
    for (std::size_t i = 0; i + 1 < r.frames.size(); ++i) {
      EXPECT_EQ(r.frames[i].controller_state, "external");
      EXPECT_DOUBLE_EQ(r.frames[i].cmd_v, v);
      EXPECT_DOUBLE_EQ(r.frames[i].cmd_omega, 0.0);
    }
    const lfsim::Pose2 end = r.frames.back().follower;
    return std::hypot(end.x - start.x, end.y - start.y);
  };
  // Half a second at 0 m/s leaves the follower where it was; at 0.2 m/s it moves, less than
  // v t (the motors ramp up), and the same commands give the same bytes.
  constexpr double kStillM = 1e-6;  // m, Box2D's resting drift is far below this
  EXPECT_LT(drive(0.0), kStillM);
  const double moved = drive(0.2);
  EXPECT_GT(moved, 0.02);
  EXPECT_LT(moved, 0.2 * 0.5 + 1e-9);
  EXPECT_DOUBLE_EQ(drive(0.2), moved);
}

TEST(Step, ResetStartsAgain) {
  Simulation sim(scene({"controller.source=oracle"}));
  const Observation* obs = sim.reset();
  const std::uint64_t first = image_hash(obs->image);
  for (int k = 0; k < 10; ++k) sim.step(lfsim::Twist2{0.3, 0.5});
  obs = sim.reset();
  EXPECT_EQ(obs->frame, 0);
  EXPECT_EQ(image_hash(obs->image), first);
  EXPECT_EQ(sim.result().frames.size(), 1u);
}

TEST(Step, BadUseIsRefused) {
  Simulation sim(scene({"controller.source=oracle"}));
  EXPECT_TRUE(sim.done());
  EXPECT_EQ(sim.step(), nullptr);
  EXPECT_THROW(sim.result(), std::logic_error);
  RunOptions one;
  one.only_frame = 3;
  EXPECT_THROW(sim.reset(one), std::invalid_argument);
  sim.reset();
  EXPECT_THROW(sim.step(lfsim::Twist2{std::numeric_limits<double>::quiet_NaN(), 0.0}), std::invalid_argument);
  EXPECT_THROW(sim.step(lfsim::Twist2{0.0, std::numeric_limits<double>::infinity()}), std::invalid_argument);
  // stop_when ends the run after the first frame past 0.21 s: frames 0..7 at 30 Hz.
  RunOptions stop;
  stop.stop_when = [](const control::FrameRecord& r) { return r.t > 0.21; };
  std::size_t frames = 0;
  for (const Observation* obs = sim.reset(stop); obs; obs = sim.step()) ++frames;
  EXPECT_TRUE(sim.done());
  EXPECT_EQ(frames, 8u);
  EXPECT_EQ(sim.result().frames.size(), 8u);
}

}  // namespace
}  // namespace lfsim::harness
