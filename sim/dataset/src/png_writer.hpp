// The PNG container around a zlib stream of filtered scanlines. The library's encoder
// fills the stream by literal-only DEFLATE (huffman_deflate.hpp); the benchmark fills it
// with libdeflate to compare (reached through lfsim_dataset_internals).
#pragma once

#include "lfsim/sim/dataset/encode.hpp"

#include <opencv2/core.hpp>

#include <cstdint>
#include <functional>
#include <vector>

namespace lfsim::sim::dataset::detail {

// Appends a zlib stream of `filtered` (the filter-byte-prefixed scanlines) to `out`.
using ZlibWriter = std::function<void(const std::vector<std::uint8_t>& filtered, std::vector<std::uint8_t>& out)>;

// Signature, IHDR, one IDAT holding zlib(filtered scanlines of `image`), IEND. `image`
// is CV_8UC3 (B,G,R; written as R,G,B) or CV_8UC1; throws std::invalid_argument otherwise.
std::vector<std::uint8_t> write_png(const cv::Mat& image, PngFilter filter, const ZlibWriter& zlib);

}  // namespace lfsim::sim::dataset::detail
