// Crash-safe file output: a file appears under its final name only once complete (write a
// temporary file in the same directory, optionally fsync it, rename it over the target,
// which POSIX makes atomic). Errors throw std::system_error naming the path.
//
// What an output path may name (resolve_output): a regular file or nothing (renamed
// over), a character device or FIFO (written in place: /dev/null, /dev/stdout, a pipe),
// or a symbolic link to one of these (followed to its final target, which is then
// written or renamed over in its own directory; a dangling link creates its target).
// Directories, sockets and block devices are refused.
#pragma once

#include "lfsim/io/temporaries.hpp"

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

namespace lfsim::io {

struct AtomicWrite {
  // The temporary file; empty = a fresh ".NAME.XXXXXX" beside the target (mkstemp), so
  // that concurrent writers never share one. Used only when the target is the path
  // itself (not reached through a symbolic link).
  std::filesystem::path tmp;
  bool fsync = false;  // fsync the data before the rename (survives a power loss)
};

enum class OutputKind {
  absent,     // nothing there yet, in an existing directory: created by a rename
  regular,    // a regular file: replaced by a rename
  stream,     // a character device or FIFO: written in place
  refused,    // anything else; OutputTarget::problem says what
};

struct OutputTarget {
  std::filesystem::path path;  // the final target, symbolic links followed
  OutputKind kind = OutputKind::refused;
  // Why the path cannot be written, for a message "PATH: problem": "is a directory",
  // "no such directory: 'out'", "'a.txt' is not a directory", "is a socket (...)".
  std::string problem;
};

// Follows `path` through symbolic links (at most 40) and says what it names. Never
// throws for what the file system holds; the answer is a value.
OutputTarget resolve_output(const std::filesystem::path& path);

// Writes `size` bytes to `path`, created or truncated, mode 0644 (less the umask).
void write_file(const std::filesystem::path& path, const void* data, std::size_t size, bool fsync_file);

// One output, prepared but not yet visible: for a regular or absent target its bytes are
// in a temporary file beside the target (listed for signal cleanup, temporaries.hpp),
// for a stream they are held until commit(). Destroyed uncommitted, it deletes its
// temporary, so a command that fails leaves neither the output nor the temporary.
class StagedFile {
 public:
  StagedFile() = default;
  // Throws std::system_error naming `path` when it is refused (resolve_output) or the
  // temporary cannot be written.
  StagedFile(const std::filesystem::path& path, std::string_view bytes, const AtomicWrite& how = {});
  // Takes over `tmp`, already written by the caller beside `path` (an encoder that
  // needs a file name of its own); `path` must name a regular or absent file.
  static StagedFile adopt(const std::filesystem::path& path, const std::filesystem::path& tmp);
  ~StagedFile();
  StagedFile(StagedFile&& other) noexcept;
  StagedFile& operator=(StagedFile&& other) noexcept;
  StagedFile(const StagedFile&) = delete;
  StagedFile& operator=(const StagedFile&) = delete;

  // Renames the temporary over the target, or writes a stream's bytes; throws
  // std::system_error naming the target (the temporary is then deleted).
  void commit();
  const OutputTarget& target() const { return target_; }

 private:
  void discard() noexcept;

  OutputTarget target_;
  std::filesystem::path tmp_;  // empty for a stream, and once committed or discarded
  TemporaryRegistration listed_;
  std::string stream_bytes_;
  bool pending_ = false;
};

// Writes `bytes` to `path` at once: StagedFile(path, bytes, how).commit().
void write_file_atomic(const std::filesystem::path& path, std::string_view bytes, const AtomicWrite& how = {});

}  // namespace lfsim::io
