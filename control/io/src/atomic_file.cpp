#include "lfsim/io/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <system_error>
#include <utility>

namespace lfsim::io {
namespace {

namespace fs = std::filesystem;

// Concatenation by append (GCC 12 warns wrongly on "x" + std::string&&).
template <class... Parts>
std::string cat(const Parts&... parts) {
  std::string s;
  (s.append(parts), ...);
  return s;
}

[[noreturn]] void fail(int error, const std::string& what, const fs::path& path) {
  throw std::system_error(error, std::generic_category(), cat(what, " ", path.string()));
}

// Writes all of `data` to `fd`, fsyncs if asked and closes it; throws naming `path`.
void write_and_close(int fd, const fs::path& path, const void* data, std::size_t size, bool fsync_file) {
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

fs::path folder_of(const fs::path& p) { return p.has_parent_path() ? p.parent_path() : fs::path("."); }

// Why the folder that should hold a new file `p` cannot: the nearest ancestor that exists
// is not a directory, or the folder is missing.
std::string folder_problem(const fs::path& p) {
  const fs::path folder = folder_of(p);
  for (fs::path q = folder; !q.empty(); q = q.parent_path()) {
    struct stat st;
    if (::stat(q.c_str(), &st) == 0) {
      if (!S_ISDIR(st.st_mode)) return cat("'", q.string(), "' is not a directory");
      break;
    }
    if (q == q.parent_path()) break;
  }
  return cat("no such directory: '", folder.string(), "'");
}

std::string kind_name(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISBLK(mode)) return "a block device";
  return "not a regular file";
}

}  // namespace

OutputTarget resolve_output(const fs::path& path) {
  OutputTarget t;
  t.path = path;
  if (path.empty()) {
    t.problem = "empty path";
    return t;
  }
  struct stat st;
  if (::stat(path.c_str(), &st) == 0) {
    if (S_ISREG(st.st_mode)) {
      t.kind = OutputKind::regular;
      struct stat lst;
      if (::lstat(path.c_str(), &lst) == 0 && S_ISLNK(lst.st_mode)) {
        // Rename over the file the link names, not over the link.
        char real[PATH_MAX];
        if (::realpath(path.c_str(), real) == nullptr) {
          t.kind = OutputKind::refused;
          t.problem = cat("cannot follow the symbolic link: ", std::strerror(errno));
        } else {
          t.path = real;
        }
      }
    } else if (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)) {
      t.kind = OutputKind::stream;  // opened by its own name: /dev/stdout's magic link works
    } else if (S_ISDIR(st.st_mode)) {
      t.problem = "is a directory";
    } else {
      t.problem = cat("is ", kind_name(st.st_mode), " (a regular file, character device or FIFO expected)");
    }
    return t;
  }
  const int error = errno;
  if (error == ENOTDIR) {
    t.problem = folder_problem(path);
    return t;
  }
  if (error == ELOOP) {
    t.problem = "too many levels of symbolic links";
    return t;
  }
  if (error != ENOENT) {
    t.problem = std::strerror(error);
    return t;
  }
  // Absent, or a dangling symbolic link: follow the links by hand to the name to create.
  fs::path p = path;
  for (int hops = 0;; ++hops) {
    struct stat lst;
    if (::lstat(p.c_str(), &lst) != 0 || !S_ISLNK(lst.st_mode)) break;
    if (hops == 40) {
      t.problem = "too many levels of symbolic links";
      return t;
    }
    std::error_code ec;
    const fs::path to = fs::read_symlink(p, ec);
    if (ec) {
      t.problem = cat("cannot follow the symbolic link: ", ec.message());
      return t;
    }
    p = to.is_absolute() || !p.has_parent_path() ? to : p.parent_path() / to;
  }
  struct stat dst;
  const fs::path folder = folder_of(p);
  if (::stat(folder.c_str(), &dst) != 0 || !S_ISDIR(dst.st_mode)) {
    t.path = p;
    t.problem = folder_problem(p);
    return t;
  }
  t.path = p;
  t.kind = OutputKind::absent;
  return t;
}

void write_file(const fs::path& path, const void* data, std::size_t size, bool fsync_file) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) fail(errno, "cannot create", path);
  write_and_close(fd, path, data, size, fsync_file);
}

StagedFile::StagedFile(const fs::path& path, std::string_view bytes, const AtomicWrite& how)
    : target_(resolve_output(path)) {
  if (target_.kind == OutputKind::refused)
    throw std::system_error(std::make_error_code(std::errc::invalid_argument),
                            cat("cannot write ", path.string(), ": ", target_.problem));
  pending_ = true;
  if (target_.kind == OutputKind::stream) {
    stream_bytes_.assign(bytes);
    return;
  }
  if (!how.tmp.empty() && target_.path == path) {
    tmp_ = how.tmp;
    listed_ = TemporaryRegistration(tmp_);
    try {
      const int fd = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
      if (fd < 0) fail(errno, "cannot create a temporary file for", target_.path);
      write_and_close(fd, target_.path, bytes.data(), bytes.size(), how.fsync);
    } catch (...) {
      discard();
      throw;
    }
    return;
  }
  const std::string leaf = cat(".", target_.path.filename().string(), ".XXXXXX");
  std::string name = (folder_of(target_.path) / leaf).string();
  const int fd = ::mkstemp(name.data());
  if (fd < 0) fail(errno, "cannot create a temporary file for", target_.path);
  tmp_ = name;
  listed_ = TemporaryRegistration(tmp_);
  // mkstemp creates the file 0600; the output is ordinary data.
  if (::fchmod(fd, 0644) != 0) {
    const int e = errno;
    ::close(fd);
    discard();
    fail(e, "cannot write", target_.path);
  }
  try {
    write_and_close(fd, target_.path, bytes.data(), bytes.size(), how.fsync);
  } catch (...) {
    discard();
    throw;
  }
}

StagedFile StagedFile::adopt(const fs::path& path, const fs::path& tmp) {
  StagedFile s;
  s.target_ = resolve_output(path);
  s.tmp_ = tmp;
  s.listed_ = TemporaryRegistration(tmp);
  s.pending_ = true;
  if (s.target_.kind != OutputKind::regular && s.target_.kind != OutputKind::absent) {
    const std::string why = s.target_.problem.empty() ? "not a regular file" : s.target_.problem;
    s.discard();
    throw std::system_error(std::make_error_code(std::errc::invalid_argument),
                            cat("cannot write ", path.string(), ": ", why));
  }
  return s;
}

StagedFile::~StagedFile() { discard(); }

StagedFile::StagedFile(StagedFile&& other) noexcept
    : target_(std::move(other.target_)),
      tmp_(std::exchange(other.tmp_, {})),
      listed_(std::move(other.listed_)),
      stream_bytes_(std::move(other.stream_bytes_)),
      pending_(std::exchange(other.pending_, false)) {}

StagedFile& StagedFile::operator=(StagedFile&& other) noexcept {
  if (this != &other) {
    discard();
    target_ = std::move(other.target_);
    tmp_ = std::exchange(other.tmp_, {});
    listed_ = std::move(other.listed_);
    stream_bytes_ = std::move(other.stream_bytes_);
    pending_ = std::exchange(other.pending_, false);
  }
  return *this;
}

void StagedFile::discard() noexcept {
  if (!tmp_.empty()) ::unlink(tmp_.c_str());
  listed_.release();
  tmp_.clear();
  stream_bytes_.clear();
  pending_ = false;
}

void StagedFile::commit() {
  if (!pending_) return;
  if (target_.kind == OutputKind::stream) {
    pending_ = false;
    // In place: no O_CREAT (a device that vanished is not replaced by a regular file) and
    // no O_TRUNC (meaningless for a device or FIFO).
    const int fd = ::open(target_.path.c_str(), O_WRONLY | O_CLOEXEC | O_NOCTTY);
    if (fd < 0) fail(errno, "cannot open", target_.path);
    struct stat st;
    if (::fstat(fd, &st) != 0 || !(S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode))) {
      ::close(fd);
      fail(EEXIST, "no longer a device or FIFO:", target_.path);
    }
    const std::string bytes = std::move(stream_bytes_);
    stream_bytes_.clear();
    write_and_close(fd, target_.path, bytes.data(), bytes.size(), false);
    return;
  }
  if (::rename(tmp_.c_str(), target_.path.c_str()) != 0) {
    const int e = errno;
    discard();
    fail(e, "cannot rename a temporary file to", target_.path);
  }
  listed_.release();
  tmp_.clear();
  pending_ = false;
}

void write_file_atomic(const fs::path& path, std::string_view bytes, const AtomicWrite& how) {
  StagedFile(path, bytes, how).commit();
}

}  // namespace lfsim::io
