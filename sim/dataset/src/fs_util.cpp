#include "fs_util.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <fstream>
#include <system_error>

namespace lfsim::sim::dataset::detail {

void write_file(const std::filesystem::path& path, const void* data, std::size_t size, bool fsync_file) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::system_error(errno, std::generic_category(), "cannot create " + path.string());
  const auto* p = static_cast<const char*>(data);
  std::size_t left = size;
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      throw std::system_error(e, std::generic_category(), "cannot write " + path.string());
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (fsync_file && ::fsync(fd) != 0) {
    const int e = errno;
    ::close(fd);
    throw std::system_error(e, std::generic_category(), "cannot fsync " + path.string());
  }
  if (::close(fd) != 0) throw std::system_error(errno, std::generic_category(), "cannot close " + path.string());
}

void write_file_atomic(const std::filesystem::path& path, const std::filesystem::path& tmp,
                       const void* data, std::size_t size, bool fsync_file) {
  write_file(tmp, data, size, fsync_file);
  std::filesystem::rename(tmp, path);
}

std::vector<std::uint8_t> read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::system_error(errno, std::generic_category(), "cannot open " + path.string());
  in.seekg(0, std::ios::end);
  std::vector<std::uint8_t> data(static_cast<std::size_t>(in.tellg()));
  in.seekg(0);
  in.read(reinterpret_cast<char*>(data.data()), static_cast<std::streamsize>(data.size()));
  if (!in) throw std::system_error(errno, std::generic_category(), "cannot read " + path.string());
  return data;
}

std::optional<std::uint64_t> parse_sample_name(const std::string& name, const std::string& ext) {
  if (name.size() != 9 + 1 + ext.size() || name[9] != '.' || name.compare(10, ext.size(), ext) != 0)
    return std::nullopt;
  std::uint64_t v = 0;
  for (int i = 0; i < 9; ++i) {
    const char c = name[static_cast<std::size_t>(i)];
    if (c < '0' || c > '9') return std::nullopt;
    v = v * 10 + static_cast<std::uint64_t>(c - '0');
  }
  return v;
}

}  // namespace lfsim::sim::dataset::detail
