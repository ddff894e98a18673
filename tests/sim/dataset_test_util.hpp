// Shared helpers of the dataset tests: scratch directories, a small synthetic source,
// file comparison and running the CLI.
#pragma once

#include "lfsim/sim/dataset/synthetic.hpp"
#include "lfsim/sim/dataset/writer.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>

namespace lfsim::test {

namespace fs = std::filesystem;
namespace ds = lfsim::sim::dataset;

// A fresh directory per test, removed afterwards.
class ScratchDir {
 public:
  ScratchDir() {
    static int serial = 0;
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() / ("lfsim-test-" + std::to_string(::getpid()) + "-" + info->test_suite_name() +
                                         "-" + info->name() + "-" + std::to_string(serial++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~ScratchDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }
  fs::path operator/(const std::string& p) const { return path_ / p; }

 private:
  fs::path path_;
};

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

inline std::string read_text(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
}

// Every regular file under `dir` (relative path -> bytes), for byte-for-byte comparison.
inline std::map<std::string, std::string> tree(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = read_text(e.path());
  return files;
}

struct CliResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

inline CliResult run_cli(const std::string& args) {
  CliResult r;
  const std::string cmd = std::string(LFSIM_CLI) + " " + args + " 2>&1";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return r;
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), pipe)) > 0) r.output.append(buf.data(), n);
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

}  // namespace lfsim::test
