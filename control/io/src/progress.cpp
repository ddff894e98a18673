#include "lfsim/io/progress.hpp"

#include <cstdio>

namespace lfsim::io {

ProgressBar::ProgressBar(bool enabled, std::uint64_t total, const char* unit)
    : enabled_(enabled), total_(total), start_(std::chrono::steady_clock::now()), last_(start_), unit_(unit) {}

ProgressBar::~ProgressBar() {
  if (enabled_ && !finished_) std::fputc('\n', stderr);
}

void ProgressBar::update(std::uint64_t done) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_ < std::chrono::milliseconds(200) && done != total_) return;
  last_ = now;
  draw(done, false);
}

void ProgressBar::finish() {
  if (!enabled_ || finished_) return;
  draw(total_, true);
  finished_ = true;
}

void ProgressBar::draw(std::uint64_t done, bool final) {
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  const double rate = elapsed > 0 ? static_cast<double>(done) / elapsed : 0.0;
  const double frac = total_ ? static_cast<double>(done) / static_cast<double>(total_) : 1.0;
  constexpr int kWidth = 30;
  char bar[kWidth + 1];
  const int filled = static_cast<int>(frac * kWidth);
  for (int i = 0; i < kWidth; ++i) bar[i] = i < filled ? '#' : '.';
  bar[kWidth] = 0;
  const double eta = rate > 0 ? static_cast<double>(total_ - done) / rate : 0.0;
  std::fprintf(stderr, "\r[%s] %llu/%llu  %.2f %s/s  ETA %02d:%02d%s", bar,
               static_cast<unsigned long long>(done), static_cast<unsigned long long>(total_), rate, unit_,
               static_cast<int>(eta) / 60, static_cast<int>(eta) % 60, final ? "\n" : "");
  std::fflush(stderr);
}

}  // namespace lfsim::io
