// Run shards of lfsim stress as files, and their merge into one run's result.
#include "lfsim/harness/stress.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace lfsim::harness {
namespace {

using nlohmann::json;

constexpr int kShardFileVersion = 1;

// JSON has no NaN: a median of no detection is written as null.
json number(double v) { return std::isnan(v) ? json(nullptr) : json(v); }
double number_of(const json& j) { return j.is_null() ? std::numeric_limits<double>::quiet_NaN() : j.get<double>(); }

json cell_json(const StressCell& c) {
  return {{"group", c.group},
          {"sweep", c.sweep},
          {"a", c.a},
          {"b", c.b},
          {"variant", c.variant},
          {"detector", c.detector},
          {"samples", c.samples},
          {"found", c.found},
          {"correct", c.correct},
          {"negatives", c.negatives},
          {"false_positives", c.false_positives},
          {"centre_error_median_px", number(c.centre_error_median_px)},
          {"photo_samples", c.photo_samples},
          {"photo_correct", c.photo_correct},
          {"photo_negatives", c.photo_negatives},
          {"photo_false_positives", c.photo_false_positives}};
}

StressCell cell_of(const json& j) {
  StressCell c;
  c.group = j.at("group").get<std::size_t>();
  c.sweep = j.at("sweep").get<std::string>();
  c.a = j.at("a").get<double>();
  c.b = j.at("b").get<double>();
  c.variant = j.at("variant").get<std::string>();
  c.detector = j.at("detector").get<std::string>();
  c.samples = j.at("samples").get<int>();
  c.found = j.at("found").get<int>();
  c.correct = j.at("correct").get<int>();
  c.negatives = j.at("negatives").get<int>();
  c.false_positives = j.at("false_positives").get<int>();
  c.centre_error_median_px = number_of(j.at("centre_error_median_px"));
  c.photo_samples = j.at("photo_samples").get<int>();
  c.photo_correct = j.at("photo_correct").get<int>();
  c.photo_negatives = j.at("photo_negatives").get<int>();
  c.photo_false_positives = j.at("photo_false_positives").get<int>();
  return c;
}

}  // namespace

json stress_shard_json(const StressResult& r, const StressOptions& o, core::Shard shard, const std::string& scene_hash,
                       double seconds) {
  json run = {{"version", kShardFileVersion},
              {"scene_hash", scene_hash},
              {"shards", shard.count},
              {"quick", o.quick},
              {"detectors", o.detectors},
              {"correct_px", o.correct_px},
              {"envelope_rate", o.envelope_rate},
              {"samples", o.resolved_samples()},
              {"negatives", o.resolved_negatives()},
              {"photo_samples", o.resolved_photo_samples()},
              {"width", r.width},
              {"height", r.height},
              {"ref_kelvin", r.ref_kelvin},
              {"groups", r.groups},
              {"casts", r.casts},
              {"illuminations", r.illuminations},
              {"temperatures", r.temperatures},
              {"noises", r.noises},
              {"blurs", r.blurs},
              {"jpegs", r.jpegs},
              {"distances", r.distances},
              {"angles", r.angles},
              {"appearances", r.appearances},
              {"backgrounds", r.backgrounds}};
  if (!o.kinds.empty()) run["kinds"] = o.kinds;  // absent: the scene's kind alone
  json cells = json::array();
  for (const StressCell& c : r.cells) cells.push_back(cell_json(c));
  return {{"shard", shard.index}, {"seconds", seconds}, {"run", run}, {"cells", cells}};
}

StressShardFile parse_stress_shard(const std::string& text, const std::string& name) {
  StressShardFile f;
  try {
    const json j = json::parse(text);
    f.run = j.at("run");
    if (f.run.at("version") != kShardFileVersion)
      throw std::invalid_argument(name + ": shard file version " + f.run.at("version").dump() + ", this lfsim reads " +
                                  std::to_string(kShardFileVersion));
    f.shard = {j.at("shard").get<std::uint64_t>(), f.run.at("shards").get<std::uint64_t>()};
    if (const std::string problem = core::shard_problem(f.shard.index, f.shard.count); !problem.empty())
      throw std::invalid_argument(name + ": shard " + std::to_string(f.shard.index) + "/" +
                                  std::to_string(f.shard.count) + ": " + problem);
    f.seconds = j.at("seconds").get<double>();
    const json& run = f.run;
    f.options.quick = run.at("quick").get<bool>();
    f.options.detectors = run.at("detectors").get<std::vector<std::string>>();
    if (run.contains("kinds")) f.options.kinds = run.at("kinds").get<std::vector<std::string>>();
    f.options.correct_px = run.at("correct_px").get<double>();
    f.options.envelope_rate = run.at("envelope_rate").get<double>();
    f.options.samples = run.at("samples").get<int>();
    f.options.negatives = run.at("negatives").get<int>();
    f.options.photo_samples = run.at("photo_samples").get<int>();
    StressResult& r = f.result;
    r.width = run.at("width").get<int>();
    r.height = run.at("height").get<int>();
    r.ref_kelvin = run.at("ref_kelvin").get<double>();
    r.groups = run.at("groups").get<std::size_t>();
    for (auto [key, axis] : {std::pair{"casts", &r.casts}, {"illuminations", &r.illuminations},
                             {"temperatures", &r.temperatures}, {"noises", &r.noises}, {"blurs", &r.blurs},
                             {"jpegs", &r.jpegs}, {"distances", &r.distances}, {"angles", &r.angles}})
      *axis = run.at(key).get<std::vector<double>>();
    r.appearances = run.at("appearances").get<std::vector<std::string>>();
    r.backgrounds = run.at("backgrounds").get<std::vector<std::string>>();
    for (const json& c : j.at("cells")) {
      r.cells.push_back(cell_of(c));
      if (r.cells.back().group % f.shard.count != f.shard.index || r.cells.back().group >= r.groups)
        throw std::invalid_argument(name + ": cell group " + std::to_string(r.cells.back().group) +
                                    " is not one of shard " + std::to_string(f.shard.index) + "/" +
                                    std::to_string(f.shard.count) + "'s");
    }
  } catch (const json::exception& e) {
    throw std::invalid_argument(name + ": not a stress shard file (" + e.what() + ")");
  }
  return f;
}

StressResult merge_stress_shards(const std::vector<StressShardFile>& shards) {
  if (shards.empty()) throw std::invalid_argument("stress merge: no shard files");
  const StressShardFile& first = shards.front();
  std::vector<const StressShardFile*> by_index(first.shard.count, nullptr);
  for (const StressShardFile& f : shards) {
    if (f.run != first.run)
      throw std::invalid_argument("stress merge: shards " + std::to_string(first.shard.index) + " and " +
                                  std::to_string(f.shard.index) + " come from different runs (other options or scene)");
    if (by_index[f.shard.index])
      throw std::invalid_argument("stress merge: shard " + std::to_string(f.shard.index) + " given twice");
    by_index[f.shard.index] = &f;
  }
  for (std::size_t k = 0; k < by_index.size(); ++k)
    if (!by_index[k]) throw std::invalid_argument("stress merge: shard " + std::to_string(k) + " missing");
  StressResult r = first.result;
  r.cells.clear();
  // The sweep of each cell group, from the axes, in run order (run_stress's): a file whose
  // cells disagree with its axes is refused, not indexed out of range by the envelopes.
  std::vector<std::string> sweeps(r.casts.size() * r.illuminations.size(), "cast_illumination");
  for (const auto& [sweep, n] :
       {std::pair{"temperature", r.temperatures.size()}, {"noise", r.noises.size()}, {"blur", r.blurs.size()},
        {"jpeg", r.jpegs.size()}, {"distance", r.distances.size()}, {"angle", r.angles.size()},
        {"appearance", r.appearances.size()}, {"background", r.backgrounds.size()}})
    sweeps.insert(sweeps.end(), n, sweep);
  // With kinds, every kind sweeps the same axes in turn, scored by its own detectors.
  const std::vector<std::string>& kinds = first.options.kinds;
  const std::size_t per_kind = sweeps.size(), n_kinds = std::max<std::size_t>(1, kinds.size());
  if (per_kind * n_kinds != r.groups)
    throw std::invalid_argument("stress merge: " + std::to_string(r.groups) + " sweep cells recorded, the axes make " +
                                std::to_string(per_kind * n_kinds));
  if (first.options.detectors.empty()) throw std::invalid_argument("stress merge: no detectors recorded");
  validate(first.options);  // every kind has a detector, every detector a kind
  std::vector<std::vector<std::string>> detectors_of(n_kinds);
  for (std::size_t k = 0; k < n_kinds; ++k)
    for (const std::string& d : first.options.detectors)
      if (kinds.empty() || stress_detector_kind(d) == kinds[k]) detectors_of[k].push_back(d);
  // Cell group g is shard g % N's (g / N)-th group: taken in run order, the cells come
  // out as one unsharded run appends them.
  std::vector<std::size_t> next(by_index.size(), 0);
  for (std::size_t g = 0; g < first.result.groups; ++g) {
    const auto& cells = by_index[g % by_index.size()]->result.cells;
    std::size_t& at = next[g % by_index.size()];
    const std::string& sweep = sweeps[g % per_kind];
    for (const std::string& det : detectors_of[g / per_kind]) {
      if (at >= cells.size() || cells[at].group != g || cells[at].sweep != sweep || cells[at].detector != det)
        throw std::invalid_argument("stress merge: shard " + std::to_string(g % by_index.size()) + " lacks the " +
                                    det + " cell of sweep cell " + std::to_string(g) + " (" + sweep + ")");
      r.cells.push_back(cells[at]);
      ++at;
    }
  }
  for (std::size_t k = 0; k < by_index.size(); ++k)
    if (next[k] != by_index[k]->result.cells.size())
      throw std::invalid_argument("stress merge: shard " + std::to_string(k) + " holds cells of no sweep cell");
  validate(first.options);
  summarise_stress(r, first.options);
  return r;
}

}  // namespace lfsim::harness
