// The camera model split over threads: the same bytes for any thread count (every
// stage on, odd sizes, the small-mean Poisson path, blur on and off the mosaic), with
// cameras competing for the pool, and in a child forked from a process whose pool runs.
#include "camera_test_util.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <string>
#include <thread>
#include <vector>

namespace lfsim::sim::test {
namespace {

struct Case {
  std::string name;
  CmosConfig config;
  ImageMotion motion;
  int width, height;
};

std::vector<Case> cases() {
  std::vector<Case> out;
  out.push_back({"normal, blur on the mosaic", cmos_preset("normal"), {4.0, 1.0}, 160, 120});
  out.push_back({"normal, still, odd size", cmos_preset("normal"), {0.0, 0.0}, 161, 97});
  out.push_back({"weak light (exact Poisson), vertical blur", cmos_preset("weak-light"), {0.5, -3.0}, 160, 120});
  out.push_back({"ideal", cmos_preset("ideal"), {0.0, 0.0}, 160, 120});
  CmosConfig rgb = cmos_preset("normal");
  rgb.bayer.enabled = false;  // the RGB motion blur, three samples per pixel
  out.push_back({"no colour filter, blur", rgb, {3.0, 2.0}, 160, 120});
  CmosConfig all = cmos_preset("normal");
  all.defocus = {true, "disc", 1.5, 0.7};
  all.lateral_ca = {true, 0.002, -0.002};
  all.sharpen = {true, 0.6, 1.0};
  all.chroma_denoise = {true, 2.0};
  all.yuv = {true, "420", "bilinear"};
  all.jpeg.enabled = true;
  out.push_back({"every stage, odd size", all, {4.0, 1.0}, 161, 97});
  CmosConfig other = all;
  other.defocus = {true, "gaussian", 1.0, 1.0};
  other.yuv = {true, "422", "nearest"};
  other.jpeg.enabled = false;
  out.push_back({"gaussian defocus, 4:2:2", other, {-2.5, 0.0}, 160, 120});
  return out;
}

// Three frames (auto-exposure and gray-world white balance feed on the raw sums, so a
// sum that differed in its last bit would show in the next frame's parameters): the
// hash of every image and of every frame's parameters.
std::uint64_t run_frames(const Case& c, int threads) {
  CmosCamera camera(c.config, 7);
  camera.set_threads(threads);
  const cv::Mat radiance = reference_radiance(c.width, c.height);
  lfsim::test::Fnv1a h;
  for (std::uint64_t f = 0; f < 3; ++f) {
    const cv::Mat out = camera.capture(radiance, static_cast<double>(f) / 30.0, f, c.motion);
    h.add(out.data, out.total() * out.elemSize());  // capture's output is continuous
    const std::string p = camera.last_parameters().dump();
    h.add(p.data(), p.size());
  }
  return h.h;
}

TEST(CameraThreads, SameBytesForAnyThreadCount) {
  for (const Case& c : cases()) {
    SCOPED_TRACE(c.name);
    const std::uint64_t one = run_frames(c, 1);
    for (int threads : {2, 3, 4, 7}) {
      SCOPED_TRACE(threads);
      EXPECT_EQ(run_frames(c, threads), one);
    }
  }
}

// Cameras on several threads at once share one pool: those that find it busy run their
// frame alone, with the same bytes.
TEST(CameraThreads, CamerasCompetingForThePoolGiveTheSameBytes) {
  const Case c = cases()[0];
  const std::uint64_t expected = run_frames(c, 1);
  std::vector<std::uint64_t> got(4, 0);
  std::vector<std::thread> runs;
  for (std::size_t i = 0; i < got.size(); ++i)
    runs.emplace_back([&, i] {
      for (int k = 0; k < 5; ++k) got[i] = run_frames(c, 2);
    });
  for (std::thread& t : runs) t.join();
  for (std::uint64_t g : got) EXPECT_EQ(g, expected);
}

// A forked child inherits the pool's memory but not its threads: it must start its
// own, not wait for workers that do not exist.
TEST(CameraThreads, ForkedChildSplitsFramesWithItsOwnWorkers) {
  const Case c = cases()[0];
  const std::uint64_t expected = run_frames(c, 2);  // the parent's pool now runs
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) ::_exit(run_frames(c, 2) == expected ? 0 : 1);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

TEST(CameraThreads, ReleasedPoolIsRemadeOnTheNextFrame) {
  const Case c = cases()[1];
  const std::uint64_t expected = run_frames(c, 1);
  EXPECT_EQ(run_frames(c, 2), expected);
  release_camera_threads();
  EXPECT_EQ(run_frames(c, 2), expected);
}

TEST(CameraThreads, ChoiceFollowsTheUse) {
  if (camera_threads().chosen_by == "user") GTEST_SKIP() << "LFSIM_CAMERA_THREADS is set";
  const CameraThreads several = choose_camera_threads(3);
  EXPECT_EQ(several.count, 1);
  EXPECT_EQ(several.chosen_by, "lfsim");
  EXPECT_EQ(several.reason, "3 runs side by side");
  const CameraThreads one = choose_camera_threads(1);
  EXPECT_EQ(one.count, static_cast<int>(std::min(2u, std::max(1u, std::thread::hardware_concurrency()))));
  EXPECT_EQ(camera_threads().count, one.count);
  EXPECT_EQ(one.to_json()["chosen_by"], "lfsim");
}

TEST(CameraThreads, SetThreadsRefusesCountsOutOfRange) {
  CmosCamera camera(cmos_preset("normal"), 1);
  EXPECT_THROW(camera.set_threads(-1), std::invalid_argument);
  EXPECT_THROW(camera.set_threads(kMaxCameraThreads + 1), std::invalid_argument);
  EXPECT_NO_THROW(camera.set_threads(0));
  EXPECT_NO_THROW(camera.set_threads(kMaxCameraThreads));
}

}  // namespace
}  // namespace lfsim::sim::test
