// A one-line progress bar on stderr: count, rate, ETA. Redrawn at most every 0.2 s.
// Shared by `lfsim dataset` (images) and `lfsim campaign` (runs); callers enable it only
// when stderr is a terminal.
#pragma once

#include <chrono>
#include <cstdint>

namespace lfsim::io {

class ProgressBar {
 public:
  // `unit` names what is counted in the rate ("img", "runs").
  ProgressBar(bool enabled, std::uint64_t total, const char* unit = "img");
  ~ProgressBar();
  void update(std::uint64_t done);
  void finish();

 private:
  void draw(std::uint64_t done, bool final);
  bool enabled_;
  std::uint64_t total_;
  std::chrono::steady_clock::time_point start_, last_;
  bool finished_ = false;
  const char* unit_;
};

}  // namespace lfsim::io
