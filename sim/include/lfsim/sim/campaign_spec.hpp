// The spec of `lfsim campaign` (docs/campaigns.md): which scenes, camera presets, seeds and
// `--set` overrides to run, and what a run must meet to pass. Read with the scene parser's
// strict reader: unknown keys refused, every value range-checked, errors "FILE:LINE: key:
// problem". Override values themselves are checked by the scene parser when a run's scene
// is built (lfsim::harness::expand_campaign builds every one before any run starts).
#pragma once

#include "lfsim/control/criteria.hpp"
#include "lfsim/core/config_table.hpp"
#include "lfsim/sim/scene.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace lfsim::sim {

// One swept key: every run of the campaign is made once per value (Cartesian product with
// the other axes).
struct CampaignAxis {
  std::string key;                  // a scene key path, as for --set
  std::vector<std::string> values;  // YAML value texts ("0.5", "[1, 2]", "oracle")
  std::string where;                // "FILE:LINE" of the axis, for errors on its values
};

// One randomly drawn key: uniform in [lo, hi] (whole numbers when `whole`).
struct CampaignDrawRange {
  std::string key;
  double lo = 0.0, hi = 0.0;
  bool whole = false;
  std::string where;
};

struct CampaignDraws {
  int count = 0;  // draws of every range together; 0 = none (each run once)
  int seed = 1;   // splitmix64 stream of the draws, independent of the scene seeds
  std::vector<CampaignDrawRange> ranges;  // `uniform:` then `integer:`, in file order
};

// Criteria for the runs of one scene, in place of the spec's `criteria:`.
struct SceneCriteria {
  std::string scene;  // a scene's run name (file stem, or "default")
  control::FollowCriteria criteria;
};

struct CampaignSpec {
  std::string name = "campaign";    // in report.md and summary.json
  std::vector<std::string> scenes;  // as written: paths relative to the spec's folder, or "default"
  std::vector<std::string> scene_where;  // "FILE:LINE" of each entry
  std::vector<std::string> presets{"normal"};  // camera presets (cmos.preset)
  std::vector<std::uint64_t> seeds{1};          // scene seeds (the scene's `seed`)
  std::string source = "vision";     // vision | pnp | oracle (controller.source)
  std::string detector = "refined";  // paper | refined | opencv_baseline | apriltag | aruco |
                                     // scene (each scene's own) (vision source)
  double duration_s = 0.0;           // s, 0 = each scene's own duration
  std::vector<Override> set;         // applied to every run, after the preset and seed
  std::vector<std::string> set_where;
  std::vector<CampaignAxis> grid;
  CampaignDraws draws;
  control::FollowCriteria criteria;
  std::vector<SceneCriteria> scene_criteria;
};

// The limits of the spec's counts, written once for the parser and the docs.
inline constexpr std::size_t kMaxCampaignScenes = 1000;
inline constexpr std::size_t kMaxCampaignSeeds = 100000;
inline constexpr std::size_t kMaxCampaignAxisValues = 10000;
inline constexpr std::size_t kMaxCampaignRuns = 1000000;  // after expansion
inline constexpr std::uint64_t kMaxCampaignSpecBytes = 1ull << 20;

// Parses spec text; `source_name` appears in errors. Throws std::invalid_argument.
CampaignSpec parse_campaign_spec(const std::string& yaml_text, const std::string& source_name);
// Reads and parses a spec file (at most kMaxCampaignSpecBytes).
CampaignSpec load_campaign_spec(const std::string& path);

// The spec's keys with unit, default, allowed values and meaning (docs/campaigns.md).
std::vector<core::KeyDoc> campaign_keys();
std::string campaign_keys_markdown();

}  // namespace lfsim::sim
