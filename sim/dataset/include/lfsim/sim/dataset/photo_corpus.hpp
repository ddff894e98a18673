// Photo composites of the red/green identifier: the identifier drawn onto real photographs
// under a perspective homography, then degraded the way a cheap camera degrades a frame.
//
// The renderer never draws these: backgrounds are photographs (Debian's photo wallpapers,
// packages mate-backgrounds and ukui-wallpapers), the identifier is a printed plate (2x2
// checker of rectangular blocks, printed red and green, a frame of any colour or none) seen
// from a follower camera, and the camera effects (white-balance gains, exposure, blur, sensor
// noise, JPEG 4:2:0) come after the composite. Labels are exact: the checker's centre taken
// through the same homography.
//
// Plate coordinates: x right, y down, in blocks of width 1 and height `aspect`; the centre at
// the origin; top row green | red, bottom row red | green (red where x y < 0).
// Deterministic: the same seed gives the same bytes on the same machine (own RNG stream;
// std::uniform_real_distribution is not used because its output is library-defined).
#pragma once

#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace lfsim::sim::dataset {

enum class FrameColour { white, black, grey, none };
const char* to_string(FrameColour f);

// Where the photographs come from: vision::default_photo_dirs(). PhotoCorpus takes the
// files vision::list_photo_files() finds in its folders, decoded at reduced size.
std::vector<std::string> default_photo_dirs();

struct PhotoCorpusConfig {
  int width = 640, height = 480;  // px; output image size
  double identifier_fraction = 0.75;  // 1; share of images that contain the identifier
  double painted_fraction = 0.6;      // 1; share of identifier-free images given painted red
                                      // and green objects (patches, pairs, swapped checkers)
  double block_min_px = 6, block_max_px = 40;  // px; block side at the plate centre, log-uniform
  double max_green_gain = 1.3;   // 1; white-balance gain on green, drawn in [0.85, this]
  double brightness_min = 0.4, brightness_max = 2.0;  // 1; exposure factor, log-uniform
  double max_blur_px = 0.7;      // px; Gaussian sigma, uniform in [0, this] ...
  double heavy_blur_fraction = 0.05;  // ... except this share, in [max_blur_px, 1.2]
  int jpeg_min = 75, jpeg_max = 95;   // cv::imencode quality, uniform
};

struct PhotoSample {
  cv::Mat bgr8;             // decoded JPEG, CV_8UC3
  bool has_identifier = false;
  bool painted = false;     // identifier-free image with painted red/green objects
  double u = 0, v = 0;      // px; true centre (has_identifier only)
  double block_px = 0;      // px; smallest of the four blocks' sides in the image
  FrameColour frame = FrameColour::none;
  double green_gain = 1;    // 1; white-balance gain applied to green
  double cast = 0;          // 1; largest |gain - 1| over the three channels
  double brightness = 1;    // 1; exposure factor
  double blur_px = 0;       // px; Gaussian sigma
  int jpeg_quality = 95;
  std::string background;   // path of the photograph
};

// Every condition of one composite fixed to a value (PhotoCorpus::make with conditions):
// what a stress cell sets (docs/stress.md, "Photo rate"). What is not here still varies
// from image to image: the photograph and its crop, where the plate lies in the image, its
// pitch (+-10 deg) and roll (+-3 deg), the printed inks' spread, the lighting across the
// plate, and the lens (Gaussian sigma in [0, max_blur_px]).
struct PhotoConditions {
  bool identifier = true;         // false: identifier-free, with painted red/green objects
  FrameColour frame = FrameColour::white;
  bool print_inks = true;         // process inks as a camera sees them (the corpus's printed
                                  // red and green); false: the renderer's primary albedos
  double aspect = 1.0;            // 1; block height / width (the plate coordinates' `aspect`)
  double block_px = 20;           // px; a block's width at the plate centre; typ. 6 .. 60
  double focal_px = 500;          // px; the camera's focal length (fx); typ. 400 .. 700
  double yaw_deg = 0;             // deg; plate turned about the vertical axis, [-89, 89]
  double green_gain = 1;          // 1; white-balance gain on green (the cast); typ. 0.5 .. 3
  std::array<double, 3> rgb_gains{1, 1, 1};  // 1; linear R, G, B factors (a light's colour
                                             // against the fixed white balance)
  double brightness = 1;          // 1; exposure factor on linear light; typ. 0.05 .. 8
  double read_noise = 0;          // linear full scale; Gaussian sigma before the tone curve
                                  // (read noise e- / full well e-); typ. 0.002 .. 0.03
  double motion_blur_px = 0;      // px; horizontal box blur over the exposure; typ. 0 .. 20
  int jpeg_quality = 100;         // [1, 100]; 100 = no JPEG
};

class PhotoCorpus {
 public:
  // Loads every photograph found under `dirs` (throws std::runtime_error when none loads).
  PhotoCorpus(const std::vector<std::string>& dirs, const PhotoCorpusConfig& cfg = {});
  std::size_t photos() const { return photos_.size(); }
  // Image number `index` of the corpus with this seed: independent of the other indices.
  PhotoSample make(std::uint64_t seed, std::uint64_t index) const;
  // Image number `index` with every condition of `c` (a random stream of its own; the
  // images above are unchanged by it).
  PhotoSample make(std::uint64_t seed, std::uint64_t index, const PhotoConditions& c) const;

 private:
  PhotoCorpusConfig cfg_;
  std::vector<cv::Mat> photos_;
  std::vector<std::string> names_;
};

}  // namespace lfsim::sim::dataset
