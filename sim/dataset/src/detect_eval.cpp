#include "lfsim/sim/dataset/detect_eval.hpp"

#include "lfsim/sim/dataset/check.hpp"
#include "lfsim/sim/dataset/writer.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace lfsim::sim::dataset {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kGroups[] = {">= 12 px", "8-12 px", "< 8 px"};
// The printed order of the variants; values within one sort by name.
constexpr const char* kVariants[] = {"source", "background", "frame colour", "inks", "material", "aspect",
                                     "leader colour", "camera preset", "defocus", "lateral_ca", "sharpen",
                                     "chroma_denoise", "yuv", "weaker ink"};
constexpr const char* kStages[] = {"defocus", "lateral_ca", "sharpen", "chroma_denoise", "yuv"};

std::string block_group(double b) { return b >= 12 ? kGroups[0] : b >= 8 ? kGroups[1] : kGroups[2]; }

// How far the weaker ink leans its own way in the stored image, in 8-bit levels: the
// smaller of the red blocks' mean R - G and the green blocks' mean G - R, each block read as
// the mean of the 3 x 3 pixels around its centre (the mean of its four labelled grid points;
// grid_px runs row by row as seen from behind, red top right and bottom left). A camera
// whose balance hit its clamp, or a chroma denoiser mixing a small block with surroundings
// of the other ink's colour, can leave one ink near neutral while the other stays
// saturated, which no global balance undoes. NaN for a tag (labels with `identifier.tag`:
// no inks), where the grid is not labelled, or where a block centre is not inside the image.
double weaker_ink_levels(const cv::Mat& bgr8, const json& identifier) {
  if (identifier.contains("tag")) return NAN;
  const json* grid = identifier.contains("grid_px") ? &identifier["grid_px"] : nullptr;
  if (!grid || !grid->is_array() || grid->size() != 9) return NAN;
  std::array<double, 4> rg{};  // blocks top left, top right, bottom left, bottom right
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      double u = 0, v = 0;
      for (const int n : {3 * i + j, 3 * i + j + 1, 3 * (i + 1) + j, 3 * (i + 1) + j + 1}) {
        const json& p = (*grid)[static_cast<std::size_t>(n)];
        if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) return NAN;
        u += 0.25 * p[0].get<double>();
        v += 0.25 * p[1].get<double>();
      }
      const long x = std::lround(u), y = std::lround(v);
      if (!(x >= 1 && y >= 1 && x + 1 < bgr8.cols && y + 1 < bgr8.rows)) return NAN;
      double sum = 0;
      for (long dy = -1; dy <= 1; ++dy)
        for (long dx = -1; dx <= 1; ++dx) {
          const cv::Vec3b& px = bgr8.at<cv::Vec3b>(static_cast<int>(y + dy), static_cast<int>(x + dx));
          sum += static_cast<double>(px[2]) - static_cast<double>(px[1]);
        }
      rg[static_cast<std::size_t>(2 * i + j)] = sum / 9.0;
    }
  return std::min(0.5 * (rg[1] + rg[2]), -0.5 * (rg[0] + rg[3]));
}

std::string ink_band(double levels) {
  return std::isnan(levels) ? "-" : levels < 20 ? "< 20 levels" : levels < 50 ? "20-50 levels" : ">= 50 levels";
}

// The labelled block aspect (width / height) in three buckets: tall, square-ish, wide.
std::string aspect_bucket(double a) { return a < 0.8 ? "< 0.8" : a <= 1.25 ? "0.8-1.25" : "> 1.25"; }

const json* find(const json& j, std::initializer_list<const char*> path) {
  const json* at = &j;
  for (const char* k : path) {
    if (!at->is_object() || !at->contains(k)) return nullptr;
    at = &(*at)[k];
  }
  return at;
}

std::string text_at(const json& j, std::initializer_list<const char*> path, const std::string& otherwise) {
  const json* v = find(j, path);
  return v && v->is_string() ? v->get<std::string>() : otherwise;
}

// Where the photographs are in this sample: composite (the whole background), photos on
// the walls, the floor, both, or none.
std::string background_kind(const json& labels) {
  if (labels.contains("background")) return "composite";
  const json* walls = find(labels, {"randomisation", "wall_photo"});
  const json* floor = find(labels, {"randomisation", "floor", "photo"});
  const bool w = walls && walls->is_object(), f = floor && floor->is_object();
  return w && f ? "photo walls + floor" : w ? "photo walls" : f ? "photo floor" : "none";
}

std::vector<std::pair<std::string, std::string>> variants_of(const json& labels) {
  std::vector<std::pair<std::string, std::string>> v;
  v.emplace_back("source", labels.contains("background") ? "composite" : "render");
  v.emplace_back("background", background_kind(labels));
  v.emplace_back("frame colour", text_at(labels, {"appearance", "identifier", "frame_colour"}, "-"));
  v.emplace_back("inks", text_at(labels, {"appearance", "identifier", "inks"}, "-"));
  v.emplace_back("material", text_at(labels, {"appearance", "identifier", "material"}, "-"));
  const json* aspect = find(labels, {"appearance", "identifier", "block_aspect"});
  v.emplace_back("aspect", aspect && aspect->is_number() ? aspect_bucket(aspect->get<double>()) : "-");
  v.emplace_back("leader colour", text_at(labels, {"randomisation", "leader_colour", "colour_class"}, "scene's own"));
  v.emplace_back("camera preset", text_at(labels, {"randomisation", "camera_preset"}, "-"));
  for (const char* stage : kStages) {
    const json* on = find(labels, {"randomisation", "camera_stages", stage, "on"});
    v.emplace_back(stage, on && on->is_boolean() ? (on->get<bool>() ? "on" : "off") : "off");
  }
  return v;
}

int index_of(const std::vector<std::string>& names, const char* name) {
  const auto it = std::find(names.begin(), names.end(), name);
  return it == names.end() ? -1 : static_cast<int>(it - names.begin());
}

std::string fmt(const char* f, double x) {
  char b[64];
  std::snprintf(b, sizeof b, f, x);
  return b;
}
std::string pct(double x) { return std::isnan(x) ? "-" : fmt("%.1f %%", x); }
std::string px(double x) { return std::isnan(x) ? "-" : fmt("%.3f", x); }

}  // namespace

double DetectScore::found_pct() const { return n ? 100.0 * static_cast<double>(found) / static_cast<double>(n) : 0.0; }

double DetectScore::median_px() const {
  if (errors_px.empty()) return NAN;
  std::vector<double> e = errors_px;
  const std::size_t m = e.size() / 2;
  std::nth_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(m), e.end());
  if (e.size() % 2) return e[m];
  const double hi = e[m];
  return 0.5 * (*std::max_element(e.begin(), e.begin() + static_cast<std::ptrdiff_t>(m)) + hi);
}

std::uint64_t DetectEvalReport::positives() const {
  const auto it = rows.find({"all", "all"});
  return it == rows.end() || it->second.empty() ? 0 : it->second.front().n;
}

DetectEvalReport evaluate_detectors(const std::vector<fs::path>& dirs, const DetectEvalConfig& cfg) {
  if (dirs.empty()) throw std::invalid_argument("no dataset directory given");
  if (cfg.detectors.empty()) throw std::invalid_argument("--detectors: no detector named");
  if (!(cfg.found_px > 0) || !(cfg.strict_px > 0))
    throw std::invalid_argument("--found-px: must be a positive number of pixels");
  DetectEvalReport r;
  r.detectors = cfg.detectors;
  r.found_px = cfg.found_px;
  r.strict_px = cfg.strict_px;
  std::vector<std::unique_ptr<vision::IdentifierDetector>> detectors;
  for (const std::string& name : cfg.detectors) detectors.push_back(cfg.make(name));
  const int paper = index_of(cfg.detectors, "paper"), refined = index_of(cfg.detectors, "refined");
  r.property_run = paper >= 0 && refined >= 0;
  const std::size_t nd = detectors.size();
  const auto scores = [&](const std::string& variant, const std::string& value) -> std::vector<DetectScore>& {
    auto& row = r.rows[{variant, value}];
    row.resize(nd);
    return row;
  };

  for (const fs::path& dir : dirs) {
    const SampleVisitor visit = [&](std::uint64_t index, const cv::Mat& bgr8, const json& labels, const std::string&) {
      DetectEvalSample s;
      s.id = dir.string() + ":" + sample_key(index);
      const json& id = labels["identifier"];
      s.positive = id["visible"].get<bool>() && id["centre_px"].is_array();
      s.block_px = id["block_px"].get<double>();
      s.variants = variants_of(labels);
      double cu = 0, cv_ = 0;
      if (s.positive) {
        cu = id["centre_px"][0].get<double>();
        cv_ = id["centre_px"][1].get<double>();
        s.group = block_group(s.block_px);
        s.weaker_ink_levels = weaker_ink_levels(bgr8, id);
      }
      s.variants.emplace_back("weaker ink", ink_band(s.weaker_ink_levels));
      for (auto& d : detectors) {
        const vision::Detection det = d->detect(bgr8);
        DetectAnswer a;
        a.found = det.found;
        a.u = det.u;
        a.v = det.v;
        if (s.positive && det.found) a.error_px = std::hypot(det.u - cu, det.v - cv_);
        s.answers.push_back(a);
      }
      const auto within = [&](int k, double tol) { return s.answers[k].found && s.answers[k].error_px <= tol; };
      if (s.positive) {
        std::vector<std::vector<DetectScore>*> rows{&scores("all", "all"), &scores("group", s.group)};
        for (const auto& [variant, value] : s.variants) rows.push_back(&scores(variant, value));
        for (std::size_t k = 0; k < nd; ++k)
          for (auto* row : rows) {
            DetectScore& sc = (*row)[k];
            ++sc.n;
            if (within(static_cast<int>(k), cfg.found_px)) {
              ++sc.found;
              sc.errors_px.push_back(s.answers[k].error_px);
            }
          }
        if (r.property_run && within(paper, cfg.found_px)) {
          ++r.paper_found;
          if (!within(refined, cfg.strict_px)) r.violations.push_back(s.id);
        }
      } else {
        for (const std::string& kind : {std::string("all"), background_kind(labels)}) {
          auto& [count, fp] = r.negatives[kind];
          fp.resize(nd);
          ++count;
          for (std::size_t k = 0; k < nd; ++k) fp[k] += s.answers[k].found;
        }
      }
      r.samples.push_back(std::move(s));
    };
    const CheckReport report = check_dataset(dir, visit);
    if (!report.problems.empty()) {
      std::string what = report.problems.front();
      if (report.problems.size() > 1)
        what.append(" (and ").append(std::to_string(report.problems.size() - 1)).append(
            " more problems: lfsim dataset-check lists them)");
      throw std::invalid_argument(what);
    }
    if (report.samples == 0) throw std::invalid_argument(dir.string() + ": the dataset has no samples");
  }
  return r;
}

std::vector<TargetResult> check_targets(const DetectEvalReport& r, const DetectTargets& t) {
  std::vector<TargetResult> out;
  const auto row = [&](const char* variant, const char* value) -> const std::vector<DetectScore>* {
    const auto it = r.rows.find({variant, value});
    return it == r.rows.end() ? nullptr : &it->second;
  };
  for (std::size_t k = 0; k < r.detectors.size(); ++k) {
    const auto add = [&](std::string what, double value, double bound, bool at_least, bool measured) {
      TargetResult tr{std::move(what), r.detectors[k], value, bound, at_least, measured, false};
      tr.pass = measured && (at_least ? value >= bound : value <= bound);
      out.push_back(std::move(tr));
    };
    const auto* g12 = row("group", kGroups[0]);
    const auto* g8 = row("group", kGroups[1]);
    const auto* all = row("all", "all");
    add("found >= 12 px", g12 ? (*g12)[k].found_pct() : NAN, t.found_ge12, true, g12 != nullptr);
    add("found 8-12 px", g8 ? (*g8)[k].found_pct() : NAN, t.found_8_12, true, g8 != nullptr);
    const double med = all ? (*all)[k].median_px() : NAN;
    add("median error px", med, t.median_px, false, !std::isnan(med));
    const auto neg = r.negatives.find("all");
    const bool have_neg = neg != r.negatives.end() && neg->second.first > 0;
    add("false positives", have_neg ? 100.0 * static_cast<double>(neg->second.second[k]) / static_cast<double>(neg->second.first) : NAN,
        t.fp_pct, false, have_neg);
  }
  return out;
}

std::string format_report(const DetectEvalReport& r, const DetectTargets& t) {
  std::string o;
  const std::size_t nd = r.detectors.size();
  std::uint64_t negatives = 0;
  if (const auto it = r.negatives.find("all"); it != r.negatives.end()) negatives = it->second.first;
  o += std::to_string(r.samples.size()) + " samples: " + std::to_string(r.positives()) + " with the identifier, " +
       std::to_string(negatives) + " negatives; found = within " + fmt("%g", r.found_px) +
       " px of the labelled centre, median error over the found\n\n";
  std::string head = "| variant | value | n", rule = "|---|---|---";
  for (const std::string& d : r.detectors) {
    head += " | " + d + " found | " + d + " median px";
    rule += "|---|---";
  }
  o += head + " |\n" + rule + "|\n";
  const auto print_row = [&](const std::string& variant, const std::string& value, const std::vector<DetectScore>& sc) {
    o += "| " + variant + " | " + value + " | " + std::to_string(sc.front().n);
    for (const DetectScore& s : sc) o.append(" | ").append(pct(s.found_pct())).append(" | ").append(px(s.median_px()));
    o += " |\n";
  };
  if (const auto it = r.rows.find({"all", "all"}); it != r.rows.end()) print_row("all", "all", it->second);
  for (const char* g : kGroups)
    if (const auto it = r.rows.find({"group", g}); it != r.rows.end()) print_row("block", g, it->second);
  for (const char* v : kVariants)
    for (const auto& [key, sc] : r.rows)
      if (key.first == v) print_row(key.first, key.second, sc);

  o += "\nfalse positives on the negatives (identifier not visible), per background\n\n";
  head = "| background | negatives";
  rule = "|---|---";
  for (const std::string& d : r.detectors) {
    head += " | " + d;
    rule += "|---";
  }
  o += head + " |\n" + rule + "|\n";
  const auto print_neg = [&](const std::string& kind, const std::pair<std::uint64_t, std::vector<std::uint64_t>>& n) {
    o += "| " + kind + " | " + std::to_string(n.first);
    for (std::size_t k = 0; k < nd; ++k)
      o += std::string(" | ") + std::to_string(n.second[k]) + " (" +
           pct(100.0 * static_cast<double>(n.second[k]) / static_cast<double>(n.first)) + ")";
    o += " |\n";
  };
  if (const auto it = r.negatives.find("all"); it != r.negatives.end()) print_neg("all", it->second);
  for (const auto& [kind, n] : r.negatives)
    if (kind != "all") print_neg(kind, n);

  o += std::string("\nproperty: wherever paper is within ") + fmt("%g", r.found_px) + " px, refined is within " +
       fmt("%g", r.strict_px) + " px: ";
  if (!r.property_run) {
    o += "not checked (needs paper and refined)\n";
  } else {
    o += std::to_string(r.paper_found - r.violations.size()) + " of " + std::to_string(r.paper_found) + ", " +
         std::to_string(r.violations.size()) + " violations" + (r.violations.empty() ? "" : ":") + "\n";
    for (const std::string& id : r.violations) o += "  " + id + "\n";
  }

  o += "\n| target | detector | measured | bound | result |\n|---|---|---|---|---|\n";
  for (const TargetResult& tr : check_targets(r, t)) {
    const bool is_px = tr.what.find("median") != std::string::npos;
    o += "| " + tr.what + " | " + tr.detector + " | " + (tr.measured ? (is_px ? px(tr.value) : pct(tr.value)) : "n/a") +
         " | " + (tr.at_least ? ">= " : "<= ") + (is_px ? fmt("%g px", tr.bound) : fmt("%g %%", tr.bound)) + " | " +
         (tr.measured ? (tr.pass ? "PASS" : "FAIL") : "n/a") + " |\n";
  }
  return o;
}

nlohmann::ordered_json report_json(const DetectEvalReport& r, const DetectTargets& t) {
  nlohmann::ordered_json j;
  j["detectors"] = r.detectors;
  j["found_px"] = r.found_px;
  j["strict_px"] = r.strict_px;
  j["samples"] = r.samples.size();
  j["positives"] = r.positives();
  const auto num = [](double x) { return std::isnan(x) ? nlohmann::ordered_json() : nlohmann::ordered_json(x); };
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (const auto& [key, sc] : r.rows) {
    nlohmann::ordered_json row{{"variant", key.first}, {"value", key.second}, {"n", sc.front().n}};
    for (std::size_t k = 0; k < sc.size(); ++k)
      row[r.detectors[k]] = {{"found", sc[k].found}, {"found_pct", sc[k].found_pct()}, {"median_px", num(sc[k].median_px())}};
    rows.push_back(std::move(row));
  }
  j["rows"] = std::move(rows);
  nlohmann::ordered_json neg = nlohmann::ordered_json::object();
  for (const auto& [kind, n] : r.negatives) {
    nlohmann::ordered_json e{{"n", n.first}};
    for (std::size_t k = 0; k < n.second.size(); ++k) e[r.detectors[k]] = n.second[k];
    neg[kind] = std::move(e);
  }
  j["false_positives"] = std::move(neg);
  if (r.property_run)
    j["property"] = {{"paper_found", r.paper_found}, {"violations", r.violations}};
  else
    j["property"] = nullptr;
  nlohmann::ordered_json targets = nlohmann::ordered_json::array();
  for (const TargetResult& tr : check_targets(r, t))
    targets.push_back({{"target", tr.what}, {"detector", tr.detector}, {"value", num(tr.value)}, {"bound", tr.bound},
                       {"at_least", tr.at_least}, {"result", tr.measured ? (tr.pass ? "PASS" : "FAIL") : "n/a"}});
  j["targets"] = std::move(targets);
  return j;
}

std::string report_csv(const DetectEvalReport& r) {
  std::string o = "id,positive,block_px,group";
  for (const char* v : kVariants) o.append(",").append(v);
  o += ",weaker_ink_levels";
  // `_answered`: the detector reported a centre (on a negative, a false positive);
  // `_within_found_px`: on a positive, that centre is within found_px of the label (what the
  // tables count as found); empty on negatives.
  for (const std::string& d : r.detectors)
    o += "," + d + "_answered," + d + "_u," + d + "_v," + d + "_error_px," + d + "_within_found_px";
  o += "\n";
  for (const DetectEvalSample& s : r.samples) {
    o += s.id + "," + (s.positive ? "1" : "0") + "," + fmt("%.3f", s.block_px) + "," + s.group;
    for (const char* v : kVariants) {
      std::string value;
      for (const auto& [name, val] : s.variants)
        if (name == v) value = val;
      o += "," + value;
    }
    o += "," + (std::isnan(s.weaker_ink_levels) ? std::string() : fmt("%.2f", s.weaker_ink_levels));
    for (const DetectAnswer& a : s.answers) {
      o += a.found ? std::string(",1,") + fmt("%.3f", a.u) + "," + fmt("%.3f", a.v) + "," : std::string(",0,,,");
      if (a.found && s.positive) o += fmt("%.3f", a.error_px);
      o += ",";
      if (s.positive) o += a.found && a.error_px <= r.found_px ? "1" : "0";
    }
    o += "\n";
  }
  return o;
}

}  // namespace lfsim::sim::dataset
