// A one-line progress bar on stderr: count, rate, ETA. Redrawn at most every 0.2 s.
#pragma once

#include <chrono>
#include <cstdint>

namespace lfsim::sim::dataset::detail {

class ProgressBar {
 public:
  ProgressBar(bool enabled, std::uint64_t total);
  ~ProgressBar();
  void update(std::uint64_t done);
  void finish();

 private:
  void draw(std::uint64_t done, bool final);
  bool enabled_;
  std::uint64_t total_;
  std::chrono::steady_clock::time_point start_, last_;
  bool finished_ = false;
};

}  // namespace lfsim::sim::dataset::detail
