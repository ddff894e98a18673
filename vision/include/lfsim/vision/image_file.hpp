// Reading a camera image from a file, safely: the size the file's header announces is
// checked before anything is decoded, and every failure is one line naming the file.
#pragma once

#include <opencv2/core/mat.hpp>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace lfsim::vision {

struct ImageLimits {
  std::uint64_t max_pixels = 50'000'000;   // width x height; 50 Mpx is beyond any robot camera
  std::uint64_t max_file_bytes = 1ull << 30;  // bytes, 1 GiB
};

// True when a PNG or JPEG header announces 8-bit samples in 3 colour channels (PNG
// colour type 2 at bit depth 8; JPEG 8-bit precision, 3 components), without decoding.
bool is_8bit_rgb(const std::vector<std::uint8_t>& bytes);

// Width and height as a PNG, JPEG or PPM/PGM header announces them, without decoding;
// nullopt for another format or a header too short to tell.
std::optional<cv::Size> announced_size(const std::vector<std::uint8_t>& bytes);

// Decodes `bytes` (PNG, JPEG, PPM, or what else OpenCV reads) into 8-bit B,G,R. Throws
// std::invalid_argument "NAME: what is wrong" when the header announces more than
// limits.max_pixels or the bytes do not decode ("NAME: cannot decode image: PNG: ...").
// PNG (libspng), JPEG (libjpeg) and PNM (P1-P6) are decoded without a word on stderr, to
// what cv::imdecode(IMREAD_COLOR) gives, EXIF orientation not applied; other formats
// (BMP, TIFF, ...) go to cv::imdecode.
cv::Mat decode_image(const std::vector<std::uint8_t>& bytes, const std::string& name, const ImageLimits& limits = {});

// Reads and decodes a file; the same errors, and for a missing file, a directory or a
// file larger than limits.max_file_bytes.
cv::Mat read_image(const std::string& path, const ImageLimits& limits = {});

}  // namespace lfsim::vision
