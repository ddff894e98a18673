// lfsim stress over several marker kinds (docs/stress.md, "Marker kinds"): each kind on
// renders of its own, scored by its own detectors; run shards merge to the same cells.
#include "stress_test_util.hpp"

#include <gtest/gtest.h>

#include <set>
#include <stdexcept>
#include <string>

namespace lfsim::harness {
namespace {

using test::nominal_grid;
using test::stress_scene;

// A --quick-style grid cut to the nominal cell of each axis and two distances: seconds.
StressOptions tiny_options() {
  StressOptions o;
  o.quick = true;
  o.samples = 4;
  o.negatives = 3;
  o.photo_samples = 0;
  o.kinds = {"checker", "apriltag", "aruco"};
  o.detectors = {"paper", "refined", "apriltag", "aruco"};
  o.grid = nominal_grid();
  o.grid.distances = {0.4, 1.0};
  return o;
}

TEST(StressKinds, EachKindIsScoredByItsOwnDetectorsWithAnEnvelope) {
  const StressOptions o = tiny_options();
  const StressResult r = run_stress(stress_scene(), o);
  std::set<std::size_t> groups_of[4];
  for (const StressCell& c : r.cells) {
    const auto at = std::find(o.detectors.begin(), o.detectors.end(), c.detector);
    ASSERT_NE(at, o.detectors.end()) << c.detector;
    groups_of[at - o.detectors.begin()].insert(c.group);
  }
  // The checker's detectors share the checker's sweep cells; each tag its own.
  EXPECT_EQ(groups_of[0], groups_of[1]);
  for (int a = 1; a < 4; ++a)
    for (int b = a + 1; b < 4; ++b)
      for (std::size_t g : groups_of[b]) EXPECT_FALSE(groups_of[a].count(g)) << o.detectors[a] << " " << o.detectors[b];
  EXPECT_EQ(r.groups, groups_of[0].size() + groups_of[2].size() + groups_of[3].size());
  for (const std::string& d : o.detectors) {
    SCOPED_TRACE(d);
    const nlohmann::json& e = r.summary.at(d);
    EXPECT_EQ(e.at("kind"), stress_detector_kind(d));
    // Every detector finds its own kind at 0.4 m: the distance envelope is not empty.
    ASSERT_TRUE(e.at("distance_m").is_array());
    EXPECT_EQ(e["distance_m"][0], 0.4);
    // paper is fooled by the clutter's red|green pair on negatives of any kind (its known
    // weakness, docs/stress.md); the others are not.
    if (d != "paper") {
      EXPECT_EQ(e.at("false_positive_rate"), 0.0);
    }
  }
}

// The checker's colour detectors see a tag as black and white: none finds the tag (no
// detection within correct_px of its centre), and refined finds nothing at all. paper
// and the OpenCV baseline still report the clutter's red|green pair, as they do on the
// negatives.
TEST(StressKinds, CheckerDetectorsDoNotFindTags) {
  for (const char* kind : {"apriltag", "aruco"}) {
    SCOPED_TRACE(kind);
    sim::Scene s = stress_scene();
    s.leader.identifier.kind = kind;
    StressOptions o = tiny_options();
    o.kinds.clear();
    o.detectors = {"paper", "refined", "opencv_baseline"};
    const StressResult r = run_stress(s, o);
    ASSERT_FALSE(r.cells.empty());
    for (const StressCell& c : r.cells) {
      SCOPED_TRACE(c.sweep + " " + c.detector);
      EXPECT_EQ(c.correct, 0);
      if (c.detector == "refined") {
        EXPECT_EQ(c.found, 0);
        EXPECT_EQ(c.false_positives, 0);
      }
    }
  }
}

TEST(StressKinds, RunShardsMergeToTheUnshardedCells) {
  const StressOptions o = tiny_options();
  const sim::Scene scene = stress_scene();
  const StressResult whole = run_stress(scene, o);
  std::vector<StressShardFile> files;
  for (std::uint64_t k = 0; k < 3; ++k) {
    const StressResult part = run_stress(scene, o, {k, 3});
    files.push_back(parse_stress_shard(stress_shard_json(part, o, {k, 3}, "0123456789abcdef", 1.0).dump(), "shard"));
  }
  const StressResult merged = merge_stress_shards(files);
  EXPECT_EQ(stress_results_csv(merged), stress_results_csv(whole));
  EXPECT_EQ(merged.summary, whole.summary);
  EXPECT_EQ(stress_report(merged, o, 1.0), stress_report(whole, o, 1.0));
}

TEST(StressKinds, BadKindsAreRefusedNamingTheKey) {
  const auto message = [](StressOptions o) {
    try {
      validate(o);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("(accepted)");
  };
  StressOptions o = tiny_options();
  o.kinds = {"checker", "qr"};
  EXPECT_EQ(message(o), "stress option kinds: 'qr' is not one of checker, apriltag, aruco");
  o.kinds = {"aruco", "aruco"};
  o.detectors = {"aruco"};
  EXPECT_EQ(message(o), "stress option kinds: 'aruco' given twice");
  o.kinds = {"checker", "apriltag"};
  o.detectors = {"paper"};
  EXPECT_EQ(message(o), "stress option kinds: apriltag has no detector among detectors (apriltag)");
  o.detectors = {"paper", "apriltag", "aruco"};
  EXPECT_EQ(message(o), "stress option detectors: 'aruco' reads aruco, which is not among kinds");
  StressOptions file;
  EXPECT_THROW(parse_stress_grid("kinds: [checker, apriltag]\n", "g.yaml", file), std::invalid_argument);
  try {
    StressOptions f;
    parse_stress_grid("quick: true\nkinds: [checker, apriltag]\n", "g.yaml", f);
    ADD_FAILURE() << "accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "g.yaml:2: stress option kinds: apriltag has no detector among detectors (apriltag)");
  }
  StressOptions ok;
  parse_stress_grid("kinds: [checker, aruco]\ndetectors: [refined, aruco]\n", "g.yaml", ok);
  EXPECT_EQ(ok.kinds, (std::vector<std::string>{"checker", "aruco"}));
}

}  // namespace
}  // namespace lfsim::harness
