// GoogleTest helpers for closed-loop following tests (docs/harness.md).
// Header-only: include it from a test target that links GTest; lfsim itself does not.
//
//   TEST(MyRobot, FollowsTheFigureEight) {
//     auto sim = lfsim::testing::simulation("figure-eight", {"duration=20"});
//     const auto result = sim.run();
//     EXPECT_TRUE(lfsim::testing::follows(result, {.max_follow_range_rmse_m = 0.15}));
//   }
#pragma once

#include "lfsim/harness/simulation.hpp"
#include "lfsim/sim/scene.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <initializer_list>
#include <string>
#include <vector>

#ifndef LFSIM_SCENES_DIR
#define LFSIM_SCENES_DIR "scenes"
#endif

namespace lfsim::testing {

// A scene by file path, by name in scenes/ ("figure-eight" -> scenes/figure-eight.yaml),
// or "" / "default" for the built-in default; `sets` are key.path=value overrides.
inline sim::Scene scene(const std::string& name, std::initializer_list<std::string> sets = {}) {
  std::vector<sim::Override> overrides;
  for (const std::string& s : sets) overrides.push_back(sim::parse_override(s));
  if (name.empty() || name == "default") return sim::default_scene(overrides);
  std::filesystem::path p(name);
  if (!std::filesystem::exists(p)) p = std::filesystem::path(LFSIM_SCENES_DIR) / (name + ".yaml");
  return sim::load_scene(p.string(), overrides);
}

inline harness::Simulation simulation(const std::string& name, std::initializer_list<std::string> sets = {}) {
  return harness::Simulation(scene(name, sets));
}

// What "it follows" means for a test; every bound is checked and all failures reported.
struct FollowCriteria {
  double max_follow_range_rmse_m = 0.15;  // m, actual range against desired
  double min_detection_rate = 0.95;       // of the frames with the identifier visible
  double max_position_rmse_m = 0.05;      // m, vision against truth
  int max_collisions = 0;
  bool allow_leader_lost = false;
};

inline ::testing::AssertionResult follows(const harness::RunResult& r, const FollowCriteria& c) {
  const control::Metrics& m = r.metrics;
  std::string why;
  auto check = [&](bool ok, const std::string& what) {
    if (!ok) why += (why.empty() ? "" : "; ") + what;
  };
  check(m.follow_range_error_m_rmse <= c.max_follow_range_rmse_m,
        "follow_range_error_m_rmse " + std::to_string(m.follow_range_error_m_rmse) + " > " +
            std::to_string(c.max_follow_range_rmse_m));
  check(m.detection_rate >= c.min_detection_rate,
        "detection_rate " + std::to_string(m.detection_rate) + " < " + std::to_string(c.min_detection_rate));
  check(m.position_error_m_rmse <= c.max_position_rmse_m,
        "position_error_m_rmse " + std::to_string(m.position_error_m_rmse) + " > " +
            std::to_string(c.max_position_rmse_m));
  check(m.collisions <= c.max_collisions, "collisions " + std::to_string(m.collisions));
  check(c.allow_leader_lost || !m.leader_lost, "leader lost at the end of the run");
  if (why.empty()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << why << "\n  metrics: " << control::to_json(m).dump();
}

}  // namespace lfsim::testing
