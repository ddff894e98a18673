// One labelled dataset sample and the interface that produces samples.
#pragma once

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <cstdint>
#include <functional>
#include <memory>

namespace lfsim::sim::dataset {

struct Sample {
  std::uint64_t index = 0;  // sample index within the dataset
  cv::Mat image;            // CV_8UC3, OpenCV's B,G,R order
  nlohmann::json labels;    // the frame's labels (schema: docs/datasets.md, label_schema.hpp)
};

// Produces sample `index` of a dataset. make() must be deterministic: its result depends
// only on the source's seed and `index`, never on which samples were made before or on
// which thread, so that runs can be split, resumed and repeated byte for byte.
class SampleSource {
 public:
  virtual ~SampleSource() = default;
  virtual Sample make(std::uint64_t index) = 0;
};

// Creates one source per worker thread (a renderer holds a GL context, which belongs
// to one thread). Called from the thread that will use the source.
using SourceFactory = std::function<std::unique_ptr<SampleSource>()>;

}  // namespace lfsim::sim::dataset
