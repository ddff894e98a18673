// File helpers for dataset output. Writing goes through lfsim::io's crash-safe writer
// (lfsim/io/atomic_file.hpp): NAME.tmp, optionally fsync, rename.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace lfsim::sim::dataset::detail {

std::vector<std::uint8_t> read_file(const std::filesystem::path& path);

// The index of a sample file name "%09d.EXT" (EXT given without the dot); nullopt otherwise.
std::optional<std::uint64_t> parse_sample_name(const std::string& name, const std::string& ext);

}  // namespace lfsim::sim::dataset::detail
