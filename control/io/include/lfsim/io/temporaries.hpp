// The temporary files a process has open right now, listed where a signal handler can
// reach them: a run stopped by SIGINT or SIGTERM deletes them before it dies (SIGKILL
// cannot be caught: what it leaves is for the next run to clean up).
#pragma once

#include <filesystem>

namespace lfsim::io {

// Lists `path` while the object lives. Paths past the list's capacity (256) or longer
// than PATH_MAX are not listed: a signal then leaves them, as SIGKILL would.
class TemporaryRegistration {
 public:
  TemporaryRegistration() = default;
  explicit TemporaryRegistration(const std::filesystem::path& path);
  ~TemporaryRegistration() { release(); }
  TemporaryRegistration(TemporaryRegistration&& other) noexcept : slot_(other.slot_) { other.slot_ = -1; }
  TemporaryRegistration& operator=(TemporaryRegistration&& other) noexcept;
  TemporaryRegistration(const TemporaryRegistration&) = delete;
  TemporaryRegistration& operator=(const TemporaryRegistration&) = delete;

  // Takes the path off the list (after it was renamed or deleted).
  void release() noexcept;

 private:
  int slot_ = -1;
};

// Deletes every listed file. Async-signal-safe (unlink(2) on a static table), so that a
// signal handler may call it and then re-raise its signal.
void remove_listed_temporaries() noexcept;

}  // namespace lfsim::io
