// The sample source that renders a scene: domain-randomised leader poses, lighting,
// colour casts, camera effects and distractors, within the ranges the scene declares.
#pragma once

#include "lfsim/sim/dataset/sample.hpp"
#include "lfsim/sim/scene.hpp"

#include <cstdint>
#include <memory>

namespace lfsim::sim::dataset {

// Sample i is rendered from (scene, seed, i) alone. Defined in sim/src/dataset/scene_source.cpp,
// the one place where the dataset path meets the renderer and the CMOS camera.
std::unique_ptr<SampleSource> make_scene_sample_source(const Scene& scene, std::uint64_t seed);

}  // namespace lfsim::sim::dataset
