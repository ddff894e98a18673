// Shared helpers of the dataset tests: a small synthetic source and dataset settings;
// scratch directories, file comparison and the CLI come from lfsim_test_support.
#pragma once

#include "lfsim/sim/dataset/synthetic.hpp"
#include "lfsim/sim/dataset/writer.hpp"

#include "lfsim/test/cli.hpp"
#include "lfsim/test/files.hpp"

#include <cstdint>
#include <filesystem>
#include <memory>

namespace lfsim::test {

namespace fs = std::filesystem;
namespace ds = lfsim::sim::dataset;


// Small frames keep the suite fast; the output path does not depend on the size.
inline ds::SyntheticSourceConfig small_frames() {
  ds::SyntheticSourceConfig c;
  c.width = 96;
  c.height = 72;
  return c;
}

inline ds::SourceFactory synthetic_factory(std::uint64_t seed, ds::SyntheticSourceConfig c = small_frames()) {
  return [seed, c] { return std::make_unique<ds::SyntheticSampleSource>(c, seed); };
}

inline ds::DatasetConfig config_for(const fs::path& out, ds::DatasetFormat format, std::uint64_t count) {
  ds::DatasetConfig c;
  c.out_dir = out;
  c.format = format;
  c.count = count;
  c.seed = 11;
  c.jobs = 2;
  c.samples_per_shard = 4;
  return c;
}

}  // namespace lfsim::test
