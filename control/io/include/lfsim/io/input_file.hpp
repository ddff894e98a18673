// Reading a file a user named, within a stated size: a directory, a missing file and one
// larger than the limit are refused with one line "PATH: what is wrong", and a device or
// FIFO without a size (/dev/zero) is read only up to the limit. The limits of each input
// are listed in docs/errors.md. Header-only.
#pragma once

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <system_error>

namespace lfsim {

// `what` names the input in messages ("scene file", "calibration file").
inline std::string read_input_file(const std::string& path, std::uint64_t max_bytes, const std::string& what) {
  namespace fs = std::filesystem;
  const auto fail = [&](const std::string& why) -> std::string {
    throw std::invalid_argument(path + ": " + why);
  };
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st)) fail("cannot open " + what + ": no such file");
  if (fs::is_directory(st)) fail("is a directory (" + what + " expected)");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail("cannot open " + what + ": " + std::strerror(errno));
  std::string bytes;
  constexpr std::size_t kChunk = 1 << 16;
  while (in) {
    const std::size_t at = bytes.size();
    if (at > max_bytes)
      fail(what + " larger than " + std::to_string(max_bytes) + " bytes (the limit for a " + what + ")");
    bytes.resize(at + kChunk);
    in.read(bytes.data() + at, static_cast<std::streamsize>(kChunk));
    bytes.resize(at + static_cast<std::size_t>(in.gcount()));
  }
  if (in.bad()) fail("read error");
  if (bytes.size() > max_bytes)
    fail(what + " larger than " + std::to_string(max_bytes) + " bytes (the limit for a " + what + ")");
  return bytes;
}

}  // namespace lfsim
