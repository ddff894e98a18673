// StressOptions: the quick and full grids, their limits, and grid files (docs/stress.md).
#include "lfsim/harness/stress.hpp"
#include "lfsim/core/format.hpp"
#include "lfsim/io/input_file.hpp"
#include "lfsim/vision/detector.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace lfsim::harness {
namespace {

// One option's allowed range; `lo_open` excludes lo itself.
struct Limits {
  const char* key;
  double lo;
  bool lo_open;
  double hi;
  bool whole = false;  // whole numbers only
};

constexpr Limits kCasts{"casts", 0.0, true, 100.0};
constexpr Limits kIlluminations{"illuminations", 0.0, true, 100.0};
constexpr Limits kTemperatures{"temperatures", 1667.0, false, 25000.0};
constexpr Limits kNoises{"noises", 0.0, false, 10000.0};
constexpr Limits kBlurs{"blurs", 0.0, false, 200.0};
constexpr Limits kJpegs{"jpegs", 1.0, false, 100.0, true};
constexpr Limits kDistances{"distances", 0.0, true, 20.0};
constexpr Limits kAngles{"angles", 0.0, false, 89.0};
// 0 is the options' "not given" (the default); a grid file that gives a count gives >= 1.
constexpr Limits kSamples{"samples", 0.0, false, 10000.0, true};
constexpr Limits kNegatives{"negatives", 0.0, false, 10000.0, true};
constexpr Limits kPhotoSamples{"photo_samples", 0.0, false, 10000.0, true};
constexpr Limits kAspect{"appearances", 0.25, false, 4.0};
constexpr Limits kSamplesGiven{"samples", 1.0, false, 10000.0, true};
constexpr Limits kNegativesGiven{"negatives", 1.0, false, 10000.0, true};
constexpr Limits kCorrectPx{"correct_px", 0.0, true, 100.0};
constexpr Limits kEnvelopeRate{"envelope_rate", 0.0, true, 1.0};

std::string range_of(const Limits& l) {
  return std::string(l.lo_open ? "(" : "[") + format_double(l.lo) + ", " + format_double(l.hi) + "]" + (l.whole ? " (whole numbers)" : "");
}

// "" when `x` is allowed, else why not.
std::string problem(const Limits& l, double x) {
  const bool ok = std::isfinite(x) && (l.lo_open ? x > l.lo : x >= l.lo) && x <= l.hi && (!l.whole || x == std::floor(x));
  return ok ? "" : std::string(l.key) + ": " + format_double(x) + " is outside the allowed range " + range_of(l);
}

void check(const Limits& l, double x) {
  if (const std::string p = problem(l, x); !p.empty()) throw std::invalid_argument("stress option " + p);
}

void check_axis(const Limits& l, const std::vector<double>& axis) {
  for (double x : axis) check(l, x);
}

constexpr const char* kBackgrounds[] = {"enclosure", "photo-walls", "photo-floor", "photo", "composite"};

void check_background(const std::string& name) {
  for (const char* b : kBackgrounds)
    if (name == b) return;
  throw std::invalid_argument("stress option backgrounds: '" + name +
                              "' is not one of enclosure, photo-walls, photo-floor, photo, composite");
}

}  // namespace

StressGrid StressGrid::quick() {
  StressGrid g;
  g.casts = {0.7, 1.0, 1.6, 2.5};
  g.illuminations = {0.05, 0.2, 1.0, 3.0, 8.0};
  g.temperatures = {2700, 4000, 8000};
  g.noises = {30, 100};
  g.blurs = {0, 4, 12};
  g.jpegs = {100, 50, 20};
  g.distances = {0.4, 1.0, 2.0, 3.0};
  g.angles = {0, 30, 60};
  g.appearances = {"white-primary", "black-print", "none-print", "grey-print-glossy", "white-print-a0.6",
                   "white-print-a1.6"};
  g.backgrounds = {"enclosure", "photo"};
  return g;
}

StressGrid StressGrid::full() {
  StressGrid g;
  g.casts = {0.5, 0.7, 0.85, 1.0, 1.25, 1.6, 2.0, 2.5, 3.2};
  g.illuminations = {0.05, 0.1, 0.2, 0.35, 0.5, 1.0, 1.5, 2.0, 3.0, 5.0, 8.0};
  g.temperatures = {2200, 2700, 3200, 4000, 4700, 6500, 8000, 10000, 14000};
  g.noises = {10, 20, 40, 80, 160};
  g.blurs = {0, 2, 4, 8, 12, 20};
  g.jpegs = {100, 90, 75, 50, 30, 15};
  g.distances = {0.35, 0.5, 0.75, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0};
  g.angles = {0, 15, 30, 45, 60, 70};
  g.appearances = {"white-primary", "white-print", "black-primary", "black-print", "grey-primary", "grey-print",
                   "none-primary", "none-print", "white-primary-glossy", "grey-print-glossy", "black-print-glossy",
                   "white-print-a0.6", "white-print-a1.6", "none-print-a0.6", "none-print-a1.6"};
  g.backgrounds = {"enclosure", "photo-walls", "photo-floor", "photo", "composite"};
  return g;
}

std::vector<sim::Distractor> StressOptions::default_distractors() {
  const std::array<double, 3> red{0.75, 0.06, 0.05}, green{0.06, 0.6, 0.08};
  return {{"box", {-0.7, 2.3, 0.08}, {0.16, 0.16, 0.16}, red},
          {"box", {0.75, 2.4, 0.08}, {0.16, 0.16, 0.16}, green},
          {"plate", {0.15, 2.6, 0.15}, {0.1, 0.01, 0.1}, red},
          {"plate", {0.25, 2.6, 0.15}, {0.1, 0.01, 0.1}, green}};
}

StressGrid StressOptions::resolved_grid() const {
  const StressGrid d = quick ? StressGrid::quick() : StressGrid::full();
  StressGrid g = grid;
  for (auto [axis, fallback] : {std::pair{&g.casts, &d.casts}, {&g.illuminations, &d.illuminations},
                                {&g.temperatures, &d.temperatures}, {&g.noises, &d.noises}, {&g.blurs, &d.blurs},
                                {&g.jpegs, &d.jpegs}, {&g.distances, &d.distances}, {&g.angles, &d.angles}})
    if (axis->empty()) *axis = *fallback;
  if (g.appearances.empty()) g.appearances = d.appearances;
  if (g.backgrounds.empty()) g.backgrounds = d.backgrounds;
  return g;
}

StressLook parse_stress_look(const std::string& name) {
  const auto bad = [&](const std::string& why) {
    return std::invalid_argument("stress option appearances: '" + name + "' " + why +
                                 "; a look is frame-inks[-glossy][-a<aspect>] with frame white|black|grey|none, "
                                 "inks primary|print, aspect in [0.25, 4] (e.g. none-print-a0.6)");
  };
  std::vector<std::string> parts;
  for (std::size_t at = 0;;) {
    const std::size_t dash = name.find('-', at);
    parts.push_back(name.substr(at, dash == std::string::npos ? std::string::npos : dash - at));
    if (dash == std::string::npos) break;
    at = dash + 1;
  }
  if (parts.size() < 2 || parts.size() > 4) throw bad("is not a look");
  StressLook look;
  look.frame_colour = parts[0];
  if (look.frame_colour != "white" && look.frame_colour != "black" && look.frame_colour != "grey" &&
      look.frame_colour != "none")
    throw bad("has no frame colour");
  look.inks = parts[1];
  if (look.inks != "primary" && look.inks != "print") throw bad("has no inks");
  bool glossy = false, aspect = false;
  for (std::size_t i = 2; i < parts.size(); ++i) {
    if (parts[i] == "glossy" && !glossy && !aspect) {
      glossy = true;
      look.material = "glossy";
    } else if (parts[i].size() > 1 && parts[i][0] == 'a' && !aspect) {
      aspect = true;
      std::size_t used = 0;
      double x = 0;
      try {
        x = std::stod(parts[i].substr(1), &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != parts[i].size() - 1 || !problem(kAspect, x).empty()) throw bad("has a bad aspect");
      look.block_aspect = x;
    } else {
      throw bad("has an unknown part '" + parts[i] + "'");
    }
  }
  return look;
}

std::string stress_detector_kind(const std::string& detector) {
  return detector == "apriltag" || detector == "aruco" ? detector : "checker";
}

void validate(const StressOptions& o) {
  const std::vector<std::string>& names = vision::detector_names();
  const std::string allowed = core::join(names);
  if (o.detectors.empty()) throw std::invalid_argument("stress option detectors: none given; allowed " + allowed);
  for (const std::string& d : o.detectors)
    if (std::find(names.begin(), names.end(), d) == names.end())
      throw std::invalid_argument("stress option detectors: '" + d + "' is not one of " + allowed);
  if (!o.kinds.empty()) {
    for (std::size_t i = 0; i < o.kinds.size(); ++i) {
      const std::string& k = o.kinds[i];
      if (k != "checker" && k != "apriltag" && k != "aruco")
        throw std::invalid_argument("stress option kinds: '" + k + "' is not one of checker, apriltag, aruco");
      if (std::find(o.kinds.begin(), o.kinds.begin() + static_cast<std::ptrdiff_t>(i), k) != o.kinds.begin() + static_cast<std::ptrdiff_t>(i))
        throw std::invalid_argument("stress option kinds: '" + k + "' given twice");
      if (std::none_of(o.detectors.begin(), o.detectors.end(),
                       [&](const std::string& d) { return stress_detector_kind(d) == k; }))
        throw std::invalid_argument("stress option kinds: " + k + " has no detector among detectors (" +
                                    (k == "checker" ? std::string("paper, refined, opencv_baseline") : k) + ")");
    }
    for (const std::string& d : o.detectors)
      if (std::find(o.kinds.begin(), o.kinds.end(), stress_detector_kind(d)) == o.kinds.end())
        throw std::invalid_argument("stress option detectors: '" + d + "' reads " + stress_detector_kind(d) +
                                    ", which is not among kinds");
  }
  check(kSamples, o.samples);
  check(kNegatives, o.negatives);
  if (o.photo_samples != -1) check(kPhotoSamples, o.photo_samples);
  check(kCorrectPx, o.correct_px);
  check(kEnvelopeRate, o.envelope_rate);
  const StressGrid& g = o.grid;
  check_axis(kCasts, g.casts);
  check_axis(kIlluminations, g.illuminations);
  check_axis(kTemperatures, g.temperatures);
  check_axis(kNoises, g.noises);
  check_axis(kBlurs, g.blurs);
  check_axis(kJpegs, g.jpegs);
  check_axis(kDistances, g.distances);
  check_axis(kAngles, g.angles);
  for (const std::string& look : g.appearances) parse_stress_look(look);
  for (const std::string& b : g.backgrounds) check_background(b);
  for (const sim::Distractor& d : o.distractors)
    if (d.shape != "box" && d.shape != "sphere" && d.shape != "plate")
      throw std::invalid_argument("stress option distractors: shape '" + d.shape + "' is not one of box, sphere, plate");
}

void load_stress_grid(const std::string& path, StressOptions& o) {
  // 1 MiB: a grid file is a few lines; /dev/zero or a mistaken video is refused.
  constexpr std::uint64_t kMaxGridFileBytes = 1ull << 20;
  parse_stress_grid(read_input_file(path, kMaxGridFileBytes, "grid file"), path, o);
}

void parse_stress_grid(const std::string& text, const std::string& path, StressOptions& o) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root.IsMap()) throw std::invalid_argument(path + ": a grid file is a map of option keys (docs/stress.md)");
  auto where = [&](const YAML::Node& n) { return path + ":" + std::to_string(n.Mark().line + 1) + ": "; };
  auto number = [&](const YAML::Node& n, const Limits& l) {
    double x = 0;
    try {
      x = n.as<double>();
    } catch (const YAML::Exception&) {
      throw std::invalid_argument(where(n) + l.key + ": expected a number in " + range_of(l));
    }
    if (const std::string p = problem(l, x); !p.empty()) throw std::invalid_argument(where(n) + p);
    return x;
  };
  auto axis = [&](const YAML::Node& n, const Limits& l) {
    if (!n.IsSequence() || n.size() == 0)
      throw std::invalid_argument(where(n) + l.key + ": expected a non-empty list of numbers in " + range_of(l));
    std::vector<double> v;
    for (const YAML::Node& x : n) v.push_back(number(x, l));
    return v;
  };
  const std::pair<const Limits*, std::vector<double>*> axes[] = {
      {&kCasts, &o.grid.casts},   {&kIlluminations, &o.grid.illuminations}, {&kTemperatures, &o.grid.temperatures},
      {&kNoises, &o.grid.noises}, {&kBlurs, &o.grid.blurs},                 {&kJpegs, &o.grid.jpegs},
      {&kDistances, &o.grid.distances}, {&kAngles, &o.grid.angles}};
  YAML::Node kinds_node;  // checked against the detectors once the whole file is read
  for (const auto& entry : root) {
    if (!entry.first.IsScalar())
      throw std::invalid_argument(where(entry.first) + "a key is a name (quick, samples, ...), not a list or map");
    const std::string key = entry.first.Scalar();
    const YAML::Node& value = entry.second;
    bool known = false;
    for (const auto& [limits, target] : axes)
      if (key == limits->key) *target = axis(value, *limits), known = true;
    if (known) continue;
    if (key == "appearances" || key == "backgrounds") {
      std::vector<std::string>& names = key == "appearances" ? o.grid.appearances : o.grid.backgrounds;
      const char* allowed = key == "appearances" ? "looks frame-inks[-glossy][-a<aspect>]"
                                                 : "of enclosure, photo-walls, photo-floor, photo, composite";
      if (!value.IsSequence() || value.size() == 0)
        throw std::invalid_argument(where(value) + key + ": expected a non-empty list of names " + allowed);
      names.clear();
      for (const YAML::Node& n : value) {
        if (!n.IsScalar())
          throw std::invalid_argument(where(n) + key + ": expected names " + allowed + ", not a list or map");
        try {
          if (key == "appearances")
            parse_stress_look(n.Scalar());
          else
            check_background(n.Scalar());
        } catch (const std::invalid_argument& e) {
          throw std::invalid_argument(where(n) + e.what());
        }
        names.push_back(n.Scalar());
      }
      continue;
    }
    if (key == "quick") {
      try {
        o.quick = value.as<bool>();
      } catch (const YAML::Exception&) {
        throw std::invalid_argument(where(value) + "quick: expected true or false");
      }
    } else if (key == kSamples.key) {
      o.samples = static_cast<int>(number(value, kSamplesGiven));
    } else if (key == kNegatives.key) {
      o.negatives = static_cast<int>(number(value, kNegativesGiven));
    } else if (key == kPhotoSamples.key) {
      o.photo_samples = static_cast<int>(number(value, kPhotoSamples));
    } else if (key == kCorrectPx.key) {
      o.correct_px = number(value, kCorrectPx);
    } else if (key == kEnvelopeRate.key) {
      o.envelope_rate = number(value, kEnvelopeRate);
    } else if (key == "detectors") {
      if (!value.IsSequence() || value.size() == 0)
        throw std::invalid_argument(where(value) + "detectors: expected a non-empty list of paper, refined, opencv_baseline");
      o.detectors.clear();
      for (const YAML::Node& d : value) {
        if (!d.IsScalar())
          throw std::invalid_argument(where(d) + "detectors: expected names of paper, refined, opencv_baseline, not a list or map");
        o.detectors.push_back(d.Scalar());
      }
      try {
        validate(o);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument(where(value) + e.what());
      }
    } else if (key == "kinds") {
      if (!value.IsSequence() || value.size() == 0)
        throw std::invalid_argument(where(value) + "kinds: expected a non-empty list of checker, apriltag, aruco");
      o.kinds.clear();
      for (const YAML::Node& k : value) {
        if (!k.IsScalar())
          throw std::invalid_argument(where(k) + "kinds: expected names of checker, apriltag, aruco, not a list or map");
        if (k.Scalar() != "checker" && k.Scalar() != "apriltag" && k.Scalar() != "aruco")
          throw std::invalid_argument(where(k) + "stress option kinds: '" + k.Scalar() +
                                      "' is not one of checker, apriltag, aruco");
        o.kinds.push_back(k.Scalar());
      }
      kinds_node = value;
    } else {
      throw std::invalid_argument(where(entry.first) + "unknown key '" + key +
                                  "'; allowed quick, samples, negatives, photo_samples, correct_px, envelope_rate, "
                                  "detectors, kinds, casts, illuminations, temperatures, noises, blurs, jpegs, distances, "
                                  "angles, appearances, backgrounds");
    }
  }
  if (kinds_node) {
    try {
      validate(o);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(where(kinds_node) + e.what());
    }
  }
}

}  // namespace lfsim::harness
