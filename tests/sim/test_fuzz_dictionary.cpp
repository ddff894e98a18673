// tests/fuzz/yaml.dict, the scene fuzzer's dictionary, against the keys the scene reader
// knows: a key added to a section table and not to the dictionary fails here
// (tools/make_fuzz_dict.sh regenerates the file).
#include "lfsim/sim/scene.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <string>

namespace {

std::set<std::string> dictionary_entries() {
  std::ifstream in(std::string(LFSIM_SOURCE_DIR) + "/tests/fuzz/yaml.dict");
  std::set<std::string> out;
  std::string line;
  while (std::getline(in, line))
    if (line.size() >= 2 && line.front() == '"' && line.back() == '"') out.insert(line.substr(1, line.size() - 2));
  return out;
}

// "world.obstacles[].shape" -> "world.obstacles[0].shape=" (its --set form).
std::string override_form(const std::string& key) {
  std::string out;
  for (std::size_t i = 0; i < key.size(); ++i) {
    out += key[i];
    if (key[i] == '[' && i + 1 < key.size() && key[i + 1] == ']') out += '0';
  }
  return out + '=';
}

TEST(FuzzDictionary, HoldsEveryScenePart) {
  const std::set<std::string> dict = dictionary_entries();
  ASSERT_GT(dict.size(), 100u) << "tests/fuzz/yaml.dict missing or empty";
  std::size_t keys = 0;
  for (const std::string& section : lfsim::sim::scene_key_sections()) {
    EXPECT_TRUE(dict.count(section + ":")) << section;
    for (const lfsim::core::KeyDoc& k : lfsim::sim::scene_keys(section)) {
      SCOPED_TRACE(section + ": " + k.key);
      ++keys;
      std::string plain;  // the key without its list brackets
      for (char c : k.key)
        if (c != '[' && c != ']') plain += c;
      std::istringstream parts(plain);
      for (std::string part; std::getline(parts, part, '.');)
        if (!part.empty()) {
          EXPECT_TRUE(dict.count(part + ":")) << "missing \"" << part << ":\"";
        }
      // As a --set path: the robot keys exist under leader and follower.
      if (section == "robot") {
        EXPECT_TRUE(dict.count("leader." + override_form(k.key))) << k.key;
        EXPECT_TRUE(dict.count("follower." + override_form(k.key))) << k.key;
      } else {
        const std::string full = section + (k.key.front() == '[' ? "" : ".") + override_form(k.key);
        EXPECT_TRUE(dict.count(full)) << full;
      }
    }
  }
  EXPECT_GT(keys, 100u);  // the tables were read at all
}

}  // namespace
