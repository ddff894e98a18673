// Shared test utilities for the sim tests: inline scenes, the pose hash, error capture.
#pragma once

#include "lfsim/sim/scene.hpp"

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

// FNV-1a, 64 bit, over raw bytes.
struct Fnv1a {
  std::uint64_t h = 0xcbf29ce484222325ull;
  void add(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      h ^= p[i];
      h *= 0x100000001b3ull;
    }
  }
  void add(double x) { add(&x, sizeof x); }
};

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
