// File helpers for crash-safe dataset output: a file appears under its final name only
// once complete (write to NAME.tmp, optionally fsync, rename, which POSIX makes atomic).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace lfsim::sim::dataset::detail {

void write_file(const std::filesystem::path& path, const void* data, std::size_t size, bool fsync_file);
// Writes `tmp`, then renames it to `path`.
void write_file_atomic(const std::filesystem::path& path, const std::filesystem::path& tmp,
                       const void* data, std::size_t size, bool fsync_file);
std::vector<std::uint8_t> read_file(const std::filesystem::path& path);

// The index of a sample file name "%09d.EXT" (EXT given without the dot); nullopt otherwise.
std::optional<std::uint64_t> parse_sample_name(const std::string& name, const std::string& ext);

}  // namespace lfsim::sim::dataset::detail
