// `lfsim dataset-check DIR` on a dataset with one file mutated. The datasets of
// tests/fuzz/dataset (`lfsim dataset --count 2`, one per format, and two of tags: coco of
// an AprilTag, yolo of an ArUco marker) are copied into a scratch
// folder of this process; the input's first byte picks one of their files, the rest of the
// input replaces that file's contents for one check, after which the original returns.
// The checker reports problems as lines of its own; only a directory it cannot recognise
// throws.
#include "lfsim/sim/dataset/check.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

struct Member {
  fs::path dataset;   // the scratch copy of one format's dataset
  fs::path file;      // one of its files
  std::string bytes;  // the file's original contents
};

fs::path g_scratch;
std::vector<Member> g_members;

void write(const fs::path& path, const char* data, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(data, static_cast<std::streamsize>(size));
  if (!out) std::abort();
}

void remove_scratch() {
  std::error_code ec;
  fs::remove_all(g_scratch, ec);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  g_scratch = fs::temp_directory_path() / ("lfsim-fuzz-dataset-" + std::to_string(::getpid()));
  fs::remove_all(g_scratch);
  fs::copy(LFSIM_FUZZ_DATASETS_DIR, g_scratch, fs::copy_options::recursive);
  std::atexit(remove_scratch);
  for (const char* format : {"coco", "folder", "webdataset", "yolo", "coco-apriltag", "yolo-aruco"}) {
    const fs::path root = g_scratch / format;
    std::vector<fs::path> files;
    for (const auto& e : fs::recursive_directory_iterator(root))
      if (e.is_regular_file()) files.push_back(e.path());
    std::sort(files.begin(), files.end());
    for (const fs::path& f : files) {
      std::ifstream in(f, std::ios::binary);
      g_members.push_back({root, f, std::string(std::istreambuf_iterator<char>(in), {})});
    }
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const Member& m = g_members[data[0] % g_members.size()];
  write(m.file, reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    const lfsim::sim::dataset::CheckReport report = lfsim::sim::dataset::check_dataset(m.dataset);
    // The CLI prints each problem as one line of its own.
    for (const std::string& p : report.problems)
      if (p.empty() || p.find('\n') != std::string::npos) __builtin_trap();
  } catch (const std::invalid_argument&) {
  }
  write(m.file, m.bytes.data(), m.bytes.size());
  return 0;
}
