// A fingerprint of the detectors' answers, for changes meant to be exact (speed-ups): run
// each mode on photo composites (lfsim/sim/dataset/photo_corpus.hpp) and on image files,
// and hash every field of every answer (found, u, v, marks, score, candidates, block_px,
// roi) bit for bit. Two builds that print the same hashes answered identically on those
// images. Vision and the photo generator only: no simulator.
//
//   lfsim_eval_detect_hash [--images N] [--seed S] [--dir DIR]... [--negatives-only] [--repeat R]
//                          [--save DIR]
//
// --images N --seed S: the first N composites of seed S, with and without the identifier
// (default 300, seed 1). --dir DIR: every .jpg / .png below DIR as well, in path order (the
// committed photo-corpus subset: tests/data/photo-corpus). --negatives-only: only the
// composites without the identifier (the first 32 of seed 1 are BM_Detect/*/photo_negative).
// --repeat R: detect R times per image (for a profiler; the hash covers the first run).
// --save DIR: write the composites as DIR/NNNNNN.png (lossless) and stop, so that a profiler
// can run on them with --images 0 --dir DIR without generating them again.
// Prints per mode: images, found, the hash, and the CPU time per image.
#include "eval_args.hpp"
#include "lfsim/sim/dataset/photo_corpus.hpp"
#include "lfsim/vision/detector.hpp"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

namespace {

constexpr lfsim::eval::ToolArgs kArgs{"lfsim eval-detect-hash"};

// FNV-1a, 64 bit, over the bytes of each value.
struct Fnv {
  std::uint64_t h = 1469598103934665603ull;
  template <class T>
  void add(const T& x) {
    unsigned char b[sizeof(T)];
    std::memcpy(b, &x, sizeof(T));
    for (const unsigned char c : b) h = (h ^ c) * 1099511628211ull;
  }
};

void add(Fnv& f, const lfsim::vision::Detection& d) {
  f.add(d.found);
  f.add(d.u);
  f.add(d.v);
  f.add(d.marks);
  f.add(d.score);
  f.add(d.candidates);
  f.add(d.block_px);
  f.add(d.roi.x);
  f.add(d.roi.y);
  f.add(d.roi.width);
  f.add(d.roi.height);
}

double cpu_seconds() { return static_cast<double>(std::clock()) / CLOCKS_PER_SEC; }

}  // namespace

int main(int argc, char** argv) {
  long images = 300, seed = 1, repeat = 1;
  bool negatives_only = false;
  std::vector<std::string> dirs;
  std::string save;
  for (int a = 1; a < argc; ++a) {
    const std::string f = argv[a];
    if (f == "--help" || f == "-h") {
      std::printf("usage: lfsim_eval_detect_hash [--images N] [--seed S] [--dir DIR]... [--negatives-only] "
                  "[--repeat R] [--save DIR]\nExit 0 done, 1 no photographs installed or an image not written, 2 bad usage.\n");
      return 0;
    }
    if (f == "--negatives-only") {
      negatives_only = true;
      continue;
    }
    if (a + 1 >= argc) kArgs.error(f.substr(0, 40) + ": missing value or unknown flag");
    const char* v = argv[++a];
    if (f == "--images") images = kArgs.count(f, v, 0, 1000000);
    else if (f == "--seed") seed = kArgs.count(f, v, 0, 2147483647);
    else if (f == "--repeat") repeat = kArgs.count(f, v, 1, 100000);
    else if (f == "--dir") dirs.emplace_back(v);
    else if (f == "--save") save = v;
    else kArgs.error(f.substr(0, 40) +
                     ": unknown flag (allowed: --images, --seed, --dir, --negatives-only, --repeat, --save)");
  }

  std::vector<cv::Mat> frames;
  if (images > 0) {
    std::vector<std::string> photo_dirs = lfsim::sim::dataset::default_photo_dirs();
    try {
      const lfsim::sim::dataset::PhotoCorpus corpus(photo_dirs);
      for (std::uint64_t i = 0; static_cast<long>(frames.size()) < images; ++i) {
        lfsim::sim::dataset::PhotoSample s = corpus.make(static_cast<std::uint64_t>(seed), i);
        if (!negatives_only || !s.has_identifier) frames.push_back(std::move(s.bgr8));
      }
    } catch (const std::runtime_error& e) {
      std::fprintf(stderr, "lfsim eval-detect-hash: %s\n", e.what());
      return 1;
    }
  }
  if (!save.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(save, ec);
    if (ec) kArgs.error("--save: " + save.substr(0, 200) + ": cannot create directory (" + ec.message() + ")");
    for (std::size_t n = 0; n < frames.size(); ++n) {
      char name[32];
      std::snprintf(name, sizeof name, "/%06zu.png", n);
      if (!cv::imwrite(save + name, frames[n])) {
        std::fprintf(stderr, "lfsim eval-detect-hash: --save: %s%s: cannot write\n", save.substr(0, 200).c_str(), name);
        return 1;
      }
    }
    std::printf("%zu images written to %s\n", frames.size(), save.c_str());
    return 0;
  }
  for (const std::string& dir : dirs) {
    std::error_code ec;
    if (!std::filesystem::is_directory(dir, ec)) kArgs.error("--dir: " + dir.substr(0, 200) + ": not a directory");
    std::vector<std::filesystem::path> paths;
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
      const std::string ext = e.path().extension().string();
      if (e.is_regular_file() && (ext == ".jpg" || ext == ".png")) paths.push_back(e.path());
    }
    std::sort(paths.begin(), paths.end());
    for (const auto& p : paths) {
      cv::Mat m = cv::imread(p.string(), cv::IMREAD_COLOR);
      if (m.empty()) kArgs.error(p.string().substr(0, 200) + ": cannot decode");
      frames.push_back(std::move(m));
    }
  }

  lfsim::vision::DetectorConfig paper;
  paper.mode = lfsim::vision::DetectMode::paper;
  const lfsim::vision::DetectorConfig refined;
  const std::pair<const char*, const lfsim::vision::DetectorConfig*> modes[] = {{"paper", &paper},
                                                                              {"refined", &refined}};
  std::printf("| mode | images | found | hash | cpu us per image |\n|---|---|---|---|---|\n");
  for (const auto& [name, cfg] : modes) {
    Fnv f;
    long found = 0;
    const double t0 = cpu_seconds();
    for (const cv::Mat& m : frames) {
      const lfsim::vision::Detection d = lfsim::vision::detect_identifier(m, *cfg);
      add(f, d);
      found += d.found;
      for (long r = 1; r < repeat; ++r) (void)lfsim::vision::detect_identifier(m, *cfg);
    }
    const double us = frames.empty() ? 0.0
                                     : 1e6 * (cpu_seconds() - t0) /
                                           (static_cast<double>(frames.size()) * static_cast<double>(repeat));
    std::printf("| %s | %zu | %ld | %016llx | %.1f |\n", name, frames.size(), found,
                static_cast<unsigned long long>(f.h), us);
  }
  return 0;
}
