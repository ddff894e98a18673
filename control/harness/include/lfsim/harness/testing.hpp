// GoogleTest helpers for closed-loop following tests (docs/harness.md).
// Header-only: include it from a test target that links GTest; lfsim itself does not.
//
//   TEST(MyRobot, FollowsTheFigureEight) {
//     auto sim = lfsim::testing::simulation("figure-eight", {"duration=20"});
//     const auto result = sim.run();
//     EXPECT_TRUE(lfsim::testing::follows(result, {.max_follow_range_rmse_m = 0.15}));
//   }
#pragma once

#include "lfsim/control/criteria.hpp"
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

// What "it follows" means for a test (lfsim/control/criteria.hpp, shared with `lfsim
// campaign`); every bound is checked and all failures reported.
using FollowCriteria = control::FollowCriteria;

inline ::testing::AssertionResult follows(const harness::RunResult& r, const FollowCriteria& c) {
  std::string why;
  for (const control::CriterionResult& v : control::judge(r.metrics, c))
    if (!v.pass) why += (why.empty() ? "" : "; ") + v.detail;
  if (why.empty()) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << why << "\n  metrics: " << control::to_json(r.metrics).dump();
}

}  // namespace lfsim::testing
