#include "lfsim/io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <string>
#include <system_error>

namespace lfsim::io {
namespace {

[[noreturn]] void fail(int error, const std::string& what, const std::filesystem::path& path) {
  throw std::system_error(error, std::generic_category(), what + " " + path.string());
}

// Writes all of `data` to `fd`, fsyncs if asked and closes it; throws naming `path`.
void write_and_close(int fd, const std::filesystem::path& path, const void* data, std::size_t size, bool fsync_file) {
  const auto* p = static_cast<const char*>(data);
  std::size_t left = size;
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      fail(e, "cannot write", path);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (fsync_file && ::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    fail(e, "cannot fsync", path);
  }
  if (::close(fd) != 0) fail(errno, "cannot close", path);
}

}  // namespace

void write_file(const std::filesystem::path& path, const void* data, std::size_t size, bool fsync_file) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(errno, "cannot create", path);
  write_and_close(fd, path, data, size, fsync_file);
}

void write_file_atomic(const std::filesystem::path& path, std::string_view bytes, const AtomicWrite& how) {
  std::filesystem::path tmp = how.tmp;
  if (tmp.empty()) {
    const std::filesystem::path dir = path.has_parent_path() ? path.parent_path() : ".";
    std::string leaf(".");
    leaf += path.filename().string();
    leaf += ".XXXXXX";
    std::string name = (dir / leaf).string();
    const int fd = ::mkstemp(name.data());
    if (fd < 0) fail(errno, "cannot create a temporary file for", path);
    tmp = name;
    // mkstemp creates the file 0600; the output is ordinary data.
    if (::fchmod(fd, 0644) != 0) {
      const int e = errno;
      ::close(fd);
      std::remove(name.c_str());
      fail(e, "cannot write", path);
    }
    try {
      write_and_close(fd, tmp, bytes.data(), bytes.size(), how.fsync);
    } catch (...) {
      std::remove(name.c_str());
      throw;
    }
  } else {
    try {
      write_file(tmp, bytes.data(), bytes.size(), how.fsync);
    } catch (...) {
      std::error_code ignored;
      std::filesystem::remove(tmp, ignored);
      throw;
    }
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    fail(e, "cannot rename a temporary file to", path);
  }
}

}  // namespace lfsim::io
