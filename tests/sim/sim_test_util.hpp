// Shared test utilities for the sim tests: inline scenes, the pose hash, error capture.
#pragma once

#include "lfsim/sim/scene.hpp"
#include "lfsim/test/hash.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <string>

namespace lfsim::sim::test {

// A scene from inline YAML (errors name "<test>").
inline Scene scene_from(const std::string& yaml) { return parse_scene(yaml, "<test>"); }

inline std::string scene_path(const std::string& name) {
  return std::string(LFSIM_SOURCE_DIR) + "/scenes/" + name;
}

using lfsim::test::Fnv1a;

// Runs `f`, expects std::invalid_argument, returns its message.
template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "no std::invalid_argument thrown";
  return "";
}

}  // namespace lfsim::sim::test
