// The campaign spec (lfsim/sim/campaign_spec.hpp, docs/campaigns.md), read through the
// scene parser's strict reader and key tables.
#include "lfsim/sim/campaign_spec.hpp"

#include "lfsim/io/input_file.hpp"
#include "lfsim/sim/camera/cmos_config.hpp"
#include "lfsim/vision/detector.hpp"
#include "scene/read_table.hpp"
#include "scene/yaml_reader.hpp"

#include <cmath>
#include <filesystem>
#include <memory>
#include <set>
#include <stdexcept>

namespace lfsim::sim {
namespace {

using core::Range;

// The detector names of vision::make_detector, and `scene`: each run's scene's own detector
// (refined for the checker, the tag's kind for a tag: harness/scene_detector.hpp).
const std::vector<std::string>& detector_choices() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> n = vision::detector_names();
    n.push_back("scene");
    return n;
  }();
  return names;
}
// Seeds are read as numbers: whole and exactly representable.
constexpr double kMaxSeed = 9007199254740992.0;  // 2^53

const auto& draws_table() {
  using C = CampaignDraws;
  static const auto t = core::table<C>(
      core::number("count", &C::count, "", Range::closed(0, 1000000),
                   "draws of every range together (each run once per draw); 0 = no draws"),
      core::number("seed", &C::seed, "", Range::closed(0, 2147483647),
                   "seed of the draws' splitmix64 stream (not a scene seed)"));
  return t;
}

// The pnp source solves from a tag's four corners: only a tag's own detector gives them.
void check_spec(const CampaignSpec& c) {
  if (c.source == "pnp" && c.detector != "scene" && c.detector != "apriltag" && c.detector != "aruco")
    throw core::ConfigError("detector", "value '" + c.detector +
                                            "' gives no tag corners for source pnp (allowed: scene, apriltag, aruco)");
}

const auto& spec_table() {
  using C = CampaignSpec;
  static const auto t = core::table<C>(
      &check_spec,
      core::name("name", &C::name, {}, "the campaign's name in report.md and summary.json"),
      core::names("presets", &C::presets, cmos_preset_names(), 1, "camera presets, each run once with every one"),
      core::name("source", &C::source, {"vision", "pnp", "oracle"}, "what the follower measures (controller.source)"),
      core::name("detector", &C::detector, detector_choices(),
                 "the vision source's detector; scene = each scene's own (refined, or the tag's kind)"),
      core::number("duration", &C::duration_s, "s", Range::closed(0.0, 1e5),
                   "simulated seconds of every run; 0 = each scene's own duration"),
      core::section("draws", &C::draws, draws_table(), "random draws of scene keys (draws.uniform, draws.integer)"),
      core::section("criteria", &C::criteria, control::follow_criteria_table(),
                    "what every run must meet to pass (testing::follows)"));
  return t;
}

// `key.path: value` pairs of a map, as --set overrides; the values are the scene parser's
// to check.
void read_overrides(const yaml::Reader& r, std::vector<Override>& out, std::vector<std::string>& where) {
  for (const std::string& k : r.keys()) {
    try {
      (void)parse_override(k + "=x");  // the key path's characters
    } catch (const std::invalid_argument&) {
      r.fail(k, "not a scene key path (letters, digits, _ - . [ ])");
    }
    out.push_back({k, r.get_value_text(k)});
    where.push_back(r.where_is(k));
  }
}

void read_ranges(const yaml::Reader& r, bool whole, std::vector<CampaignDrawRange>& out) {
  for (const std::string& k : r.keys()) {
    const std::vector<double> v = r.get_vector(k, {}, Range::closed(-1e12, 1e12), 2);
    if (v.empty()) r.fail(k, "expected [lo, hi]");
    if (v[0] > v[1]) r.fail(k, "lo " + format_double(v[0]) + " > hi " + format_double(v[1]));
    if (whole && (v[0] != std::floor(v[0]) || v[1] != std::floor(v[1])))
      r.fail(k, "integer: lo and hi must be whole numbers");
    out.push_back({k, v[0], v[1], whole, r.where_is(k)});
  }
}

}  // namespace

// The keys a table cannot hold, found by the table reader through argument-dependent lookup.
void read_beyond_table(const yaml::Reader& r, CampaignDraws& d) {
  read_ranges(r.child("uniform"), false, d.ranges);
  read_ranges(r.child("integer"), true, d.ranges);
  std::set<std::string> keys;
  for (const CampaignDrawRange& x : d.ranges)
    if (!keys.insert(x.key).second) r.fail("integer", x.key + ": drawn twice (in uniform and integer)");
  if (d.count > 0 && d.ranges.empty()) r.fail("count", "draws without a range (draws.uniform or draws.integer)");
  if (d.count == 0 && !d.ranges.empty()) r.fail("count", "ranges without a count (draws.count >= 1)");
}

void read_beyond_table(const yaml::Reader& r, CampaignSpec& s) {
  if (!r.has("scenes")) r.fail("scenes", "missing (a list of scene files, or default)");
  s.scenes = r.get_strings("scenes", {}, kMaxCampaignScenes);
  if (s.scenes.empty()) r.fail("scenes", "expected at least one scene");
  std::set<std::string> names;
  for (std::size_t i = 0; i < s.scenes.size(); ++i) {
    const std::string name = s.scenes[i] == "default" ? "default" : std::filesystem::path(s.scenes[i]).stem().string();
    if (!names.insert(name).second)
      r.fail("scenes", "element " + std::to_string(i) + ": a second scene named '" + name + "' (run ids need distinct file names)");
    s.scene_where.push_back(r.where_is("scenes"));
  }
  if (r.has("seeds")) {
    const std::vector<double> seeds = r.get_vector("seeds", {}, Range::closed(0.0, kMaxSeed));
    if (seeds.empty() || seeds.size() > kMaxCampaignSeeds)
      r.fail("seeds", "expected 1 .. " + std::to_string(kMaxCampaignSeeds) + " seeds");
    s.seeds.clear();
    std::set<std::uint64_t> seen;
    for (std::size_t i = 0; i < seeds.size(); ++i) {
      if (seeds[i] != std::floor(seeds[i])) r.fail("seeds", "element " + std::to_string(i) + " is not a whole number");
      const auto seed = static_cast<std::uint64_t>(seeds[i]);
      if (!seen.insert(seed).second) r.fail("seeds", "element " + std::to_string(i) + ": seed " + std::to_string(seed) + " twice");
      s.seeds.push_back(seed);
    }
  }
  read_overrides(r.child("set"), s.set, s.set_where);
  const yaml::Reader grid = r.child("grid");
  for (const std::string& k : grid.keys()) {
    try {
      (void)parse_override(k + "=x");
    } catch (const std::invalid_argument&) {
      grid.fail(k, "not a scene key path (letters, digits, _ - . [ ])");
    }
    CampaignAxis axis{k, grid.get_value_texts(k, kMaxCampaignAxisValues), grid.where_is(k)};
    const std::set<std::string> distinct(axis.values.begin(), axis.values.end());
    if (distinct.size() != axis.values.size()) grid.fail(k, "a value given twice");
    s.grid.push_back(std::move(axis));
  }
  const yaml::Reader per_scene = r.child("scene_criteria");
  for (const std::string& k : per_scene.keys()) {
    if (!names.count(k)) per_scene.fail(k, "not a scene of this campaign (allowed: " + core::join({names.begin(), names.end()}) + ")");
    SceneCriteria sc{k, s.criteria};
    scene_parse::read_table(per_scene.child(k), control::follow_criteria_table(), sc.criteria);
    s.scene_criteria.push_back(sc);
  }
}

CampaignSpec parse_campaign_spec(const std::string& yaml_text, const std::string& source_name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml_text);
  } catch (const YAML::Exception& e) {
    throw std::invalid_argument(source_name + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
  const yaml::Reader r(root, std::make_shared<const std::string>(source_name), "");
  CampaignSpec s;
  scene_parse::read_table(r, spec_table(), s);
  // Expansion multiplies: refuse a spec whose runs could not be listed.
  double runs = static_cast<double>(s.scenes.size() * s.presets.size() * s.seeds.size()) * std::max(1, s.draws.count);
  for (const CampaignAxis& a : s.grid) runs *= static_cast<double>(a.values.size());
  if (runs > static_cast<double>(kMaxCampaignRuns))
    r.fail("scenes", format_double(runs) + " runs after expansion (at most " + std::to_string(kMaxCampaignRuns) + ")");
  return s;
}

CampaignSpec load_campaign_spec(const std::string& path) {
  return parse_campaign_spec(read_input_file(path, kMaxCampaignSpecBytes, "campaign spec"), path);
}

std::vector<core::KeyDoc> campaign_keys() {
  std::vector<core::KeyDoc> rows{
      {"scenes", "", "(required)", "list of scene files (relative to the spec's folder) or default",
       "the scenes; a run's scene name is the file's stem"},
      {"seeds", "", "[1]", "list of whole numbers in [0, 2^53], distinct", "scene seeds (the scene's seed key)"}};
  core::describe(spec_table(), CampaignSpec{}, "", rows);
  rows.push_back({"set.KEY", "", "", "any scene key path: a value", "overrides every run's scene (as --set KEY=VALUE)"});
  rows.push_back({"grid.KEY", "", "", "any scene key path: a list of values, distinct",
                  "swept: every run is made once per value, Cartesian over the keys"});
  rows.push_back({"draws.uniform.KEY", "", "", "[lo, hi], lo <= hi", "drawn uniformly in [lo, hi) once per draw"});
  rows.push_back({"draws.integer.KEY", "", "", "[lo, hi], whole numbers, lo <= hi",
                  "drawn uniformly from lo .. hi once per draw"});
  rows.push_back({"scene_criteria.SCENE.*", "", "criteria.*", "the keys of criteria",
                  "the criteria of one scene's runs, on top of criteria"});
  return rows;
}

std::string campaign_keys_markdown() {
  std::string out = "| key | unit | default | allowed | meaning |\n|---|---|---|---|---|\n";
  for (const core::KeyDoc& k : campaign_keys())
    out += "| `" + k.key + "` | " + k.unit + " | " + k.fallback + " | " + k.allowed + " | " + k.doc + " |\n";
  return out;
}

}  // namespace lfsim::sim
