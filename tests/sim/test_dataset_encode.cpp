// PNG and JPEG encoders: lossless round trip through OpenCV's decoder, determinism, and
// the Huffman code construction behind the literal-only DEFLATE stream.
#include "lfsim/sim/dataset/encode.hpp"
#include "lfsim/sim/dataset/synthetic.hpp"

// Private to lfsim::dataset: reached through lfsim_dataset_internals.
#include "huffman_deflate.hpp"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <numeric>
#include <random>

namespace {

using namespace lfsim::sim::dataset;

bool decodes_to(const std::vector<std::uint8_t>& png, const cv::Mat& image) {
  const cv::Mat d = cv::imdecode(png, cv::IMREAD_UNCHANGED);
  return !d.empty() && d.size() == image.size() && d.type() == image.type() &&
         cv::norm(d, image, cv::NORM_INF) == 0.0;
}

cv::Mat uniform_noise(int rows, int cols, int type, unsigned seed) {
  cv::Mat m(rows, cols, type);
  std::mt19937 rng(seed);
  for (auto it = m.datastart; it != m.dataend; ++it) *const_cast<uchar*>(it) = static_cast<uchar>(rng() & 0xff);
  return m;
}

struct Case {
  const char* name;
  PngOptions options;
};

const Case kCases[] = {
    {"huffman/up", {PngFilter::up}},
    {"huffman/sub", {PngFilter::sub}},
    {"huffman/none", {PngFilter::none}},
};

TEST(DatasetEncode, PngRoundTripsEveryFilterOnNoisyFrames) {
  SyntheticSampleSource source({}, 3);  // 640x480 gradient + noise + checker
  for (std::uint64_t i = 0; i < 2; ++i) {
    const cv::Mat image = source.make(i).image;
    for (const auto& c : kCases) {
      SCOPED_TRACE(c.name);
      EXPECT_TRUE(decodes_to(encode_png(image, c.options), image));
    }
  }
}

TEST(DatasetEncode, PngRoundTripsEdgeCases) {
  const cv::Mat incompressible = uniform_noise(67, 131, CV_8UC3, 5);  // flat histogram: 8-bit codes
  const cv::Mat flat(40, 50, CV_8UC3, cv::Scalar(7, 8, 9));          // one literal per block
  const cv::Mat gray = uniform_noise(33, 17, CV_8UC1, 6);
  const cv::Mat one(1, 1, CV_8UC3, cv::Scalar(1, 2, 3));
  const cv::Mat big = uniform_noise(300, 400, CV_8UC3, 8);  // several 128 KiB blocks
  const cv::Mat roi = big(cv::Rect(3, 5, 101, 77));           // not continuous in memory
  for (const auto& c : kCases) {
    SCOPED_TRACE(c.name);
    for (const cv::Mat* m : {&incompressible, &flat, &gray, &one, &big, &roi})
      EXPECT_TRUE(decodes_to(encode_png(*m, c.options), *m)) << m->cols << "x" << m->rows;
  }
}

TEST(DatasetEncode, HuffmanPngIsDeterministicAndNoLargerThanOpenCvOnCameraLikeImages) {
  const cv::Mat image = SyntheticSampleSource({}, 9).make(4).image;
  const auto a = encode_png(image), b = encode_png(image);
  EXPECT_EQ(a, b);
  // The default must not trade size for speed badly: within 5% of OpenCV's level 1.
  std::vector<std::uint8_t> reference;
  ASSERT_TRUE(cv::imencode(".png", image, reference, {cv::IMWRITE_PNG_COMPRESSION, 1}));
  EXPECT_LT(static_cast<double>(a.size()), 1.05 * static_cast<double>(reference.size()));
}

TEST(DatasetEncode, RejectsBadImagesAndSettings) {
  EXPECT_THROW(encode_png(cv::Mat()), std::invalid_argument);
  EXPECT_THROW(encode_png(cv::Mat(4, 4, CV_32FC3, cv::Scalar(0))), std::invalid_argument);
  EXPECT_THROW(encode_jpeg(cv::Mat(4, 4, CV_8UC3), 0), std::invalid_argument);
  EXPECT_THROW(parse_image_codec("bmp"), std::invalid_argument);
}

TEST(DatasetEncode, JpegDecodesToTheImageSize) {
  const cv::Mat image = SyntheticSampleSource({}, 3).make(0).image;
  const cv::Mat d = cv::imdecode(encode_jpeg(image, 90), cv::IMREAD_COLOR);
  ASSERT_FALSE(d.empty());
  EXPECT_EQ(d.size(), image.size());
  // Lossy, but close: mean absolute error of a few DN at quality 90.
  EXPECT_LT(cv::norm(d, image, cv::NORM_L1) / static_cast<double>(image.total() * 3), 8.0);
}

// Kraft sum of a prefix code: 1 for a complete code (RFC 1951 decoders accept only
// complete literal codes, except for a single symbol).
double kraft(const std::vector<std::uint8_t>& lens) {
  double s = 0;
  for (auto l : lens)
    if (l) s += std::ldexp(1.0, -l);
  return s;
}

TEST(DatasetEncode, HuffmanLengthsAreCompleteAndLimited) {
  using lfsim::sim::dataset::detail::huffman_code_lengths;
  // Fibonacci frequencies give a degenerate tree 29 deep without the limit.
  std::vector<std::uint64_t> fib(30);
  fib[0] = fib[1] = 1;
  for (std::size_t i = 2; i < fib.size(); ++i) fib[i] = fib[i - 1] + fib[i - 2];
  const auto lens = huffman_code_lengths(fib, 15);
  EXPECT_LE(*std::max_element(lens.begin(), lens.end()), 15);
  EXPECT_DOUBLE_EQ(kraft(lens), 1.0);

  std::vector<std::uint64_t> flat(257, 10);
  const auto flat_lens = huffman_code_lengths(flat, 15);
  EXPECT_DOUBLE_EQ(kraft(flat_lens), 1.0);
  for (auto l : flat_lens) EXPECT_TRUE(l == 8 || l == 9);

  std::vector<std::uint64_t> sparse(10, 0);
  sparse[3] = 5;
  const auto one = huffman_code_lengths(sparse, 15);
  EXPECT_EQ(one[3], 1);
  EXPECT_EQ(std::accumulate(one.begin(), one.end(), 0), 1);
}

}  // namespace
