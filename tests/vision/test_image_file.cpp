// vision::read_image / decode_image: the size a header announces is checked before
// decoding, and every failure is one line naming the file.
#include "lfsim/vision/image_file.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <filesystem>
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
  EXPECT_EQ(error_of(truncated), "img: cannot decode image (PNG, JPEG, PPM expected)");
  EXPECT_EQ(error_of({'n', 'o', 't'}), "img: cannot decode image (PNG, JPEG, PPM expected)");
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
