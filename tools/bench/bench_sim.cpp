// Physics benchmarks: Box2D world steps per second.
#include "lfsim/sim/scene.hpp"
#include "lfsim/sim/world.hpp"

#include <benchmark/benchmark.h>

#include <string>

namespace {

// One physics step of a scene per iteration; items_per_second = steps/s. The world is
// rebuilt (outside the timing) every 10^5 steps so long runs stay inside the arena.
void run_physics(benchmark::State& state, const lfsim::sim::Scene& scene) {
  auto world = std::make_unique<lfsim::sim::World>(scene);
  for (auto _ : state) {
    if (world->steps() >= 100000) {
      state.PauseTiming();
      world = std::make_unique<lfsim::sim::World>(scene);
      state.ResumeTiming();
    }
    world->step();
  }
  benchmark::DoNotOptimize(world->pose(lfsim::sim::RobotId::leader));
  state.SetItemsProcessed(state.iterations());
}

void BM_Physics_default(benchmark::State& state) { run_physics(state, lfsim::sim::default_scene()); }
BENCHMARK(BM_Physics_default)->Name("BM_Physics/default");

void BM_Physics_corridor(benchmark::State& state) {
  // Obstacles and both robots moving (the follower on a random walk).
  run_physics(state, lfsim::sim::load_scene(std::string(LFSIM_SOURCE_DIR) + "/scenes/corridor.yaml",
                                            {{"controller.type", "script"},
                                             {"controller.script.type", "random-walk"}}));
}
BENCHMARK(BM_Physics_corridor)->Name("BM_Physics/corridor");

}  // namespace
