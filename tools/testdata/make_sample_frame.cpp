// lfsim_make_sample_frame DIR: writes the golden detection case DIR/sample.png and
// DIR/sample.expected ("u v tolerance_px", the truth from the generator) from
// lfsim::test::make_sample_frame. The repository's copy lives in tests/data:
//   build/tools/lfsim_make_sample_frame tests/data
// SampleImage.* (tests/vision/test_detect_sample.cpp) checks the files against the
// generator and the detector against the files.
#include "lfsim/test/synth_checker.hpp"

#include <filesystem>
#include <fstream>
#include <iostream>

namespace {

// Light noise and blur in the frame move the saddle by a few hundredths; 0.25 px leaves
// room for that and nothing more.
constexpr double kSampleTolPx = 0.25;

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: lfsim_make_sample_frame DIR\n";
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  const lfsim::test::SampleFrame f = lfsim::test::make_sample_frame();
  if (!cv::imwrite((dir / "sample.png").string(), f.image)) {
    std::cerr << "cannot write " << (dir / "sample.png").string() << '\n';
    return 1;
  }
  std::ofstream out(dir / "sample.expected");
  out.precision(6);
  out << std::fixed << f.centre.x << ' ' << f.centre.y << ' ' << kSampleTolPx << '\n';
  if (!out) {
    std::cerr << "cannot write " << (dir / "sample.expected").string() << '\n';
    return 1;
  }
  return 0;
}
