// What the stress tests share: the default scene at 320 x 240, and a grid of one cell, the
// nominal conditions on every axis, which each test widens where it sweeps.
#pragma once

#include "lfsim/harness/stress.hpp"
#include "lfsim/sim/scene.hpp"

namespace lfsim::harness::test {

inline sim::Scene stress_scene() {
  sim::Scene s = sim::default_scene();
  s.camera.width = 320;
  s.camera.height = 240;
  return s;
}

inline StressGrid nominal_grid() {
  StressGrid g;
  g.casts = {1.0};
  g.illuminations = {1.0};
  g.temperatures = {5500};
  g.noises = {4};
  g.blurs = {0};
  g.jpegs = {100};
  g.distances = {1.0};
  g.angles = {0};
  g.appearances = {"white-primary"};
  g.backgrounds = {"enclosure"};
  return g;
}

}  // namespace lfsim::harness::test
