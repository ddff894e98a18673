// Colour-robustness stress tests (lfsim stress, docs/stress.md): sweeps of colour cast,
// illumination, colour temperature, noise, blur, JPEG quality, the identifier's distance,
// angle and look, and the surroundings, running every detector on the same images at each
// cell; and at each cell the same conditions on photo composites (the photo rate), so that
// the report can say where the rendered verdict transfers to photographs.
#pragma once

#include "lfsim/core/shard.hpp"
#include "lfsim/sim/render/render_config.hpp"
#include "lfsim/sim/scene.hpp"

#include <nlohmann/json.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace lfsim::harness {

// The values each sweep visits (docs/stress.md). An empty axis takes the quick or the full
// grid's values (StressGrid::quick(), StressGrid::full()), chosen by StressOptions::quick.
struct StressGrid {
  // White-balance green gain, x of the fixed white balance (1 = no cast); the rows of the
  // cast x illumination sweep. Range (0, 100]; typ. 0.5 .. 3.2.
  std::vector<double> casts;
  // Illumination, x of the scene's exposure; the columns of the cast x illumination
  // sweep. Range (0, 100]; typ. 0.05 .. 8.
  std::vector<double> illuminations;
  // Colour temperature of every light, K, against the fixed white balance. The scene's own
  // light temperature is always added (the envelope is measured around it), and the axis
  // is sorted. Range [1667, 25000] (the black-body fit's); typ. 2200 .. 14000.
  std::vector<double> temperatures;
  // Read noise, e- rms (full well 6000 e- by default). The scene's own read noise is
  // always the first value (the envelope starts there). Range [0, 10000]; typ. 10 .. 160.
  std::vector<double> noises;
  // Horizontal motion blur over the exposure, px. Range [0, 200]; typ. 0 .. 20; the first
  // value is the nominal one (typ. 0).
  std::vector<double> blurs;
  // JPEG quality, 100 = no JPEG; whole numbers. Range [1, 100]; typ. 100 .. 15; the first
  // value is the nominal one (typ. 100).
  std::vector<double> jpegs;
  // Distance of the identifier ahead of the follower's front, m. Range (0, 20]; typ.
  // 0.35 .. 4.
  std::vector<double> distances;
  // Plate angle to the camera, deg (each sample turned left or right at random). Range
  // [0, 89]; typ. 0 .. 70; the first value is the nominal one (typ. 0).
  std::vector<double> angles;
  // The identifier's look, each a name frame-inks[-glossy][-a<aspect>]: frame white | black |
  // grey | none, inks primary | print, glossy the plate's material, aspect block width /
  // height in [0.25, 4] (default 1). E.g. white-primary, none-print, grey-print-glossy,
  // white-print-a0.6 (leader.identifier.*, docs/scenes.md).
  std::vector<std::string> appearances;
  // The surroundings: enclosure (the scene's own walls and floor), photo-walls, photo-floor,
  // photo (both): walls and floor with pattern photo, photographs picked from the seed;
  // composite: the foreground alone over a photograph (the dataset's composite source).
  std::vector<std::string> backgrounds;

  static StressGrid quick();  // the small grid (about a minute at 640x480 on 2 cores)
  static StressGrid full();
};

struct StressOptions {
  bool quick = false;           // a small grid (about a minute at 640x480 on 2 cores): StressGrid::quick()
  StressGrid grid;              // axes to sweep; empty ones from the quick or full grid
  int samples = 0;              // positives per cell, [1, 10000]; 0 = 6 quick, 16 full
  int negatives = 0;            // identifier-free images per cell, [1, 10000]; 0 = 3 quick, 6 full
  int photo_samples = -1;       // photo composites per cell, [0, 10000]; 0 = no photo rate;
                                // -1 = 8 quick, 24 full
  std::vector<std::string> detectors{"paper", "refined", "opencv_baseline"};
  // Marker kinds to sweep (checker, apriltag, aruco), each on renders of its own with the
  // listed detectors of that kind (stress_detector_kind); empty = the scene's kind alone.
  // A detector names its kind, so each results row is one (kind, detector).
  std::vector<std::string> kinds;
  double correct_px = 1.0;      // px, (0, 100]: a detection within this of the true centre is correct
  double envelope_rate = 0.99;  // (0, 1]: a cell is inside a detector's envelope at this correct rate
  // Clutter added to every image, each `position` in the follower frame F (x to the right of
  // the follower's front, y ahead of it, z up; m) rather than in W, placed beyond the
  // farthest sample so that it never hides the identifier. Typ.: default_distractors().
  std::vector<sim::Distractor> distractors = default_distractors();

  // A red box, a green box, and a red|green pair of plates that is not a 2x2 checker:
  // what a colour detector must reject, 2.3 to 2.6 m ahead.
  static std::vector<sim::Distractor> default_distractors();

  // The grid with every empty axis filled from the quick or full grid (without the scene's
  // own temperature and read noise, which run_stress adds).
  StressGrid resolved_grid() const;
  int resolved_samples() const { return samples > 0 ? samples : (quick ? 6 : 16); }
  int resolved_negatives() const { return negatives > 0 ? negatives : (quick ? 3 : 6); }
  int resolved_photo_samples() const { return photo_samples >= 0 ? photo_samples : (quick ? 8 : 24); }
};

// A look of the appearance axis, parsed from its name (StressGrid::appearances).
struct StressLook {
  std::string frame_colour = "white";  // white | black | grey | none
  std::string inks = "primary";        // primary | print
  std::string material = "matte";      // matte | glossy
  double block_aspect = 1.0;           // block width / height, [0.25, 4]
};
// Throws std::invalid_argument naming the look and what is allowed.
StressLook parse_stress_look(const std::string& name);
// `scene` with its identifier drawn in `look` (a cell of the appearance axis).
sim::Scene with_stress_look(const sim::Scene& scene, const StressLook& look);

// The marker kind a detector reads: checker (paper, refined, opencv_baseline, ...),
// apriltag or aruco.
std::string stress_detector_kind(const std::string& detector);

// Throws std::invalid_argument with one line naming the first bad option (its key, as in a
// grid file and, with "--", on the command line) and the allowed range.
void validate(const StressOptions& options);

// Reads a grid file (YAML or JSON: a map with any of the keys quick, samples, negatives,
// photo_samples, correct_px, envelope_rate, detectors, kinds, casts, illuminations, temperatures,
// noises, blurs, jpegs, distances, angles, appearances, backgrounds; docs/stress.md) onto `options`. An unknown key or a bad value
// throws std::invalid_argument naming the file, line and key.
void load_stress_grid(const std::string& path, StressOptions& options);

// Parses grid-file text as load_stress_grid() does; `name` stands for the file in messages.
void parse_stress_grid(const std::string& text, const std::string& name, StressOptions& options);

// One (sweep cell, detector) result.
struct StressCell {
  std::string sweep;     // cast_illumination | temperature | noise | blur | jpeg | distance | angle |
                         // appearance | background
  double a = 0.0;        // the sweep's parameter (cast: green gain; appearance: block aspect;
                         // background: its index on the axis; see docs/stress.md)
  double b = 0.0;        // second parameter (cast_illumination: illumination scale), else 0
  std::string variant;   // appearance: the look's name; background: its name; else empty
  std::string detector;
  int samples = 0;       // positives
  int found = 0;         // positives with a detection
  int correct = 0;       // detections within correct_px
  int negatives = 0;
  int false_positives = 0;  // detections on negatives
  std::size_t group = 0;  // the sweep cell's place in run order (one per cell, all detectors)
  double centre_error_median_px = 0.0;  // over found positives; NaN if none
  // The same conditions on photo composites (PhotoCorpus, docs/stress.md "Photo rate").
  int photo_samples = 0;          // composites with the identifier
  int photo_correct = 0;          // detections within correct_px on them
  int photo_negatives = 0;        // identifier-free photographs with painted red/green objects
  int photo_false_positives = 0;  // detections on them

  double detection_rate() const { return samples ? double(correct) / samples : 0.0; }
  double false_positive_rate() const { return negatives ? double(false_positives) / negatives : 0.0; }
  double photo_rate() const { return photo_samples ? double(photo_correct) / photo_samples : 0.0; }
  double photo_false_positive_rate() const {
    return photo_negatives ? double(photo_false_positives) / photo_negatives : 0.0;
  }
};

struct StressResult;

// Does the rendered rate predict the photo rate? One row per cell with photo composites.
struct TransferRow {
  const StressCell* cell = nullptr;
  double rendered = 0.0;    // cell->detection_rate()
  double photo = 0.0;       // cell->photo_rate()
  double difference = 0.0;  // rendered - photo
  double margin = 0.0;      // max(kTransferMinMargin, 2 x the standard error of the difference)
  bool agrees = false;      // |difference| <= margin
};
// The smallest margin: below it a difference is not worth a verdict at these sample sizes.
constexpr double kTransferMinMargin = 0.15;
// The verdict of one rendered and one photo rate, with the binomial standard error of the
// difference sqrt(p1 (1 - p1) / n1 + p2 (1 - p2) / n2) (docs/stress.md, "Transfer").
TransferRow transfer_of(const StressCell& cell);
std::vector<TransferRow> stress_transfer(const StressResult& r);

struct StressResult {
  std::vector<StressCell> cells;
  // The axes of each sweep, in order (for heat maps and envelopes).
  std::vector<double> casts, illuminations, temperatures, noises, blurs, jpegs, distances, angles;
  std::vector<std::string> appearances, backgrounds;
  nlohmann::json summary;  // per detector: the envelope in which it keeps envelope_rate
  int width = 0, height = 0;
  double ref_kelvin = 5500.0;  // K, the scene's own light temperature (the envelopes' centre)
  std::size_t groups = 0;      // sweep cells of the whole grid, every shard's
};

// Runs the sweeps on `scene`'s camera, lighting and identifier. Deterministic for a
// given scene (its seed) and options, and each cell the same whatever the shard. Bad
// options throw std::invalid_argument (validate). With shard.count > 1 the result holds
// only that shard's cells and no summary (merge_stress_shards makes both). Shard K of N
// (lfsim stress --shard K/N) scores the sweep cells g (in run order) with g % N == K;
// every shard renders the shared images, and the cells are scored once in all.
StressResult run_stress(const sim::Scene& scene, const StressOptions& options, core::Shard shard = {});

// r.summary from r.cells: each detector's envelopes (r must hold every cell).
void summarise_stress(StressResult& r, const StressOptions& options);

// One run shard's results as a file (DIR/shards/stress-K-of-N.json): its cells, the
// options the report needs, the axes and `seconds`; `run` (also recorded) is what must be
// the same in every shard of one run.
nlohmann::json stress_shard_json(const StressResult& r, const StressOptions& options, core::Shard shard,
                                 const std::string& scene_hash, double seconds);

struct StressShardFile {
  core::Shard shard;
  nlohmann::json run;  // equal in all shards of one run
  double seconds = 0.0;
  StressOptions options;  // quick, detectors, correct_px, envelope_rate, photo_samples
  StressResult result;    // this shard's cells
};
// Parses stress_shard_json's text; throws std::invalid_argument naming `name`.
StressShardFile parse_stress_shard(const std::string& text, const std::string& name);

// The N shard files of one run (any order) as the result of one unsharded run, summary
// included. Throws std::invalid_argument when they are not exactly the shards 0..N-1 of
// one run.
StressResult merge_stress_shards(const std::vector<StressShardFile>& shards);

// The cells of one sweep and detector, in axis order.
std::vector<const StressCell*> cells_of(const StressResult& r, const std::string& sweep,
                                        const std::string& detector);

// results.csv (docs/stress.md): a header row, then one row per cell in run order; numbers as
// format_double, NaN as an empty field.
std::string stress_results_csv(const StressResult& r);

// transfer.csv (docs/stress.md): one row per (cell, detector) with photo composites.
std::string stress_transfer_csv(const StressResult& r);

// summary.json: r.summary plus `_grid` (quick, resolution, seconds, criteria).
nlohmann::json stress_summary(const StressResult& r, const StressOptions& o, double seconds);

// report.md: every detector's envelope as a table and in words, and the transfer to photos.
std::string stress_report(const StressResult& r, const StressOptions& o, double seconds);

}  // namespace lfsim::harness
