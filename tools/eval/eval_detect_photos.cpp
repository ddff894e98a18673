// Detector accuracy on photo composites: the identifier drawn onto real photographs under
// perspective and a cheap camera's degradations (lfsim/sim/dataset/photo_corpus.hpp), with exact
// labels. Prints, per variant and detector mode, the share found within 3 px and the median
// error of those, and the false positives on identifier-free photographs. Vision only: no
// simulator.
//
//   lfsim_eval_detect_photos [--images N] [--seed S] [--photos DIR]... [--misses DIR] [--per-image CSV]
//
// --per-image CSV writes one row per image: its conditions, the truth, and each mode's
// answer (found, u, v, error, microseconds).
// --misses DIR writes every image where paper is within 3 px and refined is not within 1 px
// (and every refined false positive) as DIR/<index>.png, for inspection.
#include "eval_args.hpp"
#include "lfsim/sim/dataset/photo_corpus.hpp"
#include "lfsim/vision/detector.hpp"

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using lfsim::sim::dataset::PhotoSample;

constexpr double kFoundTolPx = 3.0;   // a detection farther than this is not the identifier
constexpr double kStrictTolPx = 1.0;  // refined's bound where paper is within kFoundTolPx

constexpr lfsim::eval::ToolArgs kArgs{"lfsim eval-detect-photos"};

struct Outcome {
  bool found = false;
  double err = 0;  // px, when found
  double us = 0;   // detection time
  double u = 0, v = 0;  // px, the answer (when found)
  bool within(double tol) const { return found && err <= tol; }
};

struct Row {
  int n = 0, hits = 0;
  std::vector<double> errs;
  void add(const Outcome& o) {
    ++n;
    if (o.within(kFoundTolPx)) {
      ++hits;
      errs.push_back(o.err);
    }
  }
  double median() {
    if (errs.empty()) return NAN;
    std::sort(errs.begin(), errs.end());
    const std::size_t m = errs.size() / 2;
    return errs.size() % 2 ? errs[m] : 0.5 * (errs[m - 1] + errs[m]);
  }
};

std::string block_group(double b) { return b >= 12 ? ">= 12" : b >= 8 ? "8-12" : "< 8"; }
std::string cast_group(double c) { return c < 0.1 ? "< 0.1" : c < 0.2 ? "0.1-0.2" : ">= 0.2"; }
std::string blur_group(double s) { return s < 0.35 ? "< 0.35" : s <= 0.7 ? "0.35-0.7" : "> 0.7"; }
std::string jpeg_group(int q) { return q < 82 ? "75-81" : q < 89 ? "82-88" : "89-95"; }
std::string light_group(double b) { return b < 0.7 ? "0.4-0.7" : b <= 1.4 ? "0.7-1.4" : "1.4-2"; }

}  // namespace

int main(int argc, char** argv) {
  long images = 1000, seed = 1;
  std::vector<std::string> dirs;
  std::string misses, per_image_path;
  for (int a = 1; a < argc; ++a) {
    const std::string f = argv[a];
    if (f == "--help" || f == "-h") {
      std::printf("usage: lfsim_eval_detect_photos [--images N] [--seed S] [--photos DIR]... [--misses DIR] "
                  "[--per-image CSV]\n"
                  "Photographs: the --photos folders, else the installed ones (mate-backgrounds, ukui-wallpapers).\n"
                  "Exit 0 done, 1 no photographs installed, 2 bad usage or --photos folders without photographs.\n");
      return 0;
    }
    if (a + 1 >= argc) kArgs.error(f.substr(0, 40) + ": unknown flag or missing value");
    const char* v = argv[++a];
    if (f == "--images") images = kArgs.count(f, v, 1, 1000000);
    else if (f == "--seed") seed = kArgs.count(f, v, 0, 2147483647);
    else if (f == "--photos") dirs.emplace_back(v);
    else if (f == "--misses") misses = v;
    else if (f == "--per-image") per_image_path = v;
    else kArgs.error(f.substr(0, 40) + ": unknown flag (allowed: --images, --seed, --photos, --misses, --per-image)");
  }
  // Folders given with --photos are input (none with a photograph is bad input, exit 2);
  // the installed ones are a resource (none installed is failed work, exit 1: docs/errors.md).
  const bool installed = dirs.empty();
  if (installed) dirs = lfsim::sim::dataset::default_photo_dirs();
  if (!misses.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(misses, ec);
    if (ec) kArgs.error("--misses: " + misses + ": cannot create directory (" + ec.message() + ")");
  }

  std::unique_ptr<lfsim::sim::dataset::PhotoCorpus> corpus;
  try {
    corpus = std::make_unique<lfsim::sim::dataset::PhotoCorpus>(dirs);
  } catch (const std::exception& e) {
    if (!installed) kArgs.error(std::string("--photos: ") + e.what());
    std::fprintf(stderr, "lfsim eval-detect-photos: error: %s\n", e.what());
    return 1;
  }

  const std::vector<std::string> modes{"paper", "refined", "opencv_baseline"};
  std::vector<std::unique_ptr<lfsim::vision::IdentifierDetector>> dets;
  lfsim::vision::DetectorConfig dcfg;
  for (const std::string& m : modes) dets.push_back(lfsim::vision::make_detector(m, dcfg));

  std::FILE* per_image = nullptr;
  if (!per_image_path.empty()) {
    per_image = std::fopen(per_image_path.c_str(), "w");
    if (!per_image) kArgs.error("--per-image: " + per_image_path + ": cannot create");
    std::fprintf(per_image, "index,identifier,painted,block_px,frame,cast,blur_px,jpeg,brightness,u,v");
    for (const std::string& m : modes) std::fprintf(per_image, ",%s_found,%s_u,%s_v,%s_err,%s_us", m.c_str(), m.c_str(), m.c_str(), m.c_str(), m.c_str());
    std::fprintf(per_image, "\n");
  }
  // rows[variant][group][mode]
  std::map<std::string, std::map<std::string, std::map<std::string, Row>>> rows;
  std::map<std::string, int> fp, fp_painted;
  std::map<std::string, std::vector<double>> neg_us;  // per mode, one time per negative
  int negatives = 0, painted = 0, paper_ok = 0, refined_strict = 0;
  std::vector<long> violations;
  for (long i = 0; i < images; ++i) {
    const PhotoSample s = corpus->make(static_cast<std::uint64_t>(seed), static_cast<std::uint64_t>(i));
    std::map<std::string, Outcome> out;
    for (std::size_t m = 0; m < modes.size(); ++m) {
      const auto t0 = std::chrono::steady_clock::now();
      const lfsim::vision::Detection d = dets[m]->detect(s.bgr8);
      const auto t1 = std::chrono::steady_clock::now();
      Outcome o;
      o.u = d.u;
      o.v = d.v;
      o.us = std::chrono::duration<double, std::micro>(t1 - t0).count();
      o.found = d.found;
      if (d.found && s.has_identifier) o.err = std::hypot(d.u - s.u, d.v - s.v);
      out[modes[m]] = o;
    }
    if (per_image) {
      std::fprintf(per_image, "%ld,%d,%d,%.3f,%s,%.3f,%.3f,%d,%.3f,%.3f,%.3f", i, s.has_identifier, s.painted, s.block_px,
                   lfsim::sim::dataset::to_string(s.frame), s.cast, s.blur_px, s.jpeg_quality, s.brightness, s.u, s.v);
      for (const std::string& m : modes) {
        const Outcome& o = out[m];
        std::fprintf(per_image, ",%d,%.3f,%.3f,%.3f,%.0f", o.found, o.u, o.v, o.err, o.us);
      }
      std::fprintf(per_image, "\n");
    }
    bool dump = false;
    if (s.has_identifier) {
      for (const std::string& m : modes) {
        const Outcome& o = out[m];
        rows["all"]["all"][m].add(o);
        rows["block px"][block_group(s.block_px)][m].add(o);
        rows["frame"][lfsim::sim::dataset::to_string(s.frame)][m].add(o);
        rows["cast"][cast_group(s.cast)][m].add(o);
        rows["blur px"][blur_group(s.blur_px)][m].add(o);
        rows["jpeg"][jpeg_group(s.jpeg_quality)][m].add(o);
        rows["brightness"][light_group(s.brightness)][m].add(o);
      }
      if (out["paper"].within(kFoundTolPx)) {
        ++paper_ok;
        if (out["refined"].within(kStrictTolPx)) ++refined_strict;
        else {
          violations.push_back(i);
          dump = true;
        }
      }
    } else {
      ++negatives;
      painted += s.painted;
      for (const std::string& m : modes) {
        fp[m] += out[m].found;
        if (s.painted) fp_painted[m] += out[m].found;
        neg_us[m].push_back(out[m].us);
      }
      dump = out["refined"].found;
    }
    if (dump && !misses.empty()) {
      const std::string path = misses + "/" + std::to_string(i) + ".png";
      if (!cv::imwrite(path, s.bgr8)) {
        std::fprintf(stderr, "lfsim eval-detect-photos: %s: cannot write\n", path.c_str());
        return 1;
      }
    }
  }

  if (per_image && std::fclose(per_image) != 0) {
    std::fprintf(stderr, "lfsim eval-detect-photos: %s: cannot write\n", per_image_path.c_str());
    return 1;
  }
  std::printf("photo composites: %ld images, seed %ld, %zu photographs; found = within %.0f px, "
              "median over those\n\n",
              images, seed, corpus->photos(), kFoundTolPx);
  std::printf("| variant | group | n | paper found | paper median px | refined found | refined median px | opencv_baseline found | opencv_baseline median px |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  const std::vector<std::string> order{"all", "block px", "frame", "cast", "blur px", "jpeg", "brightness"};
  for (const std::string& var : order)
    for (auto& [group, by_mode] : rows[var]) {
      std::printf("| %s | %s | %d", var.c_str(), group.c_str(), by_mode["paper"].n);
      for (const std::string& m : modes) {
        Row& r = by_mode[m];
        std::printf(" | %.1f %% | %.3f", r.n ? 100.0 * r.hits / r.n : 0.0, r.median());
      }
      std::printf(" |\n");
    }
  std::printf("\nidentifier-free photographs: %d (%d with painted red/green objects)\n", negatives, painted);
  // Wall time per frame on the identifier-free photographs: the common case of a camera
  // that does not see the identifier, and refined's slowest (every pass runs).
  std::printf("| mode | false positives | of them painted | mean us | p95 us | max us |\n|---|---|---|---|---|---|\n");
  for (const std::string& m : modes) {
    std::vector<double>& t = neg_us[m];
    std::sort(t.begin(), t.end());
    double mean = 0;
    for (const double x : t) mean += x;
    mean = t.empty() ? 0.0 : mean / static_cast<double>(t.size());
    const double p95 = t.empty() ? 0.0 : t[std::min(t.size() - 1, static_cast<std::size_t>(0.95 * static_cast<double>(t.size())))];
    std::printf("| %s | %d (%.1f %%) | %d | %.0f | %.0f | %.0f |\n", m.c_str(), fp[m],
                negatives ? 100.0 * fp[m] / negatives : 0.0, fp_painted[m], mean, p95, t.empty() ? 0.0 : t.back());
  }
  std::printf("\npaper within %.0f px: %d; refined within %.0f px of those: %d", kFoundTolPx, paper_ok, kStrictTolPx,
              refined_strict);
  if (!violations.empty()) {
    std::printf("; not:");
    for (std::size_t k = 0; k < std::min<std::size_t>(violations.size(), 20); ++k) std::printf(" %ld", violations[k]);
    if (violations.size() > 20) std::printf(" ...");
  }
  std::printf("\n");
  return 0;
}
