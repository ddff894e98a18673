// Image encoders for datasets: a fast lossless PNG writer and JPEG.
//
// OpenCV's PNG writer (zlib, adaptive filters) costs about 25 ms for a noisy 640x480 frame;
// a dataset of 150 images/s on two cores cannot afford that. Sensor noise defeats LZ77
// matching, so the default here is a PNG writer of our own: the `up` scanline filter
// followed by literal-only DEFLATE (Huffman coding of the filtered bytes, no match
// search), several times faster than any zlib level and about as small
// (benchmarks: tools/bench/bench_dataset.cpp, which also holds the libdeflate, spng and
// OpenCV encoders it was measured against; figures: docs/performance.md).
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace lfsim::sim::dataset {

// PNG scanline filter (PNG spec section 9). `up` predicts each byte from the row above;
// on camera images with sensor noise it compresses about as well as adaptive filtering
// and costs one subtraction per byte.
enum class PngFilter { none, sub, up };

struct PngOptions {
  PngFilter filter = PngFilter::up;
};

// Encodes an 8-bit image (CV_8UC3 in OpenCV's B,G,R order, or CV_8UC1) as PNG (RGB or
// gray, 8 bits per sample). Throws std::invalid_argument for any other type or an empty image.
std::vector<std::uint8_t> encode_png(const cv::Mat& image, const PngOptions& options = {});

// Encodes as baseline JPEG via OpenCV; `quality` 1..100 (typical 95).
std::vector<std::uint8_t> encode_jpeg(const cv::Mat& image, int quality);

enum class ImageCodec { png, jpeg };

struct ImageEncoding {
  ImageCodec codec = ImageCodec::png;
  PngOptions png;
  int jpeg_quality = 95;  // 1..100, used when codec == jpeg
};

std::vector<std::uint8_t> encode_image(const cv::Mat& image, const ImageEncoding& encoding);

// File extension without the dot: "png" or "jpg".
std::string image_extension(ImageCodec codec);

// Parses "png" / "jpg" / "jpeg"; throws std::invalid_argument naming the value otherwise.
ImageCodec parse_image_codec(const std::string& text);

}  // namespace lfsim::sim::dataset
