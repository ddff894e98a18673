// The sample source that renders a scene: domain-randomised leader poses (with negatives
// out of view or occluded), lighting, colour casts, camera presets, distractors and
// floors, within the ranges of the scene's `dataset:` section (Scene::dataset,
// lfsim/sim/dataset_randomisation.hpp; docs/datasets.md, "Randomisation").
#pragma once

#include "lfsim/sim/dataset/sample.hpp"
#include "lfsim/sim/scene.hpp"

#include <cstdint>
#include <memory>

namespace lfsim::sim::dataset {

// Sample i is rendered from (scene, seed, i) alone. Defined in sim/dataset/src/scene_source.cpp,
// the one place where the dataset path meets the renderer and the CMOS camera. Throws
// std::invalid_argument if scene.dataset fails validate().
std::unique_ptr<SampleSource> make_scene_sample_source(const Scene& scene, std::uint64_t seed);

}  // namespace lfsim::sim::dataset
