// Photo composites of the identifier (see photo_corpus.hpp).
#include "lfsim/sim/dataset/photo_corpus.hpp"

#include "lfsim/sim/render/renderer.hpp"
#include "lfsim/vision/photo_files.hpp"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

namespace lfsim::sim::dataset {

namespace {

// splitmix64: a small, fully specified generator, so the corpus is the same with any
// standard library.
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next() {
    std::uint64_t z = (s_ += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double log_uniform(double lo, double hi) { return std::exp(uniform(std::log(lo), std::log(hi))); }
  int integer(int lo, int hi) { return lo + static_cast<int>(uniform() * (hi - lo + 1)); }  // [lo, hi]
  bool chance(double p) { return uniform() < p; }
  double normal() {  // Box-Muller
    const double a = uniform(), b = uniform();
    return std::sqrt(-2.0 * std::log(1.0 - a)) * std::cos(2.0 * std::numbers::pi * b);
  }

 private:
  std::uint64_t s_;
};

using Colour = cv::Vec3f;  // B, G, R in 8-bit levels

// Printed colours as a camera sees them under white light: a printer's red is an
// orange-leaning, not fully saturated red, its green a darker, bluish green.
Colour printed_red(Rng& rng) {
  return {static_cast<float>(rng.uniform(30, 75)), static_cast<float>(rng.uniform(25, 60)),
          static_cast<float>(rng.uniform(170, 225))};
}
Colour printed_green(Rng& rng) {
  return {static_cast<float>(rng.uniform(50, 110)), static_cast<float>(rng.uniform(120, 170)),
          static_cast<float>(rng.uniform(15, 60))};
}

// Quadrant contents of a drawn checker: 0 green, 1 red, 2 frame colour, 3 background.
using Layout = std::array<int, 4>;  // top-left, top-right, bottom-left, bottom-right
constexpr Layout kIdentifier{0, 1, 1, 0};

struct Plate {
  cv::Matx33d H;           // plate (blocks) -> image (px)
  double aspect = 1;       // block height / width
  double frame = 0;        // frame width in block widths
  Colour red, green, frame_colour;
  bool has_frame = false;
  double shade = 0;        // relative brightness change across the plate (lighting)
  Layout layout = kIdentifier;
};

cv::Point2d apply(const cv::Matx33d& H, double x, double y) {
  const double w = H(2, 0) * x + H(2, 1) * y + H(2, 2);
  return {(H(0, 0) * x + H(0, 1) * y + H(0, 2)) / w, (H(1, 0) * x + H(1, 1) * y + H(1, 2)) / w};
}

// Draws the plate onto `img` (CV_32FC3) with 4 x 4 samples per pixel; samples outside the
// plate keep the photograph.
void draw_plate(cv::Mat& img, const Plate& p) {
  const double xo = 1 + (p.has_frame ? p.frame : 0), yo = p.aspect + (p.has_frame ? p.frame : 0);
  double umin = 1e9, umax = -1e9, vmin = 1e9, vmax = -1e9;
  for (const double x : {-xo, xo})
    for (const double y : {-yo, yo}) {
      const cv::Point2d q = apply(p.H, x, y);
      umin = std::min(umin, q.x), umax = std::max(umax, q.x);
      vmin = std::min(vmin, q.y), vmax = std::max(vmax, q.y);
    }
  const int u0 = std::max(0, static_cast<int>(std::floor(umin)) - 1);
  const int u1 = std::min(img.cols - 1, static_cast<int>(std::ceil(umax)) + 1);
  const int v0 = std::max(0, static_cast<int>(std::floor(vmin)) - 1);
  const int v1 = std::min(img.rows - 1, static_cast<int>(std::ceil(vmax)) + 1);
  const cv::Matx33d Hi = p.H.inv();
  constexpr int kS = 4;
  for (int v = v0; v <= v1; ++v)
    for (int u = u0; u <= u1; ++u) {
      Colour& out = img.at<Colour>(v, u);
      Colour acc(0, 0, 0);
      for (int sy = 0; sy < kS; ++sy)
        for (int sx = 0; sx < kS; ++sx) {
          const cv::Point2d q = apply(Hi, u - 0.5 + (sx + 0.5) / kS, v - 0.5 + (sy + 0.5) / kS);
          Colour c = out;
          if (std::abs(q.x) < xo && std::abs(q.y) < yo) {
            int content = 2;
            if (std::abs(q.x) < 1 && std::abs(q.y) < p.aspect)
              content = p.layout[static_cast<std::size_t>((q.y > 0 ? 2 : 0) + (q.x > 0 ? 1 : 0))];
            const float light = static_cast<float>(1 + p.shade * 0.5 * q.x / xo);
            if (content == 0) c = p.green * light;
            else if (content == 1) c = p.red * light;
            else if (content == 2 && p.has_frame) c = p.frame_colour * light;
          }
          acc += c;
        }
      out = acc * (1.f / (kS * kS));
    }
}

// Plate pose seen from a follower camera (focal length f px, principal point at the image
// centre): yaw about the vertical axis, pitch about the horizontal one, a small roll, at the
// distance where a block is `block_px` wide at the plate centre, placed so that its centre
// projects to (cu, cv). H = K [s r1, s r2, t] maps plate blocks to pixels.
cv::Matx33d plate_homography_at(double f, double yaw, double pitch, double roll, double block_px, double cu,
                               double cv_, int width, int height) {
  const cv::Matx33d Ry(std::cos(yaw), 0, std::sin(yaw), 0, 1, 0, -std::sin(yaw), 0, std::cos(yaw));
  const cv::Matx33d Rx(1, 0, 0, 0, std::cos(pitch), -std::sin(pitch), 0, std::sin(pitch), std::cos(pitch));
  const cv::Matx33d Rz(std::cos(roll), -std::sin(roll), 0, std::sin(roll), std::cos(roll), 0, 0, 0, 1);
  const cv::Matx33d R = Ry * Rx * Rz;
  // Distance: a block of world width 1 at depth Z spans about f / Z px.
  const double Z = f / block_px;
  const double cx = 0.5 * (width - 1), cy = 0.5 * (height - 1);
  const cv::Vec3d t((cu - cx) * Z / f, (cv_ - cy) * Z / f, Z);
  const cv::Matx33d K(f, 0, cx, 0, f, cy, 0, 0, 1);
  // Plate coordinates are in block widths on both axes (y spans [-aspect, aspect]).
  const cv::Matx33d M(R(0, 0), R(0, 1), t[0], R(1, 0), R(1, 1), t[1], R(2, 0), R(2, 1), t[2]);
  return K * M;
}

cv::Matx33d plate_homography(Rng& rng, int width, int height, double block_px, double extent_blocks) {
  const double f = rng.uniform(420, 700);
  const double yaw = rng.uniform(-55, 55) * std::numbers::pi / 180;
  const double pitch = rng.uniform(-35, 35) * std::numbers::pi / 180;
  const double roll = rng.uniform(-12, 12) * std::numbers::pi / 180;
  const double margin = extent_blocks * block_px * 1.6 + 4;
  const double cu = rng.uniform(margin, std::max(margin + 1, width - margin));
  const double cv_ = rng.uniform(margin, std::max(margin + 1, height - margin));
  return plate_homography_at(f, yaw, pitch, roll, block_px, cu, cv_, width, height);
}

// Smallest side of the four blocks in the image, px.
double smallest_block_side(const cv::Matx33d& H, double aspect) {
  double m = 1e9;
  for (const double x0 : {-1.0, 0.0})
    for (const double y0 : {-aspect, 0.0}) {
      const std::array<cv::Point2d, 4> q{apply(H, x0, y0), apply(H, x0 + 1, y0), apply(H, x0 + 1, y0 + aspect),
                                         apply(H, x0, y0 + aspect)};
      for (std::size_t i = 0; i < 4; ++i) m = std::min(m, cv::norm(q[i] - q[(i + 1) % 4]));
    }
  return m;
}

cv::Mat random_crop(Rng& rng, const cv::Mat& photo, int width, int height) {
  const double aspect = static_cast<double>(width) / height;
  const double max_w = std::min<double>(photo.cols, photo.rows * aspect);
  const double w = max_w * rng.uniform(0.45, 1.0), h = w / aspect;
  const int x = static_cast<int>(rng.uniform(0, photo.cols - w)), y = static_cast<int>(rng.uniform(0, photo.rows - h));
  cv::Mat out;
  const cv::Rect r(x, y, static_cast<int>(w), static_cast<int>(h));
  cv::resize(photo(r & cv::Rect(0, 0, photo.cols, photo.rows)), out, cv::Size(width, height), 0, 0,
             w > width ? cv::INTER_AREA : cv::INTER_LINEAR);
  if (rng.chance(0.5)) cv::flip(out, out, 1);
  return out;
}

// Red and green objects for identifier-free images: discs and rotated rectangles, touching
// red|green pairs, three-block L shapes and colour-swapped checkers (which are not the
// identifier), red/green stripes.
void paint_objects(Rng& rng, cv::Mat& img) {
  const int n = rng.integer(1, 6);
  for (int o = 0; o < n; ++o) {
    const double kind = rng.uniform();
    const Colour red = printed_red(rng), green = printed_green(rng);
    const double cu = rng.uniform(20, img.cols - 20), cv_ = rng.uniform(20, img.rows - 20);
    const double size = rng.log_uniform(6, 60);
    if (kind < 0.3) {
      const cv::Scalar c = rng.chance(0.5) ? cv::Scalar(red[0], red[1], red[2]) : cv::Scalar(green[0], green[1], green[2]);
      if (rng.chance(0.5))
        cv::circle(img, cv::Point(static_cast<int>(cu), static_cast<int>(cv_)), static_cast<int>(size), c, cv::FILLED,
                   cv::LINE_AA);
      else {
        const cv::RotatedRect rr(cv::Point2f(static_cast<float>(cu), static_cast<float>(cv_)),
                                 cv::Size2f(static_cast<float>(size), static_cast<float>(size * rng.uniform(0.3, 2))),
                                 static_cast<float>(rng.uniform(0, 180)));
        std::array<cv::Point2f, 4> pf;
        rr.points(pf.data());
        std::array<cv::Point, 4> pi;
        for (std::size_t i = 0; i < 4; ++i) pi[i] = pf[i];
        cv::fillConvexPoly(img, pi.data(), 4, c, cv::LINE_AA);
      }
    } else if (kind < 0.8) {
      // Checker-like plates that are not the identifier.
      Plate p;
      p.aspect = rng.uniform(0.6, 1.4);
      p.red = red;
      p.green = green;
      p.frame = rng.uniform(0.1, 0.5);
      p.frame_colour = rng.chance(0.5) ? Colour(235, 235, 235) : Colour(35, 35, 35);
      const int which = rng.integer(0, 4);
      if (which == 0) p.layout = {1, 0, 0, 1};        // colours swapped
      else if (which == 1) p.layout = {0, 1, 2, 2};   // red|green pair over frame
      else if (which == 2) p.layout = {0, 1, 1, 2};   // an L of three blocks
      else if (which == 3) p.layout = {0, 0, 1, 1};   // green over red
      else p.layout = {1, 0, 2, 2};                   // green|red pair
      // A missing block shows the plate's neutral frame colour, not the photograph: a
      // green leaf behind an L of three blocks would complete an identifier.
      p.has_frame = which != 0 || rng.chance(0.5);
      p.H = plate_homography(rng, img.cols, img.rows, std::min(size, 35.0), 1.5 + p.aspect);
      draw_plate(img, p);
    } else {
      // Stripes: alternating red and green bars.
      const int bars = rng.integer(3, 8);
      const double bw = rng.uniform(4, 14);
      const double a = rng.uniform(0, std::numbers::pi);
      const cv::Point2d dir(std::cos(a), std::sin(a)), nrm(-std::sin(a), std::cos(a));
      for (int b = 0; b < bars; ++b) {
        const Colour c = (b % 2) ? red : green;
        const cv::Point2d at(cu + (b - bars / 2.0) * bw * nrm.x, cv_ + (b - bars / 2.0) * bw * nrm.y);
        std::array<cv::Point, 4> pts{cv::Point(at - dir * size), cv::Point(at + dir * size),
                                     cv::Point(at + dir * size + nrm * bw), cv::Point(at - dir * size + nrm * bw)};
        cv::fillConvexPoly(img, pts.data(), 4, cv::Scalar(c[0], c[1], c[2]), cv::LINE_AA);
      }
    }
  }
}

// sRGB-like transfer (gamma 2.2) as tables: exposure and white-balance gains act on linear
// light.
struct Gamma {
  std::array<float, 256> to_lin{};
  std::array<float, 4097> to_srgb{};
  Gamma() {
    for (int i = 0; i < 256; ++i) to_lin[static_cast<std::size_t>(i)] = static_cast<float>(std::pow(i / 255.0, 2.2));
    for (int i = 0; i <= 4096; ++i)
      to_srgb[static_cast<std::size_t>(i)] = static_cast<float>(255.0 * std::pow(i / 4096.0, 1 / 2.2));
  }
  float lin(float level) const {
    const float x = std::clamp(level, 0.f, 255.f);
    const int i = std::min(254, static_cast<int>(x));
    const float f = x - static_cast<float>(i);
    return to_lin[static_cast<std::size_t>(i)] * (1 - f) + to_lin[static_cast<std::size_t>(i + 1)] * f;
  }
  float srgb(float lin) const {
    const float x = std::clamp(lin, 0.f, 1.f) * 4096.f;
    const int i = std::min(4095, static_cast<int>(x));
    const float f = x - static_cast<float>(i);
    return to_srgb[static_cast<std::size_t>(i)] * (1 - f) + to_srgb[static_cast<std::size_t>(i + 1)] * f;
  }
};

// A random photograph (its name into `name`), cropped at random to w x h, as floats.
cv::Mat background(Rng& rng, const std::vector<cv::Mat>& photos, const std::vector<std::string>& names, int w, int h,
                   std::string& name) {
  const std::size_t pi = static_cast<std::size_t>(rng.next() % photos.size());
  name = names[pi];
  cv::Mat img;
  random_crop(rng, photos[pi], w, h).convertTo(img, CV_32FC3);
  return img;
}

// The frame's grey level for its colour class (BGR 8-bit scale).
Colour frame_colour(Rng& rng, FrameColour f) {
  const float fc = f == FrameColour::white  ? static_cast<float>(rng.uniform(215, 250))
                   : f == FrameColour::black ? static_cast<float>(rng.uniform(15, 50))
                                             : static_cast<float>(rng.uniform(100, 160));
  return Colour(fc, fc, fc);
}

}  // namespace

const char* to_string(FrameColour f) {
  switch (f) {
    case FrameColour::white: return "white";
    case FrameColour::black: return "black";
    case FrameColour::grey: return "grey";
    case FrameColour::none: return "none";
  }
  return "?";
}

std::vector<std::string> default_photo_dirs() { return vision::default_photo_dirs(); }

PhotoCorpus::PhotoCorpus(const std::vector<std::string>& dirs, const PhotoCorpusConfig& cfg) : cfg_(cfg) {
  const std::vector<std::string> files = vision::list_photo_files(dirs);
  // About 1000 px on the short side: enough for crops of 45-100 % rescaled to 640 x 480;
  // for outputs of 240 rows or fewer half of it, decoded at a quarter of the size (faster).
  const bool small = cfg.height <= 240;
  const double short_side = small ? 500.0 : 1000.0;
  for (const std::string& f : files) {
    cv::Mat m = cv::imread(f, small ? cv::IMREAD_REDUCED_COLOR_4 : cv::IMREAD_REDUCED_COLOR_2);
    if (m.empty()) continue;
    const double s = short_side / std::min(m.cols, m.rows);
    if (s < 1) cv::resize(m, m, cv::Size(), s, s, cv::INTER_AREA);
    photos_.push_back(m);
    names_.push_back(f);
  }
  if (photos_.empty()) {
    std::string msg = "no photographs found under";
    for (const std::string& d : dirs) msg.append(" ").append(d);
    throw std::runtime_error(msg.append(" (install mate-backgrounds and ukui-wallpapers: setup.sh)"));
  }
}

PhotoSample PhotoCorpus::make(std::uint64_t seed, std::uint64_t index) const {
  Rng rng(seed * 0x100000001b3ull ^ (index + 1) * 0x9e3779b97f4a7c15ull);
  PhotoSample s;
  cv::Mat img = background(rng, photos_, names_, cfg_.width, cfg_.height, s.background);

  s.has_identifier = rng.chance(cfg_.identifier_fraction);
  if (s.has_identifier) {
    Plate p;
    p.aspect = rng.uniform(0.6, 1.5);
    p.red = printed_red(rng);
    p.green = printed_green(rng);
    p.shade = rng.uniform(-0.3, 0.3);
    s.frame = static_cast<FrameColour>(rng.integer(0, 3));
    p.has_frame = s.frame != FrameColour::none;
    p.frame = rng.uniform(0.15, 0.6);
    p.frame_colour = frame_colour(rng, s.frame);
    const double block = rng.log_uniform(cfg_.block_min_px, cfg_.block_max_px);
    p.H = plate_homography(rng, cfg_.width, cfg_.height, block, 1.0 + p.frame + p.aspect);
    draw_plate(img, p);
    const cv::Point2d c = apply(p.H, 0, 0);
    s.u = c.x;
    s.v = c.y;
    s.block_px = smallest_block_side(p.H, p.aspect);
  } else if (rng.chance(cfg_.painted_fraction)) {
    s.painted = true;
    paint_objects(rng, img);
  }

  // Camera: exposure and white-balance gains on linear light, blur, sensor noise, JPEG.
  s.brightness = rng.log_uniform(cfg_.brightness_min, cfg_.brightness_max);
  s.green_gain = rng.uniform(0.85, cfg_.max_green_gain);
  const double gr = rng.uniform(0.8, 1.2), gb = rng.uniform(0.8, 1.2);
  s.cast = std::max({std::abs(s.green_gain - 1), std::abs(gr - 1), std::abs(gb - 1)});
  static const Gamma gamma;
  const std::array<float, 3> gain{static_cast<float>(gb * s.brightness), static_cast<float>(s.green_gain * s.brightness),
                                  static_cast<float>(gr * s.brightness)};
  for (int y = 0; y < img.rows; ++y) {
    Colour* row = img.ptr<Colour>(y);
    for (int x = 0; x < img.cols; ++x)
      for (int c = 0; c < 3; ++c) row[x][c] = gamma.srgb(gamma.lin(row[x][c]) * gain[static_cast<std::size_t>(c)]);
  }
  s.blur_px = rng.chance(cfg_.heavy_blur_fraction) ? rng.uniform(cfg_.max_blur_px, 1.2)
                                                   : rng.uniform(0, cfg_.max_blur_px);
  if (s.blur_px > 0.05) cv::GaussianBlur(img, img, cv::Size(0, 0), s.blur_px);
  const double noise = rng.uniform(0.5, 3.0);  // levels
  for (int y = 0; y < img.rows; ++y) {
    Colour* row = img.ptr<Colour>(y);
    for (int x = 0; x < img.cols; ++x)
      for (int c = 0; c < 3; ++c) row[x][c] += static_cast<float>(noise * rng.normal());
  }
  cv::Mat bytes8;
  img.convertTo(bytes8, CV_8UC3);
  s.jpeg_quality = rng.integer(cfg_.jpeg_min, cfg_.jpeg_max);
  std::vector<std::uint8_t> jpeg;
  cv::imencode(".jpg", bytes8, jpeg, {cv::IMWRITE_JPEG_QUALITY, s.jpeg_quality});
  s.bgr8 = cv::imdecode(jpeg, cv::IMREAD_COLOR);
  return s;
}

PhotoSample PhotoCorpus::make(std::uint64_t seed, std::uint64_t index, const PhotoConditions& c) const {
  // A stream apart from make(seed, index)'s: the fixed images never repeat a random one.
  Rng rng((seed * 0x100000001b3ull ^ (index + 1) * 0x9e3779b97f4a7c15ull) + 0xc0ffee5eedull);
  PhotoSample s;
  cv::Mat img = background(rng, photos_, names_, cfg_.width, cfg_.height, s.background);

  s.has_identifier = c.identifier;
  if (c.identifier) {
    Plate p;
    p.aspect = c.aspect;
    if (c.print_inks) {
      p.red = printed_red(rng);
      p.green = printed_green(rng);
    } else {
      // The renderer's albedos under a light that puts a white frame at about 215-250.
      const IdentifierInks inks = identifier_inks("primary");
      const double light = rng.uniform(0.8, 1.1);
      const auto level = [&](const Eigen::Vector3d& a) {
        const auto l = [&](double x) { return static_cast<float>(255.0 * std::pow(x * light, 1 / 2.2)); };
        return Colour(l(a.z()), l(a.y()), l(a.x()));
      };
      p.red = level(inks.red);
      p.green = level(inks.green);
    }
    p.shade = rng.uniform(-0.3, 0.3);
    s.frame = c.frame;
    p.has_frame = c.frame != FrameColour::none;
    p.frame = rng.uniform(0.15, 0.6);
    p.frame_colour = frame_colour(rng, c.frame);
    const double deg = std::numbers::pi / 180;
    const double pitch = rng.uniform(-10, 10) * deg, roll = rng.uniform(-3, 3) * deg;
    const double margin = (1.0 + p.frame + p.aspect) * c.block_px * 1.6 + 4;
    const double cu = rng.uniform(margin, std::max(margin + 1, cfg_.width - margin));
    const double cv_ = rng.uniform(margin, std::max(margin + 1, cfg_.height - margin));
    p.H = plate_homography_at(c.focal_px, c.yaw_deg * deg, pitch, roll, c.block_px, cu, cv_, cfg_.width, cfg_.height);
    draw_plate(img, p);
    const cv::Point2d centre = apply(p.H, 0, 0);
    s.u = centre.x;
    s.v = centre.y;
    s.block_px = smallest_block_side(p.H, p.aspect);
  } else {
    s.painted = true;
    paint_objects(rng, img);
  }

  // Camera, on linear light: exposure and gains, lens and motion blur, read noise, then the
  // tone curve, 8 bits and JPEG: the order of the CMOS model's stages.
  s.brightness = c.brightness;
  s.green_gain = c.green_gain;
  const std::array<double, 3> g{c.rgb_gains[2], c.rgb_gains[1] * c.green_gain, c.rgb_gains[0]};  // B, G, R
  s.cast = std::max({std::abs(g[0] - 1), std::abs(g[1] - 1), std::abs(g[2] - 1)});
  static const Gamma gamma;
  for (int y = 0; y < img.rows; ++y) {
    Colour* row = img.ptr<Colour>(y);
    for (int x = 0; x < img.cols; ++x)
      for (int k = 0; k < 3; ++k)
        row[x][k] = gamma.lin(row[x][k]) * static_cast<float>(g[static_cast<std::size_t>(k)] * c.brightness);
  }
  s.blur_px = rng.uniform(0, cfg_.max_blur_px);
  if (s.blur_px > 0.05) cv::GaussianBlur(img, img, cv::Size(0, 0), s.blur_px);
  if (c.motion_blur_px > 0) {
    // A box of width L px centred on each pixel, its end taps weighted by their overlap.
    const double L = c.motion_blur_px;
    const int half = static_cast<int>(std::ceil(0.5 * L - 0.5));
    cv::Mat kernel(1, 2 * half + 1, CV_32F);
    for (int i = -half; i <= half; ++i)
      kernel.at<float>(0, i + half) = static_cast<float>(
          std::max(0.0, std::min(i + 0.5, 0.5 * L) - std::max(i - 0.5, -0.5 * L)) / std::max(L, 1.0));
    kernel /= cv::sum(kernel)[0];
    cv::filter2D(img, img, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
  }
  for (int y = 0; y < img.rows; ++y) {
    Colour* row = img.ptr<Colour>(y);
    for (int x = 0; x < img.cols; ++x)
      for (int k = 0; k < 3; ++k) {
        const float noisy = row[x][k] + (c.read_noise > 0 ? static_cast<float>(c.read_noise * rng.normal()) : 0.f);
        row[x][k] = gamma.srgb(noisy);
      }
  }
  cv::Mat bytes8;
  img.convertTo(bytes8, CV_8UC3);
  s.jpeg_quality = c.jpeg_quality;
  if (c.jpeg_quality >= 100) {
    s.bgr8 = bytes8;
  } else {
    std::vector<std::uint8_t> jpeg;
    cv::imencode(".jpg", bytes8, jpeg, {cv::IMWRITE_JPEG_QUALITY, c.jpeg_quality});
    s.bgr8 = cv::imdecode(jpeg, cv::IMREAD_COLOR);
  }
  return s;
}

}  // namespace lfsim::sim::dataset
