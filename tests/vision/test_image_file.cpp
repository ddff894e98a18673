// vision::read_image / decode_image: the size a header announces is checked before
// decoding, and every failure is one line naming the file.
#include "lfsim/vision/image_file.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <utility>
#include <string>
#include <vector>

namespace lfsim::vision {
namespace {

using ::testing::HasSubstr;

std::vector<std::uint8_t> encoded(const std::string& ext, int w, int h) {
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(10, 120, 200));
  std::vector<std::uint8_t> out;
  cv::imencode(ext, img, out);
  return out;
}

std::string error_of(const std::vector<std::uint8_t>& bytes, const ImageLimits& limits = {}) {
  try {
    decode_image(bytes, "img", limits);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(accepted)";
}

TEST(ImageFile, HeadersAnnounceTheirSize) {
  for (const char* ext : {".png", ".jpg", ".ppm"}) {
    SCOPED_TRACE(ext);
    const auto size = announced_size(encoded(ext, 37, 23));
    ASSERT_TRUE(size.has_value());
    EXPECT_EQ(size->width, 37);
    EXPECT_EQ(size->height, 23);
  }
  EXPECT_FALSE(announced_size(encoded(".bmp", 8, 8)).has_value());  // read by OpenCV alone
  EXPECT_FALSE(announced_size({0xff, 0xd8, 0xff}).has_value());     // too short to tell
}

TEST(ImageFile, DecodesEveryFormatToBgr) {
  for (const char* ext : {".png", ".jpg", ".ppm", ".bmp"}) {
    SCOPED_TRACE(ext);
    const cv::Mat img = decode_image(encoded(ext, 16, 12), "img");
    EXPECT_EQ(img.type(), CV_8UC3);
    EXPECT_EQ(img.cols, 16);
    EXPECT_EQ(img.rows, 12);
  }
}

TEST(ImageFile, RefusesTooLargeAndBrokenImagesInOneLine) {
  ImageLimits small;
  small.max_pixels = 100;
  EXPECT_EQ(error_of(encoded(".png", 20, 10), small), "img: the image header announces 20x10 pixels (allowed at most 100)");
  EXPECT_THAT(error_of(encoded(".jpg", 20, 10), small), HasSubstr("announces 20x10 pixels"));
  EXPECT_THAT(error_of(encoded(".ppm", 20, 10), small), HasSubstr("announces 20x10 pixels"));
  const std::vector<std::uint8_t> ppm = {'P', '6', ' ', '9', '9', '9', '9', '9', '9', '9', '9', '9', '9', ' ', '1', '\n'};
  EXPECT_EQ(error_of(ppm), "img: the image header announces an impossible size");
  std::vector<std::uint8_t> truncated = encoded(".png", 64, 64);
  truncated.resize(truncated.size() / 2);
  EXPECT_THAT(error_of(truncated), HasSubstr("img: cannot decode image: PNG: "));
  EXPECT_THAT(error_of({'n', 'o', 't'}), HasSubstr("img: cannot decode image: not a PNG, JPEG or PNM"));
}

// The decoders of decode_image against cv::imdecode(IMREAD_COLOR), byte for byte: every
// PNG colour type and depth, JPEG colour and grey, PNM binary and ASCII.
TEST(ImageFile, DecodesAsOpenCvDoesByteForByte) {
  cv::Mat colour(23, 37, CV_8UC3), grey(23, 37, CV_8UC1), colour16(23, 37, CV_16UC3), alpha(23, 37, CV_8UC4);
  cv::RNG rng(7);
  rng.fill(colour, cv::RNG::UNIFORM, 0, 256);
  rng.fill(grey, cv::RNG::UNIFORM, 0, 256);
  rng.fill(colour16, cv::RNG::UNIFORM, 0, 65536);
  rng.fill(alpha, cv::RNG::UNIFORM, 0, 256);
  std::vector<std::pair<std::string, std::vector<std::uint8_t>>> files;
  const auto add = [&](const std::string& what, const std::string& ext, const cv::Mat& m,
                       const std::vector<int>& params = {}) {
    std::vector<std::uint8_t> bytes;
    ASSERT_TRUE(cv::imencode(ext, m, bytes, params));
    files.emplace_back(what, bytes);
  };
  add("png rgb8", ".png", colour);
  add("png grey8", ".png", grey);
  add("png rgb16", ".png", colour16);
  add("png rgba8", ".png", alpha);
  add("jpeg colour", ".jpg", colour, {cv::IMWRITE_JPEG_QUALITY, 80});
  add("jpeg grey", ".jpg", grey);
  add("ppm binary", ".ppm", colour);
  add("pgm binary", ".pgm", grey);
  add("ppm ascii", ".ppm", colour, {cv::IMWRITE_PXM_BINARY, 0});
  add("pgm ascii", ".pgm", grey, {cv::IMWRITE_PXM_BINARY, 0});
  for (const char* f : {"sample.png"}) {
    std::ifstream in(std::string(LFSIM_TEST_DATA_DIR) + "/" + f, std::ios::binary);
    files.emplace_back(f, std::vector<std::uint8_t>((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()));
  }
  for (const auto& [what, bytes] : files) {
    SCOPED_TRACE(what);
    const cv::Mat ours = decode_image(bytes, "img");
    const cv::Mat theirs = cv::imdecode(bytes, cv::IMREAD_COLOR);
    ASSERT_EQ(ours.type(), CV_8UC3);
    ASSERT_EQ(ours.size(), theirs.size());
    EXPECT_EQ(cv::norm(ours, theirs, cv::NORM_INF), 0.0);
  }
}

// A broken file is one line from decode_image and nothing on stderr from a library.
TEST(ImageFile, BrokenFilesPrintNothing) {
  std::vector<std::vector<std::uint8_t>> broken;
  for (const char* ext : {".png", ".jpg", ".ppm"}) {
    std::vector<std::uint8_t> b = encoded(ext, 64, 48);
    std::vector<std::uint8_t> cut(b.begin(), b.begin() + static_cast<long>(b.size() / 2));
    broken.push_back(cut);
    for (std::size_t i = b.size() / 3; i + 8 < b.size(); i += 29) b[i] ^= 0x5a;  // corrupt the data
    broken.push_back(b);
  }
  for (const auto& b : broken) {
    testing::internal::CaptureStderr();
    try {
      (void)decode_image(b, "img");
    } catch (const std::invalid_argument&) {
    }
    EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  }
}

TEST(ImageFile, ReadImageNamesMissingFilesAndDirectories) {
  const std::string dir = std::filesystem::temp_directory_path().string();
  const auto read_error = [](const std::string& path) {
    try {
      read_image(path);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(read_error(dir), dir + ": is a directory (image file expected)");
  EXPECT_EQ(read_error(dir + "/lfsim-no-such-image.png"),
            dir + "/lfsim-no-such-image.png: cannot open image file: no such file");
}

}  // namespace
}  // namespace lfsim::vision
