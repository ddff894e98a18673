// Dataset output path: image encoders, and the whole encode + write pipeline into
// webdataset shards with a synthetic source (rendering excluded). Figures: docs/performance.md.
#include "lfsim/sim/dataset/encode.hpp"
#include "lfsim/sim/dataset/synthetic.hpp"

#include "lfsim/sim/dataset/writer.hpp"

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <vector>

namespace {

using namespace lfsim::sim::dataset;

// A noisy 640x480 frame: gradient + uniform noise of +-6 DN, like a camera image at
// moderate gain (noise is what makes PNG slow: it defeats the deflate matcher).
const cv::Mat& noisy_frame() {
  static const cv::Mat image = SyntheticSampleSource({}, 7).make(0).image;
  return image;
}

void encode_png_bench(benchmark::State& state, PngOptions options) {
  const cv::Mat& image = noisy_frame();
  std::size_t bytes = 0;
  for (auto _ : state) {
    auto png = encode_png(image, options);
    bytes = png.size();
    benchmark::DoNotOptimize(png.data());
  }
  state.counters["bytes"] = static_cast<double>(bytes);
  state.counters["ratio"] = static_cast<double>(bytes) / static_cast<double>(image.total() * 3);
}

void BM_EncodePng_opencv(benchmark::State& s) { encode_png_bench(s, {PngBackend::opencv, 1, PngFilter::up}); }
void BM_EncodePng_spng(benchmark::State& s) { encode_png_bench(s, {PngBackend::spng, 1, PngFilter::up}); }
void BM_EncodePng_spng_huff(benchmark::State& s) { encode_png_bench(s, {PngBackend::spng, 1, PngFilter::up, PngStrategy::huffman_only}); }
void BM_EncodePng_huffman(benchmark::State& s) { encode_png_bench(s, {PngBackend::huffman, 1, PngFilter::up}); }
void BM_EncodePng_huffman_sub(benchmark::State& s) { encode_png_bench(s, {PngBackend::huffman, 1, PngFilter::sub}); }
void BM_EncodePng_libdeflate(benchmark::State& s) { encode_png_bench(s, {PngBackend::libdeflate, 1, PngFilter::up}); }
void BM_EncodePng_libdeflate_stored(benchmark::State& s) { encode_png_bench(s, {PngBackend::libdeflate, 0, PngFilter::none}); }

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
