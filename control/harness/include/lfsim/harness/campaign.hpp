// `lfsim campaign` (docs/campaigns.md): a spec (lfsim/sim/campaign_spec.hpp) expanded into
// runs, each run a closed-loop following run written to DIR/runs/<id>/, and the aggregates
// (results.csv, summary.json, report.md and its plots) computed from DIR alone by the merge.
//
// Determinism: a run's files depend on its parameters only, never on --jobs, the shard or
// the clock, and the merge reads nothing else, so a campaign run in one process, in shards
// on several machines, or resumed after a kill gives the same bytes.
#pragma once

#include "lfsim/core/shard.hpp"
#include "lfsim/sim/campaign_spec.hpp"
#include "lfsim/sim/scene.hpp"

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace lfsim::harness {

// One run of the expansion.
struct CampaignRun {
  std::size_t index = 0;       // in the expansion; shard K/N runs index % N == K
  std::string id;              // <scene>-<preset>-s<seed>-<8 hex of the parameters' FNV-1a>
  std::size_t scene = 0;       // index into spec.scenes
  std::string scene_name;      // the scene file's stem, or "default"
  std::string preset;
  std::uint64_t seed = 0;
  std::vector<sim::Override> swept;  // grid values, then drawn values, in axis order
};

struct Campaign {
  sim::CampaignSpec spec;
  std::string spec_file;              // where the spec was read (errors; scene paths are relative to its folder)
  std::vector<std::string> axes;      // the swept keys: grid keys, then drawn keys
  std::vector<CampaignRun> runs;
};

// Expands the spec: scenes x presets x grid values (Cartesian, in file order) x draws x
// seeds, seeds varying fastest. Throws std::invalid_argument when two runs would share an id.
Campaign expand_campaign(const sim::CampaignSpec& spec, const std::string& spec_file);

// The canonical text a run's id hashes: every parameter that makes the run, one per line.
std::string run_parameters(const Campaign& c, const CampaignRun& r);

// The scene of run `r`: its file with the preset, seed, source, duration, `set` and swept
// values as overrides. Throws std::invalid_argument "SPEC:LINE: KEY: problem" pointing at
// the spec line whose value the scene parser refused.
sim::Scene campaign_scene(const Campaign& c, const CampaignRun& r);

// Builds the scene of every run, so that a bad value fails before any run starts.
void validate_campaign(const Campaign& c);

struct CampaignRunOptions {
  unsigned jobs = 1;      // runs in parallel, one renderer each
  std::optional<core::Shard> shard;  // absent: every run
  bool progress = false;  // a progress bar on stderr
};

struct CampaignRunStats {
  std::size_t runs = 0;     // the runs of this shard
  std::size_t done = 0;     // made now
  std::size_t skipped = 0;  // complete before (a resumed campaign)
  double seconds = 0.0;     // wall clock of the runs made now
};

// Makes the shard's runs that DIR does not hold yet. Writes DIR/spec.yaml (`spec_text`)
// first; a DIR made from another spec is refused (std::invalid_argument). With a shard,
// records its count in DIR/shards. Each run is written into DIR/runs/<id>.partial/ and
// renamed to DIR/runs/<id>/ when complete; a partial one left by a kill is made again.
// A run that throws stops the campaign with std::runtime_error naming it.
CampaignRunStats run_campaign(const Campaign& c, const std::string& spec_text, const std::string& dir,
                              const CampaignRunOptions& options);

struct MissingRun {
  std::string id;
  core::Shard shard;  // the shard that makes it
};

struct CampaignVerdict {
  std::size_t runs = 0, passed = 0;
  std::vector<MissingRun> missing;  // when not empty, nothing was written
  bool all_pass() const { return missing.empty() && passed == runs; }
};

// Reads DIR/spec.yaml and DIR/runs/*, and writes DIR/results.csv, summary.json, report.md,
// cdf.png, pass-map.png and scenes.png (together, crash-safe), or nothing when a run is
// missing. The shard of a missing run is by `shards`, else DIR/shards, else 1.
CampaignVerdict merge_campaign(const std::string& dir, std::optional<std::uint64_t> shards = std::nullopt);

}  // namespace lfsim::harness
