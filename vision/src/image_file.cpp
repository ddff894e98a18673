#include "lfsim/vision/image_file.hpp"

#include "lfsim/io/input_file.hpp"

#include <opencv2/imgcodecs.hpp>

#include <cctype>
#include <stdexcept>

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
// JPG and DAC), whose payload holds height then width.
std::optional<cv::Size> jpeg_size(const std::vector<std::uint8_t>& b) {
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
    if (sof) {
      if (i + 9 > b.size()) return std::nullopt;
      return cv::Size(static_cast<int>(be16(b, i + 7)), static_cast<int>(be16(b, i + 5)));
    }
    i += 2 + length;
  }
  return std::nullopt;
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

}  // namespace

std::optional<cv::Size> announced_size(const std::vector<std::uint8_t>& b) {
  static constexpr std::uint8_t kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (b.size() >= 24 && std::equal(kPng, kPng + 8, b.begin())) {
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
  cv::Mat img;
  try {
    img = cv::imdecode(bytes, cv::IMREAD_COLOR);
  } catch (const cv::Exception&) {
    img.release();  // OpenCV's own limits (CV_IO_MAX_IMAGE_PIXELS) and decoder errors
  }
  if (img.empty()) bad(name, "cannot decode image (PNG, JPEG, PPM expected)");
  return img;
}

cv::Mat read_image(const std::string& path, const ImageLimits& limits) {
  const std::string text = read_input_file(path, limits.max_file_bytes, "image file");
  if (text.empty()) bad(path, "empty file");
  return decode_image(std::vector<std::uint8_t>(text.begin(), text.end()), path, limits);
}

}  // namespace lfsim::vision
