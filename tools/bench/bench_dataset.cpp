// Dataset output path: image encoders, and the whole encode + write pipeline into
// webdataset shards with a synthetic source (rendering excluded). Figures: docs/performance.md.
#include "lfsim/sim/dataset/encode.hpp"
#include "lfsim/sim/dataset/synthetic.hpp"

#include "lfsim/sim/dataset/writer.hpp"

// The library's PNG container, for the comparison encoders (lfsim_dataset_internals).
#include "png_writer.hpp"

#include <benchmark/benchmark.h>
#include <libdeflate.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spng.h>
#include <unistd.h>
#include <zlib.h>

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <memory>
#include <vector>

namespace {

using namespace lfsim::sim::dataset;

// A noisy 640x480 frame: gradient + uniform noise of +-6 DN, like a camera image at
// moderate gain (noise is what makes PNG slow: it defeats the deflate matcher).
const cv::Mat& noisy_frame() {
  static const cv::Mat image = SyntheticSampleSource({}, 7).make(0).image;
  return image;
}

// ---- The encoders the library's PNG writer was measured against (docs/performance.md).
// Each must round-trip the frame exactly: a benchmark of a wrong encoder measures nothing.

struct CompressorDeleter {
  void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

// The library's PNG container with libdeflate's zlib stream at `level` (0 = stored).
std::vector<std::uint8_t> png_libdeflate(const cv::Mat& image, PngFilter filter, int level) {
  thread_local std::unique_ptr<libdeflate_compressor, CompressorDeleter> c;
  thread_local int c_level = -1;
  if (c_level != level) c.reset(libdeflate_alloc_compressor(level)), c_level = level;
  return detail::write_png(image, filter, [&](const std::vector<std::uint8_t>& in, std::vector<std::uint8_t>& out) {
    const std::size_t at = out.size(), bound = libdeflate_zlib_compress_bound(c.get(), in.size());
    out.resize(at + bound);
    out.resize(at + libdeflate_zlib_compress(c.get(), in.data(), in.size(), out.data() + at, bound));
  });
}

struct SpngDeleter {
  void operator()(spng_ctx* c) const { spng_ctx_free(c); }
};

// libspng with its bundled zlib, `up` filter, level 1; `huffman_only` selects zlib's
// Z_HUFFMAN_ONLY strategy (no match search, like the library's writer).
std::vector<std::uint8_t> png_spng(const cv::Mat& image, bool huffman_only) {
  cv::Mat rgb;
  cv::cvtColor(image, rgb, cv::COLOR_BGR2RGB);
  std::unique_ptr<spng_ctx, SpngDeleter> ctx(spng_ctx_new(SPNG_CTX_ENCODER));
  spng_set_option(ctx.get(), SPNG_ENCODE_TO_BUFFER, 1);
  spng_set_option(ctx.get(), SPNG_IMG_COMPRESSION_LEVEL, 1);
  spng_set_option(ctx.get(), SPNG_FILTER_CHOICE, SPNG_FILTER_CHOICE_UP);
  spng_set_option(ctx.get(), SPNG_IMG_COMPRESSION_STRATEGY, huffman_only ? Z_HUFFMAN_ONLY : Z_DEFAULT_STRATEGY);
  spng_ihdr ihdr{};
  ihdr.width = static_cast<std::uint32_t>(rgb.cols);
  ihdr.height = static_cast<std::uint32_t>(rgb.rows);
  ihdr.bit_depth = 8;
  ihdr.color_type = SPNG_COLOR_TYPE_TRUECOLOR;
  spng_set_ihdr(ctx.get(), &ihdr);
  std::vector<std::uint8_t> out;
  if (spng_encode_image(ctx.get(), rgb.data, rgb.total() * rgb.elemSize(), SPNG_FMT_PNG, SPNG_ENCODE_FINALIZE) != 0)
    return out;
  std::size_t len = 0;
  int err = 0;
  void* buf = spng_get_png_buffer(ctx.get(), &len, &err);
  if (err == 0) out.assign(static_cast<std::uint8_t*>(buf), static_cast<std::uint8_t*>(buf) + len);
  std::free(buf);
  return out;
}

std::vector<std::uint8_t> png_opencv(const cv::Mat& image) {
  std::vector<std::uint8_t> out;
  cv::imencode(".png", image, out, {cv::IMWRITE_PNG_COMPRESSION, 1});
  return out;
}

void encode_png_bench(benchmark::State& state, const std::function<std::vector<std::uint8_t>(const cv::Mat&)>& encode) {
  const cv::Mat& image = noisy_frame();
  const cv::Mat decoded = cv::imdecode(encode(image), cv::IMREAD_UNCHANGED);
  if (decoded.size() != image.size() || cv::norm(decoded, image, cv::NORM_INF) != 0.0) {
    state.SkipWithError("the encoder does not round-trip the frame");
    return;
  }
  std::size_t bytes = 0;
  for (auto _ : state) {
    auto png = encode(image);
    bytes = png.size();
    benchmark::DoNotOptimize(png.data());
  }
  state.counters["bytes"] = static_cast<double>(bytes);
  state.counters["ratio"] = static_cast<double>(bytes) / static_cast<double>(image.total() * 3);
}

void BM_EncodePng_opencv(benchmark::State& s) { encode_png_bench(s, png_opencv); }
void BM_EncodePng_spng(benchmark::State& s) { encode_png_bench(s, [](const cv::Mat& m) { return png_spng(m, false); }); }
void BM_EncodePng_spng_huff(benchmark::State& s) { encode_png_bench(s, [](const cv::Mat& m) { return png_spng(m, true); }); }
void BM_EncodePng_huffman(benchmark::State& s) {
  encode_png_bench(s, [](const cv::Mat& m) { return encode_png(m, {PngFilter::up}); });
}
void BM_EncodePng_huffman_sub(benchmark::State& s) {
  encode_png_bench(s, [](const cv::Mat& m) { return encode_png(m, {PngFilter::sub}); });
}
void BM_EncodePng_libdeflate(benchmark::State& s) {
  encode_png_bench(s, [](const cv::Mat& m) { return png_libdeflate(m, PngFilter::up, 1); });
}
void BM_EncodePng_libdeflate_stored(benchmark::State& s) {
  encode_png_bench(s, [](const cv::Mat& m) { return png_libdeflate(m, PngFilter::none, 0); });
}

BENCHMARK(BM_EncodePng_opencv)->Name("BM_EncodePng/opencv")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EncodePng_spng)->Name("BM_EncodePng/spng")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EncodePng_spng_huff)->Name("BM_EncodePng/spng_huffman")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EncodePng_huffman)->Name("BM_EncodePng/huffman")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EncodePng_huffman_sub)->Name("BM_EncodePng/huffman_sub")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EncodePng_libdeflate)->Name("BM_EncodePng/libdeflate")->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EncodePng_libdeflate_stored)->Name("BM_EncodePng/libdeflate_stored")->Unit(benchmark::kMillisecond);

void BM_EncodeJpeg(benchmark::State& state) {
  const cv::Mat& image = noisy_frame();
  std::size_t bytes = 0;
  for (auto _ : state) {
    auto jpg = encode_jpeg(image, static_cast<int>(state.range(0)));
    bytes = jpg.size();
    benchmark::DoNotOptimize(jpg.data());
  }
  state.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_EncodeJpeg)->Arg(95)->Unit(benchmark::kMillisecond);

void BM_SyntheticSource(benchmark::State& state) {
  SyntheticSampleSource source({}, 7);
  std::uint64_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(source.make(i++).image.data);
}
BENCHMARK(BM_SyntheticSource)->Unit(benchmark::kMillisecond);

// Replays a few pre-made noisy 640x480 frames, so that the write benchmark measures the
// output path (label validation, PNG encoding, JSON, tar or files) and not the source.
class ReplaySource final : public SampleSource {
 public:
  ReplaySource() {
    static const std::vector<Sample> frames = [] {
      std::vector<Sample> f;
      SyntheticSampleSource s({}, 7);
      for (std::uint64_t i = 0; i < 8; ++i) f.push_back(s.make(i));
      return f;
    }();
    frames_ = &frames;
  }
  Sample make(std::uint64_t index) override {
    const Sample& f = (*frames_)[index % frames_->size()];
    return Sample{index, f.image.clone(), f.labels};
  }

 private:
  const std::vector<Sample>* frames_;
};

// Samples into a dataset on the local disk (temp directory) with `jobs` workers.
// items_per_second is per second of process CPU time (all threads), which stays
// meaningful on a shared, loaded machine: the cost per sample is its inverse, and with
// J idle cores the wall-clock rate is up to J times higher.
void BM_WriteDataset(benchmark::State& state, DatasetFormat format) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("lfsim-bench-dataset-" + std::to_string(::getpid()));
  constexpr std::uint64_t kSamples = 96;
  for (auto _ : state) {
    state.PauseTiming();
    fs::remove_all(dir);
    DatasetConfig c;
    c.out_dir = dir;
    c.format = format;
    c.count = kSamples;
    c.jobs = static_cast<unsigned>(state.range(0));
    c.samples_per_shard = 1000;
    state.ResumeTiming();
    write_dataset(c, [] { return std::make_unique<ReplaySource>(); });
  }
  fs::remove_all(dir);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * kSamples));
}
BENCHMARK_CAPTURE(BM_WriteDataset, webdataset, DatasetFormat::webdataset)
    ->ArgName("jobs")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();
BENCHMARK_CAPTURE(BM_WriteDataset, folder, DatasetFormat::folder)
    ->ArgName("jobs")->Arg(2)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

}  // namespace
