#include "lfsim/vision/image_file.hpp"

#include "lfsim/io/input_file.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <spng.h>

#include <cctype>
#include <csetjmp>
#include <cstdio>  // jpeglib.h needs FILE
#include <memory>
#include <stdexcept>

#include <jpeglib.h>

namespace lfsim::vision {
namespace {

[[noreturn]] void bad(const std::string& name, const std::string& what) {
  throw std::invalid_argument(name + ": " + what);
}

std::uint32_t be16(const std::vector<std::uint8_t>& b, std::size_t i) {
  return (std::uint32_t{b[i]} << 8) | b[i + 1];
}
std::uint32_t be32(const std::vector<std::uint8_t>& b, std::size_t i) { return (be16(b, i) << 16) | be16(b, i + 2); }

// JPEG: walk the marker segments to the first start-of-frame (SOF0..SOF15 except DHT,
// JPG and DAC) and return its offset; its payload holds the sample precision, height,
// width and the number of components.
std::optional<std::size_t> jpeg_sof(const std::vector<std::uint8_t>& b) {
  std::size_t i = 2;
  while (i + 4 <= b.size()) {
    if (b[i] != 0xff) return std::nullopt;
    const std::uint8_t marker = b[i + 1];
    if (marker == 0xff) {  // fill byte
      ++i;
      continue;
    }
    if (marker == 0xd8 || marker == 0x01 || (marker >= 0xd0 && marker <= 0xd7)) {  // no payload
      i += 2;
      continue;
    }
    const std::size_t length = be16(b, i + 2);
    if (length < 2) return std::nullopt;
    const bool sof = marker >= 0xc0 && marker <= 0xcf && marker != 0xc4 && marker != 0xc8 && marker != 0xcc;
    if (sof) return i + 10 <= b.size() ? std::optional<std::size_t>(i) : std::nullopt;
    i += 2 + length;
  }
  return std::nullopt;
}

std::optional<cv::Size> jpeg_size(const std::vector<std::uint8_t>& b) {
  const std::optional<std::size_t> i = jpeg_sof(b);
  if (!i) return std::nullopt;
  return cv::Size(static_cast<int>(be16(b, *i + 7)), static_cast<int>(be16(b, *i + 5)));
}

constexpr std::uint8_t kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

bool is_png(const std::vector<std::uint8_t>& b) {
  return b.size() >= 8 && std::equal(kPngSignature, kPngSignature + 8, b.begin());
}

// PNM: "P1".."P6", then width and height as decimal text (comments start with '#').
std::optional<cv::Size> pnm_size(const std::vector<std::uint8_t>& b) {
  std::size_t i = 2;
  std::uint64_t v[2] = {0, 0};
  for (std::uint64_t& x : v) {
    while (i < b.size() && (std::isspace(b[i]) || b[i] == '#')) {
      if (b[i] == '#')
        while (i < b.size() && b[i] != '\n') ++i;
      else
        ++i;
    }
    std::size_t digits = 0;
    for (; i < b.size() && std::isdigit(b[i]); ++i, ++digits) {
      if (digits >= 9) return cv::Size(-1, -1);  // over 999,999,999: absurd, refused below
      x = 10 * x + (b[i] - '0');
    }
    if (digits == 0) return std::nullopt;
  }
  return cv::Size(static_cast<int>(v[0]), static_cast<int>(v[1]));
}


// --- Decoders that never write to stderr ---
// cv::imdecode goes through libpng's default error handler, libjpeg's default message
// output and OpenCV's own std::cerr report, so a broken file printed two to four lines of
// library text. PNG, JPEG and PNM are decoded here instead, to the same 8-bit BGR that
// cv::imdecode(IMREAD_COLOR) gives (the tests compare them byte for byte), and their
// errors come back as text for the one line the caller prints. EXIF orientation is not
// applied: the pixels are the ones stored, as a robot's camera gives them.

// PNG through libspng: every colour type and bit depth to 8-bit RGB (16-bit keeps the high
// byte, grey is replicated, palettes expanded, alpha dropped), then RGB to BGR.
// The size the decoder itself will allocate, checked again here: a file may announce one
// size in the header that announced_size() reads and hold another where the decoder looks.
bool too_large(std::uint64_t w, std::uint64_t h, std::uint64_t max_pixels, std::string& why) {
  if (w * h <= max_pixels) return false;
  why = "the image is " + std::to_string(w) + "x" + std::to_string(h) + " pixels (allowed at most " +
        std::to_string(max_pixels) + ")";
  return true;
}

cv::Mat decode_png(const std::vector<std::uint8_t>& b, std::uint64_t max_pixels, std::string& why) {
  const std::unique_ptr<spng_ctx, void (*)(spng_ctx*)> ctx(spng_ctx_new(0), spng_ctx_free);
  if (!ctx) {
    why = "out of memory";
    return {};
  }
  spng_ihdr ihdr{};
  std::size_t size = 0;
  int r = spng_set_png_buffer(ctx.get(), b.data(), b.size());
  if (!r) r = spng_get_ihdr(ctx.get(), &ihdr);
  if (!r && too_large(ihdr.width, ihdr.height, max_pixels, why)) return {};
  if (!r) r = spng_decoded_image_size(ctx.get(), SPNG_FMT_RGB8, &size);
  cv::Mat rgb;
  if (!r) {
    rgb.create(static_cast<int>(ihdr.height), static_cast<int>(ihdr.width), CV_8UC3);
    r = spng_decode_image(ctx.get(), rgb.data, size, SPNG_FMT_RGB8, 0);
  }
  if (r) {
    why = std::string("PNG: ") + spng_strerror(r);
    return {};
  }
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

// libjpeg's error manager, silenced: a fatal error jumps back with its message; warnings
// (corrupt data that still decodes) are dropped, as cv::imdecode drops them after printing.
struct JpegErrors {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void jpeg_fail(j_common_ptr c) {
  JpegErrors* e = reinterpret_cast<JpegErrors*>(c->err);
  (*c->err->format_message)(c, e->message);
  std::longjmp(e->jump, 1);
}

void jpeg_quiet(j_common_ptr) {}

// Decodes into `out` (created here) as BGR; "" on success, else libjpeg's message. No C++
// object with a destructor lives in this frame across the setjmp.
std::string decode_jpeg_into(const std::vector<std::uint8_t>& b, std::uint64_t max_pixels, cv::Mat& out) {
  jpeg_decompress_struct cinfo;
  JpegErrors err;
  cinfo.err = jpeg_std_error(&err.mgr);
  err.mgr.error_exit = jpeg_fail;
  err.mgr.output_message = jpeg_quiet;
  err.message[0] = '\0';
  if (setjmp(err.jump)) {
    jpeg_destroy_decompress(&cinfo);
    return err.message[0] ? err.message : "JPEG decoding failed";
  }
  jpeg_create_decompress(&cinfo);
  jpeg_mem_src(&cinfo, b.data(), static_cast<unsigned long>(b.size()));
  jpeg_read_header(&cinfo, TRUE);
  if (cinfo.num_components == 4) {  // CMYK / YCCK: libjpeg gives no BGR for them
    jpeg_destroy_decompress(&cinfo);
    return "CMYK JPEG images are not supported";
  }
  if (std::uint64_t{cinfo.image_width} * cinfo.image_height > max_pixels) {
    jpeg_destroy_decompress(&cinfo);
    return "the frame is larger than " + std::to_string(max_pixels) + " pixels";
  }
  cinfo.out_color_space = JCS_EXT_BGR;
  jpeg_start_decompress(&cinfo);
  out.create(static_cast<int>(cinfo.output_height), static_cast<int>(cinfo.output_width), CV_8UC3);
  while (cinfo.output_scanline < cinfo.output_height) {
    JSAMPROW row = out.ptr<JSAMPLE>(static_cast<int>(cinfo.output_scanline));
    jpeg_read_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_decompress(&cinfo);
  jpeg_destroy_decompress(&cinfo);
  return "";
}

cv::Mat decode_jpeg(const std::vector<std::uint8_t>& b, std::uint64_t max_pixels, std::string& why) {
  cv::Mat out;
  why = decode_jpeg_into(b, max_pixels, out);
  if (!why.empty()) {
    why = "JPEG: " + why;
    return {};
  }
  return out;
}

// PNM (Netpbm): P1/P4 bitmaps (1 = black), P2/P5 grey and P3/P6 colour, ASCII or binary,
// maxval 1..65535 (binary samples above 255 take two bytes, big-endian). Samples scale to
// 8 bits as round(255 v / maxval); grey is replicated to BGR.
class PnmReader {
 public:
  PnmReader(const std::vector<std::uint8_t>& b, std::uint64_t max_pixels) : b_(b), max_pixels_(max_pixels) {}

  cv::Mat decode(std::string& why) {
    const int kind = b_[1] - '0';
    std::uint64_t w = 0, h = 0, maxval = 1;
    if (!header_number(w) || !header_number(h) || ((kind != 1 && kind != 4) && !header_number(maxval)))
      return fail(why, "PNM: header is not 'P" + std::to_string(kind) + " width height" +
                           (kind == 1 || kind == 4 ? "'" : " maxval'"));
    if (w == 0 || h == 0 || maxval == 0 || maxval > 65535) return fail(why, "PNM: bad width, height or maxval");
    if (too_large(w, h, max_pixels_, why)) return {};
    const bool ascii = kind <= 3;
    if (!ascii) {
      if (i_ >= b_.size() || !std::isspace(b_[i_])) return fail(why, "PNM: no whitespace after the header");
      ++i_;  // exactly one whitespace byte before the raster
    }
    const int channels = (kind == 3 || kind == 6) ? 3 : 1;
    cv::Mat out(static_cast<int>(h), static_cast<int>(w), CV_8UC3);
    const std::size_t wide = maxval > 255 ? 2 : 1;
    for (int y = 0; y < out.rows; ++y) {
      std::uint8_t* row = out.ptr<std::uint8_t>(y);
      if (kind == 4) {  // packed bits, rows padded to whole bytes
        const std::size_t bytes = (static_cast<std::size_t>(w) + 7) / 8;
        if (b_.size() - i_ < bytes) return fail(why, "PNM: the raster ends early");
        for (int x = 0; x < out.cols; ++x) {
          const bool black = (b_[i_ + static_cast<std::size_t>(x) / 8] >> (7 - x % 8)) & 1;
          row[3 * x] = row[3 * x + 1] = row[3 * x + 2] = black ? 0 : 255;
        }
        i_ += bytes;
        continue;
      }
      for (int x = 0; x < out.cols; ++x) {
        std::uint8_t v[3];
        for (int c = 0; c < channels; ++c) {
          std::uint64_t s = 0;
          if (ascii) {
            if (kind == 1 ? !bit(s) : !header_number(s)) return fail(why, "PNM: the raster ends early or is not numbers");
          } else {
            if (b_.size() - i_ < wide) return fail(why, "PNM: the raster ends early");
            s = wide == 2 ? (std::uint64_t{b_[i_]} << 8 | b_[i_ + 1]) : b_[i_];
            i_ += wide;
          }
          if (s > maxval) return fail(why, "PNM: a sample exceeds maxval");
          v[c] = static_cast<std::uint8_t>(kind == 1 ? (s ? 0 : 255) : (255 * s + maxval / 2) / maxval);
        }
        if (channels == 1) v[1] = v[2] = v[0];
        row[3 * x] = v[2];  // B
        row[3 * x + 1] = v[1];
        row[3 * x + 2] = v[0];  // R
      }
    }
    return out;
  }

 private:
  static cv::Mat fail(std::string& why, const std::string& what) {
    why = what;
    return {};
  }
  void skip_space() {
    while (i_ < b_.size() && (std::isspace(b_[i_]) || b_[i_] == '#')) {
      if (b_[i_] == '#')
        while (i_ < b_.size() && b_[i_] != '\n') ++i_;
      else
        ++i_;
    }
  }
  bool header_number(std::uint64_t& x) {
    skip_space();
    std::size_t digits = 0;
    x = 0;
    for (; i_ < b_.size() && std::isdigit(b_[i_]); ++i_, ++digits) {
      if (digits >= 9) return false;
      x = 10 * x + (b_[i_] - '0');
    }
    return digits > 0;
  }
  bool bit(std::uint64_t& x) {  // P1: one character per pixel, whitespace optional
    skip_space();
    if (i_ >= b_.size() || (b_[i_] != '0' && b_[i_] != '1')) return false;
    x = b_[i_++] - '0';
    return true;
  }

  const std::vector<std::uint8_t>& b_;
  std::uint64_t max_pixels_;
  std::size_t i_ = 2;
};

}  // namespace

bool is_8bit_rgb(const std::vector<std::uint8_t>& b) {
  if (is_png(b)) return b.size() >= 26 && b[24] == 8 && b[25] == 2;  // IHDR: bit depth 8, colour type 2 (RGB)
  if (b.size() >= 4 && b[0] == 0xff && b[1] == 0xd8) {
    const std::optional<std::size_t> i = jpeg_sof(b);
    return i && b[*i + 4] == 8 && b[*i + 9] == 3;  // 8-bit precision, 3 components
  }
  return false;
}

std::optional<cv::Size> announced_size(const std::vector<std::uint8_t>& b) {
  if (b.size() >= 24 && is_png(b)) {
    const std::uint32_t w = be32(b, 16), h = be32(b, 20);  // IHDR, the first chunk
    if (w > 0x7fffffffu || h > 0x7fffffffu) return cv::Size(-1, -1);
    return cv::Size(static_cast<int>(w), static_cast<int>(h));
  }
  if (b.size() >= 4 && b[0] == 0xff && b[1] == 0xd8) return jpeg_size(b);
  if (b.size() >= 3 && b[0] == 'P' && b[1] >= '1' && b[1] <= '6') return pnm_size(b);
  return std::nullopt;
}

cv::Mat decode_image(const std::vector<std::uint8_t>& bytes, const std::string& name, const ImageLimits& limits) {
  if (const std::optional<cv::Size> s = announced_size(bytes)) {
    if (s->width <= 0 || s->height <= 0) bad(name, "the image header announces an impossible size");
    const std::uint64_t pixels = std::uint64_t(s->width) * std::uint64_t(s->height);
    if (pixels > limits.max_pixels)
      bad(name, "the image header announces " + std::to_string(s->width) + "x" + std::to_string(s->height) +
                    " pixels (allowed at most " + std::to_string(limits.max_pixels) + ")");
  }
  std::string why;
  cv::Mat img;
  if (is_png(bytes))
    img = decode_png(bytes, limits.max_pixels, why);
  else if (bytes.size() >= 3 && bytes[0] == 0xff && bytes[1] == 0xd8 && bytes[2] == 0xff)
    img = decode_jpeg(bytes, limits.max_pixels, why);
  else if (bytes.size() >= 3 && bytes[0] == 'P' && bytes[1] >= '1' && bytes[1] <= '6' && std::isspace(bytes[2]))
    img = PnmReader(bytes, limits.max_pixels).decode(why);
  else {
    // Other formats (BMP, TIFF, WebP, ...) as OpenCV reads them, which may print its own
    // report for a broken one.
    try {
      img = cv::imdecode(bytes, cv::IMREAD_COLOR);
    } catch (const cv::Exception&) {
      img.release();  // OpenCV's own limits (CV_IO_MAX_IMAGE_PIXELS) and decoder errors
    }
    if (img.empty()) why = "not a PNG, JPEG or PNM (PPM, PGM, PBM) image, nor another format OpenCV reads";
  }
  if (img.empty()) bad(name, "cannot decode image: " + (why.empty() ? std::string("no pixels") : why));
  return img;
}

cv::Mat read_image(const std::string& path, const ImageLimits& limits) {
  const std::string text = read_input_file(path, limits.max_file_bytes, "image file");
  if (text.empty()) bad(path, "empty file");
  return decode_image(std::vector<std::uint8_t>(text.begin(), text.end()), path, limits);
}

}  // namespace lfsim::vision
