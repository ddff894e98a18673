// How many threads the camera model splits a frame over, chosen per use like llvmpipe's
// (docs/camera.md, "Threads").
#include "camera/row_pool.hpp"
#include "lfsim/sim/camera/cmos.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

namespace lfsim::sim {
namespace {

constexpr const char* kEnv = "LFSIM_CAMERA_THREADS";

std::mutex threads_mutex;
CameraThreads threads_state;  // count 1, chosen by nobody, until chosen
bool env_read = false;

// LFSIM_CAMERA_THREADS, read once (caller locks): the user's choice wins over lfsim's.
void read_environment() {
  if (env_read) return;
  const char* v = std::getenv(kEnv);
  if (!v) {
    env_read = true;
    return;
  }
  errno = 0;
  char* end = nullptr;
  const long n = std::strtol(v, &end, 10);
  if (end == v || *end != '\0' || errno != 0 || n < 1 || n > kMaxCameraThreads)
    throw std::invalid_argument(std::string(kEnv) + "='" + v + "': allowed an integer 1.." +
                                std::to_string(kMaxCameraThreads));
  env_read = true;
  threads_state.count = static_cast<int>(n);
  threads_state.chosen_by = "user";
  threads_state.reason.clear();
}

}  // namespace

nlohmann::json CameraThreads::to_json() const {
  return {{"count", count}, {"chosen_by", chosen_by.empty() ? std::string("default") : chosen_by}, {"reason", reason}};
}

CameraThreads choose_camera_threads(int side_by_side) {
  const std::lock_guard<std::mutex> lock(threads_mutex);
  read_environment();
  if (threads_state.chosen_by == "user") return threads_state;
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // The loop is serial (render, camera, vision, control per frame): one worker beside
  // it halves the camera's share; several runs side by side already fill the cores.
  if (side_by_side > 1) {
    threads_state.count = 1;
    threads_state.reason = std::to_string(side_by_side).append(" runs side by side");
  } else {
    threads_state.count = std::min(2, cores);
    threads_state.reason = std::string("one run on ").append(std::to_string(cores)).append(cores == 1 ? " core" : " cores");
  }
  threads_state.chosen_by = "lfsim";
  return threads_state;
}

CameraThreads camera_threads() {
  const std::lock_guard<std::mutex> lock(threads_mutex);
  read_environment();
  return threads_state;
}

void release_camera_threads() { camera_detail::release_row_pool(); }

}  // namespace lfsim::sim
