#include "fs_util.hpp"

#include <cerrno>
#include <fstream>
#include <system_error>

namespace lfsim::sim::dataset::detail {

std::vector<std::uint8_t> read_file(const std::filesystem::path& path) {
  // A directory opens as a stream whose size is garbage (tellg -1): refuse anything that is
  // not a regular file before reading.
  std::error_code ec;
  const std::filesystem::file_status st = std::filesystem::status(path, ec);
  if (!ec && std::filesystem::is_directory(st))
    throw std::system_error(EISDIR, std::generic_category(), "cannot read " + path.string());
  if (!ec && !std::filesystem::is_regular_file(st))
    throw std::system_error(EINVAL, std::generic_category(), "cannot read " + path.string() + " (not a regular file)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::system_error(errno, std::generic_category(), "cannot open " + path.string());
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw std::system_error(EIO, std::generic_category(), "cannot read " + path.string());
  std::vector<std::uint8_t> data(static_cast<std::size_t>(size));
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
