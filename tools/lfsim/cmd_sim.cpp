// `lfsim sim`: physics only. Runs a scene's world with the leader on its motion source
// and the follower parked (or scripted when controller.type == script), and writes
// the ground-truth trajectory at the camera rate.
#include "command.hpp"
#include "common.hpp"

#include "lfsim/sim/scene.hpp"
#include "lfsim/sim/world.hpp"

#include <nlohmann/json.hpp>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <system_error>
#include <unistd.h>
#include <vector>

namespace lfsim::cli {
namespace {

// Shortest text that reads back to the same double, so the CSV carries the bits.
void put(std::string& line, double x) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, x);
  line.append(buf, res.ptr);
}

struct SimOptions {
  SceneArgs scene;
  double duration = -1.0;
  std::string out;
  bool json = false;
};

int run_sim(const SimOptions& o) {
  OutputSet outputs;
  const std::size_t trajectory =
      o.out.empty() ? 0 : outputs.add("--out", o.out, OutputSet::Stdout::allowed);
  if (o.json && outputs.uses_stdout()) throw UsageError("--out - and --json both write standard output");
  const sim::Scene scene = load_scene(o.scene);
  const double duration = o.duration >= 0.0 ? o.duration : scene.duration_s;
  if (!std::isfinite(duration) || duration > 1e6)
    throw UsageError("--duration " + std::to_string(duration) + ": allowed 0 .. 1e6 s");

  std::string csv = "t,leader_x,leader_y,leader_theta,follower_x,follower_y,follower_theta,rel_x,rel_y\n";
  const auto t0 = std::chrono::steady_clock::now();
  sim::World world(scene);
  const auto frames = static_cast<long long>(std::floor(duration * scene.camera.rate_hz + 1e-9));
  for (long long k = 0; k <= frames; ++k) {
    world.advance_to(static_cast<double>(k) / scene.camera.rate_hz);
    if (o.out.empty()) continue;
    const lfsim::GroundTruth g = world.truth();
    std::string line;
    for (double x : {g.t, g.leader.x, g.leader.y, g.leader.theta, g.follower.x, g.follower.y,
                     g.follower.theta, g.identifier_follower.x(), g.identifier_follower.y()}) {
      if (!line.empty()) line += ',';
      put(line, x);
    }
    csv += line + '\n';
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  if (!o.out.empty()) {
    outputs.put(trajectory, csv);
    outputs.commit();
  }

  const sim::CollisionCounts c = world.collision_counts();
  if (o.json) {
    nlohmann::json j;
    j["scene"] = scene.name;
    j["steps"] = world.steps();
    j["sim_seconds"] = world.time();
    j["wall_seconds"] = wall;
    j["collisions"] = c.total();
    j["collisions_by_kind"] = {{"robot_wall", c.robot_wall},
                               {"robot_obstacle", c.robot_obstacle},
                               {"robot_robot", c.robot_robot}};
    std::cout << j.dump(2) << '\n';
  } else {
    // With the trajectory on standard output, the summary goes to stderr.
    (outputs.uses_stdout() ? std::cerr : std::cout) << "sim " << scene.name << ": " << world.steps() << " steps, " << world.time()
              << " s simulated in " << wall << " s, " << c.total() << " collisions"
              << (o.out.empty() || outputs.uses_stdout() ? "" : ", trajectory -> " + o.out) << '\n';
  }
  return kExitOk;
}

const Register reg(20, [](CLI::App& root) {
  auto opts = std::make_shared<SimOptions>();
  CLI::App* app = root.add_subcommand("sim", "Run the physics of a scene (no rendering) and write its trajectory");
  add_scene_options(app, opts->scene, false);
  app->add_option("--duration", opts->duration, "Simulated seconds (default: the scene's duration)")
      ->check(CLI::Range(0.0, 1e6));
  app->add_option("--out", opts->out,
                  "Trajectory CSV at the camera rate: t, leader and follower poses in W, "
                  "identifier centre in F (- for standard output)");
  app->add_flag("--json", opts->json, "Print a JSON summary (steps, sim_seconds, wall_seconds, collisions)");
  return Command{app, [opts] { return run_sim(*opts); }};
});

}  // namespace
}  // namespace lfsim::cli
