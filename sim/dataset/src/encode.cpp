#include "lfsim/sim/dataset/encode.hpp"

#include "huffman_deflate.hpp"

#include <libdeflate.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spng.h>
#include <zlib.h>

#include <array>
#include <cstring>
#include <memory>
#include <stdexcept>

namespace lfsim::sim::dataset {
namespace {

void check_image(const cv::Mat& image) {
  if (image.empty()) throw std::invalid_argument("encode: empty image");
  if (image.type() != CV_8UC3 && image.type() != CV_8UC1)
    throw std::invalid_argument("encode: image type must be CV_8UC3 (BGR) or CV_8UC1, got type " +
                                std::to_string(image.type()));
}

void check_level(int level, int max_level) {
  if (level < 0 || level > max_level)
    throw std::invalid_argument("encode: PNG deflate level " + std::to_string(level) +
                                " out of range (allowed 0.." + std::to_string(max_level) + ")");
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

struct CompressorDeleter {
  void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

// One compressor per thread and level: allocation costs more than compressing a
// small image, and a compressor may not be shared between threads.
libdeflate_compressor* compressor_for(int level) {
  thread_local std::array<std::unique_ptr<libdeflate_compressor, CompressorDeleter>, 13> cache;
  auto& slot = cache[static_cast<std::size_t>(level)];
  if (!slot) {
    slot.reset(libdeflate_alloc_compressor(level));
    if (!slot) throw std::bad_alloc();
  }
  return slot.get();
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

// PNG = signature, IHDR, one IDAT with the zlib stream of the filtered scanlines, IEND.
std::vector<std::uint8_t> encode_png_own(const cv::Mat& image, const PngOptions& options) {
  const bool huffman = options.backend == PngBackend::huffman;
  if (!huffman) check_level(options.level, 12);
  thread_local std::vector<std::uint8_t> filtered;
  filter_scanlines(image, options.filter, filtered);

  libdeflate_compressor* compressor = huffman ? nullptr : compressor_for(options.level);
  // Literal-only DEFLATE: at most 15 bits per byte plus ~150 bytes per 128 KiB block.
  const std::size_t bound = huffman ? filtered.size() * 15 / 8 + 4096
                                    : libdeflate_zlib_compress_bound(compressor, filtered.size());

  std::vector<std::uint8_t> out;
  out.reserve(8 + 25 + 12 + bound + 12);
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
  if (huffman) {
    detail::zlib_huffman_only(filtered.data(), filtered.size(), out);
  } else {
    const std::size_t data_at = out.size();
    out.resize(data_at + bound);
    const std::size_t n = libdeflate_zlib_compress(compressor, filtered.data(), filtered.size(),
                                                   out.data() + data_at, bound);
    if (n == 0) throw std::runtime_error("encode: libdeflate_zlib_compress failed");
    out.resize(data_at + n);
  }
  finish_chunk(out, start);

  start = begin_chunk(out, "IEND");
  finish_chunk(out, start);
  return out;
}

struct SpngCtxDeleter {
  void operator()(spng_ctx* c) const { spng_ctx_free(c); }
};

void spng_check(int err, const char* what) {
  if (err != 0) throw std::runtime_error(std::string("encode: ") + what + ": " + spng_strerror(err));
}

std::vector<std::uint8_t> encode_png_spng(const cv::Mat& image, const PngOptions& options) {
  check_level(options.level, 9);
  cv::Mat rgb;
  if (image.channels() == 3)
    cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
  else
    rgb = image.isContinuous() ? image : image.clone();

  std::unique_ptr<spng_ctx, SpngCtxDeleter> ctx(spng_ctx_new(SPNG_CTX_ENCODER));
  if (!ctx) throw std::bad_alloc();
  spng_check(spng_set_option(ctx.get(), SPNG_ENCODE_TO_BUFFER, 1), "SPNG_ENCODE_TO_BUFFER");
  spng_check(spng_set_option(ctx.get(), SPNG_IMG_COMPRESSION_LEVEL, options.level), "level");
  const int choice = options.filter == PngFilter::none ? SPNG_FILTER_CHOICE_NONE
                     : options.filter == PngFilter::sub ? SPNG_FILTER_CHOICE_SUB
                                                        : SPNG_FILTER_CHOICE_UP;
  spng_check(spng_set_option(ctx.get(), SPNG_FILTER_CHOICE, choice), "SPNG_FILTER_CHOICE");
  const int strategy = options.strategy == PngStrategy::huffman_only ? Z_HUFFMAN_ONLY
                       : options.strategy == PngStrategy::rle        ? Z_RLE
                                                                     : Z_DEFAULT_STRATEGY;
  spng_check(spng_set_option(ctx.get(), SPNG_IMG_COMPRESSION_STRATEGY, strategy), "strategy");

  spng_ihdr ihdr{};
  ihdr.width = static_cast<std::uint32_t>(image.cols);
  ihdr.height = static_cast<std::uint32_t>(image.rows);
  ihdr.bit_depth = 8;
  ihdr.color_type = image.channels() == 3 ? SPNG_COLOR_TYPE_TRUECOLOR : SPNG_COLOR_TYPE_GRAYSCALE;
  spng_check(spng_set_ihdr(ctx.get(), &ihdr), "spng_set_ihdr");
  spng_check(spng_encode_image(ctx.get(), rgb.data, rgb.total() * rgb.elemSize(), SPNG_FMT_PNG,
                               SPNG_ENCODE_FINALIZE),
             "spng_encode_image");
  std::size_t len = 0;
  int err = 0;
  void* buf = spng_get_png_buffer(ctx.get(), &len, &err);
  spng_check(err, "spng_get_png_buffer");
  std::vector<std::uint8_t> out(static_cast<std::uint8_t*>(buf), static_cast<std::uint8_t*>(buf) + len);
  std::free(buf);
  return out;
}

std::vector<std::uint8_t> encode_png_opencv(const cv::Mat& image, const PngOptions& options) {
  check_level(options.level, 9);
  std::vector<std::uint8_t> out;
  if (!cv::imencode(".png", image, out, {cv::IMWRITE_PNG_COMPRESSION, options.level}))
    throw std::runtime_error("encode: cv::imencode(.png) failed");
  return out;
}

}  // namespace

std::vector<std::uint8_t> encode_png(const cv::Mat& image, const PngOptions& options) {
  check_image(image);
  switch (options.backend) {
    case PngBackend::huffman:
    case PngBackend::libdeflate:
      return encode_png_own(image, options);
    case PngBackend::spng:
      return encode_png_spng(image, options);
    case PngBackend::opencv:
      return encode_png_opencv(image, options);
  }
  throw std::invalid_argument("encode: unknown PNG backend");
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
