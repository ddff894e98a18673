#include "lfsim/sim/dataset/encode.hpp"

#include "huffman_deflate.hpp"
#include "png_writer.hpp"

#include <libdeflate.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <array>
#include <cstring>
#include <stdexcept>

namespace lfsim::sim::dataset {
namespace {

void check_image(const cv::Mat& image) {
  if (image.empty()) throw std::invalid_argument("encode: empty image");
  if (image.type() != CV_8UC3 && image.type() != CV_8UC1)
    throw std::invalid_argument("encode: image type must be CV_8UC3 (BGR) or CV_8UC1, got type " +
                                std::to_string(image.type()));
}

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  out.push_back(static_cast<std::uint8_t>(v >> 24));
  out.push_back(static_cast<std::uint8_t>(v >> 16));
  out.push_back(static_cast<std::uint8_t>(v >> 8));
  out.push_back(static_cast<std::uint8_t>(v));
}

// A PNG chunk: length, type, data, CRC-32 over type and data (PNG spec section 5.3).
// The data must already sit in `out` after `start + 8`; this fills in length and CRC.
void finish_chunk(std::vector<std::uint8_t>& out, std::size_t start) {
  const std::size_t data_len = out.size() - start - 8;
  const auto len = static_cast<std::uint32_t>(data_len);
  out[start + 0] = static_cast<std::uint8_t>(len >> 24);
  out[start + 1] = static_cast<std::uint8_t>(len >> 16);
  out[start + 2] = static_cast<std::uint8_t>(len >> 8);
  out[start + 3] = static_cast<std::uint8_t>(len);
  const std::uint32_t crc = libdeflate_crc32(0, out.data() + start + 4, data_len + 4);
  put_u32(out, crc);
}

std::size_t begin_chunk(std::vector<std::uint8_t>& out, const char type[4]) {
  const std::size_t start = out.size();
  put_u32(out, 0);  // length, filled in by finish_chunk
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(type[i]));
  return start;
}

// Writes the filtered scanlines (filter byte + row) of `image`, converting B,G,R to
// PNG's R,G,B on the way, into `out` (size rows * (1 + row_bytes)).
void filter_scanlines(const cv::Mat& image, PngFilter filter, std::vector<std::uint8_t>& out) {
  const int channels = image.channels();
  const auto row_bytes = static_cast<std::size_t>(image.cols) * static_cast<std::size_t>(channels);
  const auto rows = static_cast<std::size_t>(image.rows);
  out.resize(rows * (row_bytes + 1));
  std::vector<std::uint8_t> prev(row_bytes, 0), cur(row_bytes);
  const auto filter_byte = static_cast<std::uint8_t>(filter == PngFilter::none ? 0
                                                     : filter == PngFilter::sub ? 1
                                                                                : 2);
  const auto bpp = static_cast<std::size_t>(channels);
  for (std::size_t y = 0; y < rows; ++y) {
    const std::uint8_t* src = image.ptr<std::uint8_t>(static_cast<int>(y));
    if (channels == 3) {
      for (std::size_t x = 0; x < row_bytes; x += 3) {
        cur[x] = src[x + 2];
        cur[x + 1] = src[x + 1];
        cur[x + 2] = src[x];
      }
    } else {
      std::memcpy(cur.data(), src, row_bytes);
    }
    std::uint8_t* dst = out.data() + y * (row_bytes + 1);
    dst[0] = filter_byte;
    ++dst;
    // Filter arithmetic is modulo 256 (PNG spec section 9.2).
    switch (filter) {
      case PngFilter::none:
        std::memcpy(dst, cur.data(), row_bytes);
        break;
      case PngFilter::sub:
        for (std::size_t x = 0; x < bpp; ++x) dst[x] = cur[x];
        for (std::size_t x = bpp; x < row_bytes; ++x)
          dst[x] = static_cast<std::uint8_t>(cur[x] - cur[x - bpp]);
        break;
      case PngFilter::up:
        for (std::size_t x = 0; x < row_bytes; ++x)
          dst[x] = static_cast<std::uint8_t>(cur[x] - prev[x]);
        break;
    }
    std::swap(prev, cur);
  }
}

}  // namespace

namespace detail {

// PNG = signature, IHDR, one IDAT with the zlib stream of the filtered scanlines, IEND.
std::vector<std::uint8_t> write_png(const cv::Mat& image, PngFilter filter, const ZlibWriter& zlib) {
  check_image(image);
  thread_local std::vector<std::uint8_t> filtered;
  filter_scanlines(image, filter, filtered);

  std::vector<std::uint8_t> out;
  // Literal-only DEFLATE: at most 15 bits per byte plus ~150 bytes per 128 KiB block.
  out.reserve(8 + 25 + 12 + filtered.size() * 15 / 8 + 4096 + 12);
  static constexpr std::uint8_t kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  for (const std::uint8_t b : kSignature) out.push_back(b);

  std::size_t start = begin_chunk(out, "IHDR");
  put_u32(out, static_cast<std::uint32_t>(image.cols));
  put_u32(out, static_cast<std::uint32_t>(image.rows));
  out.push_back(8);                                        // bit depth
  out.push_back(image.channels() == 3 ? 2 : 0);            // colour type: RGB or gray
  for (int i = 0; i < 3; ++i) out.push_back(0);            // deflate, adaptive filtering, no interlace
  finish_chunk(out, start);

  start = begin_chunk(out, "IDAT");
  zlib(filtered, out);
  finish_chunk(out, start);

  start = begin_chunk(out, "IEND");
  finish_chunk(out, start);
  return out;
}

}  // namespace detail

std::vector<std::uint8_t> encode_png(const cv::Mat& image, const PngOptions& options) {
  return detail::write_png(image, options.filter, [](const std::vector<std::uint8_t>& filtered,
                                                     std::vector<std::uint8_t>& out) {
    detail::zlib_huffman_only(filtered.data(), filtered.size(), out);
  });
}

std::vector<std::uint8_t> encode_jpeg(const cv::Mat& image, int quality) {
  check_image(image);
  if (quality < 1 || quality > 100)
    throw std::invalid_argument("encode: JPEG quality " + std::to_string(quality) +
                                " out of range (allowed 1..100)");
  std::vector<std::uint8_t> out;
  if (!cv::imencode(".jpg", image, out, {cv::IMWRITE_JPEG_QUALITY, quality}))
    throw std::runtime_error("encode: cv::imencode(.jpg) failed");
  return out;
}

std::vector<std::uint8_t> encode_image(const cv::Mat& image, const ImageEncoding& encoding) {
  return encoding.codec == ImageCodec::png ? encode_png(image, encoding.png)
                                           : encode_jpeg(image, encoding.jpeg_quality);
}

std::string image_extension(ImageCodec codec) { return codec == ImageCodec::png ? "png" : "jpg"; }

ImageCodec parse_image_codec(const std::string& text) {
  if (text == "png") return ImageCodec::png;
  if (text == "jpg" || text == "jpeg") return ImageCodec::jpeg;
  throw std::invalid_argument("image format '" + text + "' unknown (allowed png, jpg)");
}

}  // namespace lfsim::sim::dataset
