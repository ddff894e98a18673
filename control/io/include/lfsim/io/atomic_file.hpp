// Crash-safe file output: a file appears under its final name only once complete (write a
// temporary file in the same directory, optionally fsync it, rename it over the target,
// which POSIX makes atomic). Errors throw std::system_error naming the path.
#pragma once

#include <cstddef>
#include <filesystem>
#include <string_view>

namespace lfsim::io {

struct AtomicWrite {
  // The temporary file; empty = a fresh ".NAME.XXXXXX" beside the target (mkstemp), so
  // that concurrent writers never share one.
  std::filesystem::path tmp;
  bool fsync = false;  // fsync the data before the rename (survives a power loss)
};

// Writes `size` bytes to `path`, created or truncated, mode 0644 (less the umask).
void write_file(const std::filesystem::path& path, const void* data, std::size_t size, bool fsync_file);

// Writes `bytes` to a temporary file, then renames it to `path`. The temporary file is
// removed when a step fails.
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes, const AtomicWrite& how = {});

}  // namespace lfsim::io
